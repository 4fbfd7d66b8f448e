//! Solid mechanics of the vocal folds: 2D plane strain, total Lagrangian.
//!
//! * [`material`]: St. Venant–Kirchhoff, compressible neo-Hookean and small-strain
//!   Hooke, per region, with density and Rayleigh coefficients.
//! * [`element`]: quad4 with F-bar (locking-free, variational), plain tri3;
//!   internal force, consistent tangent, mass.
//! * [`loads`]: follower pressure (with its tangent), dead tractions, nodal forces.
//! * [`model`]: [`SolidModel`], the assembled model with constraints and loads.
//! * [`contribution`]: [`SolidContribution`], extra forces with their tangent (contact)
//!   that the static and HHT solves take without knowing what they are;
//! * [`statics`]: load stepping with Newton; [`dynamics`]: HHT-alpha with Newton;
//!   [`modal`]: natural frequencies and mass-normalized shapes; [`rayleigh`]:
//!   Rayleigh coefficients from two damping ratios.
//!
//! ```no_run
//! use voxrs_fem::mesh::{structured_rectangle, CellKind};
//! use voxrs_fem::solid::{modal, MaterialModel, SolidMaterial, SolidModel};
//! let mesh = structured_rectangle(40, 4, [0.0, 0.0], [0.1, 0.01], CellKind::Quad4).unwrap();
//! let mat = SolidMaterial::undamped(MaterialModel::StVenantKirchhoff, 1e4, 0.49, 1040.0).unwrap();
//! let mut model = SolidModel::new(mesh, &[(0, mat)]).unwrap();
//! model.fix("left", &[0, 1]).unwrap();
//! let modes = modal::natural_frequencies(&model, 4).unwrap();
//! println!("f1 = {} Hz", modes.freq_hz[0]);
//! ```

pub mod contribution;
pub mod dynamics;
pub mod element;
pub mod loads;
pub mod material;
pub mod modal;
pub mod model;
pub mod rayleigh;
pub mod statics;

pub use contribution::SolidContribution;
pub use dynamics::{HhtCheckpoint, HhtIntegrator, HhtOptions, SolidState, StepReport};
pub use element::QuadFormulation;
pub use material::{MaterialModel, SolidMaterial};
pub use modal::{natural_frequencies, natural_frequencies_at, Modes};
pub use model::{CellStress, SolidModel};
pub use rayleigh::{damping_ratio, rayleigh_coefficients};
pub use statics::{solve_static, solve_static_with, StaticReport};
