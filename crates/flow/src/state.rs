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
//! On top of the compressible model, [`ThermalModel::StagnationTemperature`] takes
//! the energy equation in the form the paper's FLOTRAN setup used it (adiabatic,
//! eqs. 6c, 8a, 8b): the static temperature from the stagnation relation
//! `T = T0 - |v|^2 / (2 Cp)` (constant total enthalpy: 6c without conduction, heat
//! sources and viscous work), and the ideal-gas sound speed of the adiabatic
//! process `c^2 = kappa R T`, i.e. `K(T) = rho_0 kappa R T` in the same continuity
//! equation (see docs/flow.md for why `kappa` and not the literal `1/(R T)` of 8a).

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

/// Thermal model on top of the state equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ThermalModel {
    /// Barotropic: `K = rho_0 c^2` with the air's tabulated `c` (isothermal flow field).
    #[default]
    Barotropic,
    /// Ideal gas with the stagnation temperature (paper eqs. 8a, 8b, adiabatic):
    /// `T = T0 - |v|^2/(2 Cp)`, `K = rho_0 kappa R T` (compressible model only).
    StagnationTemperature,
}

impl ThermalModel {
    /// Parses "barotropic" / "stagnation_temperature".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "barotropic" => Ok(ThermalModel::Barotropic),
            "stagnation_temperature" => Ok(ThermalModel::StagnationTemperature),
            other => Err(FlowError::InvalidParameter {
                field: "thermal",
                value: other.to_string(),
                allowed: "\"barotropic\" or \"stagnation_temperature\"".into(),
            }),
        }
    }
}

/// Ideal-gas data of [`ThermalModel::StagnationTemperature`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealGas {
    /// `kappa R` [J/(kg K)].
    pub kappa_r: f64,
    /// Stagnation temperature T0 [K].
    pub t0_k: f64,
    /// Specific heat Cp [J/(kg K)].
    pub cp: f64,
}

impl IdealGas {
    /// The ideal-gas data of `air`.
    pub fn of(air: &Air) -> Self {
        IdealGas {
            kappa_r: air.heat_capacity_ratio * air.gas_constant_j_kg_k,
            t0_k: air.stagnation_temperature_k,
            cp: air.cp_j_kg_k,
        }
    }

    /// Static temperature [K] at speed^2 `v2` [m^2/s^2]: `T0 - v2 / (2 Cp)`; NaN when
    /// the speed exceeds `sqrt(2 Cp T0)` (no positive temperature; the Newton
    /// iteration then reports a non-finite residual).
    #[inline]
    pub fn temperature(&self, v2: f64) -> f64 {
        let t = self.t0_k - 0.5 * v2 / self.cp;
        if t > 0.0 {
            t
        } else {
            f64::NAN
        }
    }

    /// Adiabatic sound speed `sqrt(kappa R T)` [m/s] at speed^2 `v2`.
    pub fn sound_speed(&self, v2: f64) -> f64 {
        (self.kappa_r * self.temperature(v2)).sqrt()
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
