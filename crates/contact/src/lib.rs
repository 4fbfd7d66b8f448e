//! # voxrs-contact
//!
//! Contact between the two deformable vocal folds. This crate holds the
//! geometry that every contact formulation needs: the projection of a node
//! onto a surface of two-node segments (closest point, parametric coordinate,
//! signed normal gap) and a search that finds, for each slave node, its
//! closest master segment. The augmented-Lagrangian pair, friction and the
//! consistent tangent build on it.

pub mod geometry;

pub use geometry::{closest_point_on_segment, ContactSurface, Projection};
