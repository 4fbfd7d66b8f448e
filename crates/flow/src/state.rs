//! The barotropic state equation behind the one pressure-based continuity equation.
//!
//! Both flow models solve `(1/K)(dp/dt + (v - w)·grad p) + div v = 0`; only the bulk
//! modulus `K` differs:
//!
//! * compressible: `K = rho_0 c^2` (air data), density from the pressure by the
//!   linearised barotropic law `rho(p) = rho_0 (1 + p / K) = rho_0 + p / c^2`
//!   (p is the gauge pressure);
//! * incompressible: `K = 1e15 Pa`, as in the paper (section 2.5), so that
//!   `rho = rho_0` to 1e-12 and the continuity equation is `div v = 0`.
//!
//! The energy equation with ideal-gas relations (paper eqs. 6c, 8a, 8b) is not
//! implemented: see docs/flow.md.

use crate::air::Air;
use crate::error::{FlowError, Result};

/// The bulk modulus of the paper's incompressible model [Pa].
pub const INCOMPRESSIBLE_BULK_MODULUS_PA: f64 = 1e15;

/// Which air model: the switch between the two paper models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlowModel {
    /// Barotropic compressible air, `K = rho_0 c^2`.
    Compressible,
    /// Quasi-incompressible air, `K = 1e15 Pa`.
    Incompressible,
}

impl FlowModel {
    /// Parses "compressible" / "incompressible".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "compressible" => Ok(FlowModel::Compressible),
            "incompressible" => Ok(FlowModel::Incompressible),
            other => Err(FlowError::InvalidParameter {
                field: "model",
                value: other.to_string(),
                allowed: "\"compressible\" or \"incompressible\"".into(),
            }),
        }
    }
}

/// The barotropic state equation: reference density and bulk modulus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateEquation {
    /// Reference density rho_0 [kg/m^3].
    pub rho0: f64,
    /// Bulk modulus K [Pa].
    pub bulk_modulus_pa: f64,
}

impl StateEquation {
    /// The state equation of `model` for `air` (validated).
    pub fn new(model: FlowModel, air: &Air) -> Result<Self> {
        air.validate()?;
        let k = match model {
            FlowModel::Compressible => air.density_kg_m3 * air.sound_speed_m_s.powi(2),
            FlowModel::Incompressible => INCOMPRESSIBLE_BULK_MODULUS_PA,
        };
        Ok(StateEquation {
            rho0: air.density_kg_m3,
            bulk_modulus_pa: k,
        })
    }

    /// Density at gauge pressure `p` [Pa]: `rho_0 (1 + p/K)`.
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.bulk_modulus_pa)
    }

    /// `d rho / d p = rho_0 / K = 1/c^2`.
    #[inline]
    pub fn density_derivative(&self) -> f64 {
        self.rho0 / self.bulk_modulus_pa
    }

    /// Sound speed `sqrt(K / rho_0)` [m/s].
    pub fn sound_speed(&self) -> f64 {
        (self.bulk_modulus_pa / self.rho0).sqrt()
    }
}
