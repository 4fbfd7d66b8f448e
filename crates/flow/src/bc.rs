//! Boundary conditions of the flow solver, on tagged boundary edges.
//!
//! * Natural (weak): a prescribed pressure `p_bar(x, t)` enters as the traction
//!   `t = -p_bar n`, a general traction `t(x, t)` [Pa] directly, both through the
//!   boundary integral `<q_v, t>` of the momentum equation (inlet lung pressure,
//!   outlet at the lips).
//! * Strong (Dirichlet, imposed with [`voxrs_fem::DirichletBc`], pattern untouched):
//!   a prescribed velocity `v(x, t)` given by any closure, no-slip walls (`v = 0`),
//!   moving walls that follow the mesh (`v = w`, the nodal mesh velocity, so the wall
//!   moves with the structure the mesh follows), and a pressure pinned on a tag.
//! * A node set whose velocity is forced to zero; it may change from step to step
//!   (glottal closure) and only re-selects constrained rows, never the pattern.
//!
//! Where several strong conditions meet at a node, the later one in the list wins;
//! the zero-velocity node set wins over all of them.

use std::sync::Arc;

/// A vector-valued function of position [m] and time [s].
pub type VectorFn = Arc<dyn Fn([f64; 2], f64) -> [f64; 2] + Send + Sync>;
/// A scalar function of position [m] and time [s].
pub type ScalarFn = Arc<dyn Fn([f64; 2], f64) -> f64 + Send + Sync>;

/// One boundary condition on the edges (or nodes) of a tag.
#[derive(Clone)]
pub enum BoundaryCondition {
    /// Prescribed velocity [m/s] (strong).
    Velocity { tag: String, velocity: VectorFn },
    /// `v = 0` (strong).
    NoSlip { tag: String },
    /// `v = w`: the wall moves with the mesh (strong).
    MovingWall { tag: String },
    /// Prescribed pressure [Pa] as the traction `-p n` (weak).
    Pressure { tag: String, pressure: ScalarFn },
    /// Prescribed traction [Pa] (weak).
    Traction { tag: String, traction: VectorFn },
    /// Pressure value [Pa] imposed strongly at the tag's nodes.
    PressureDirichlet { tag: String, pressure: ScalarFn },
    /// One velocity component (0 = x, 1 = y) imposed strongly [m/s], the other left
    /// free: slip walls and symmetry lines aligned with the axes, closed duct ends.
    VelocityComponent {
        tag: String,
        component: usize,
        value: ScalarFn,
    },
}

impl BoundaryCondition {
    /// The tag the condition lives on.
    pub fn tag(&self) -> &str {
        match self {
            BoundaryCondition::Velocity { tag, .. }
            | BoundaryCondition::NoSlip { tag }
            | BoundaryCondition::MovingWall { tag }
            | BoundaryCondition::Pressure { tag, .. }
            | BoundaryCondition::Traction { tag, .. }
            | BoundaryCondition::PressureDirichlet { tag, .. }
            | BoundaryCondition::VelocityComponent { tag, .. } => tag,
        }
    }
    /// True for conditions imposed strongly.
    pub fn is_strong(&self) -> bool {
        !matches!(
            self,
            BoundaryCondition::Pressure { .. } | BoundaryCondition::Traction { .. }
        )
    }
    /// Constant pressure on a tag.
    pub fn pressure(tag: &str, p_pa: f64) -> Self {
        BoundaryCondition::Pressure {
            tag: tag.into(),
            pressure: Arc::new(move |_, _| p_pa),
        }
    }
    /// No-slip wall on a tag.
    pub fn no_slip(tag: &str) -> Self {
        BoundaryCondition::NoSlip { tag: tag.into() }
    }
    /// Zero velocity component `component` on a tag (slip wall / symmetry line).
    pub fn slip(tag: &str, component: usize) -> Self {
        BoundaryCondition::VelocityComponent {
            tag: tag.into(),
            component,
            value: Arc::new(|_, _| 0.0),
        }
    }
    /// Velocity from a closure on a tag.
    pub fn velocity<F>(tag: &str, f: F) -> Self
    where
        F: Fn([f64; 2], f64) -> [f64; 2] + Send + Sync + 'static,
    {
        BoundaryCondition::Velocity {
            tag: tag.into(),
            velocity: Arc::new(f),
        }
    }
}

impl std::fmt::Debug for BoundaryCondition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self {
            BoundaryCondition::Velocity { .. } => "Velocity",
            BoundaryCondition::NoSlip { .. } => "NoSlip",
            BoundaryCondition::MovingWall { .. } => "MovingWall",
            BoundaryCondition::Pressure { .. } => "Pressure",
            BoundaryCondition::Traction { .. } => "Traction",
            BoundaryCondition::PressureDirichlet { .. } => "PressureDirichlet",
            BoundaryCondition::VelocityComponent { .. } => "VelocityComponent",
        };
        write!(f, "{kind}({})", self.tag())
    }
}
