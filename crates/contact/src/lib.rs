//! # voxrs-contact
//!
//! Contact between the two deformable vocal folds.
