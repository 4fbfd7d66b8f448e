//! Air properties, validated, with the paper's values as the default.
//!
//! The defaults are air at 36 °C as used by Hájek, Švancara, Horáček & Švec,
//! "Finite-element modeling of vocal fold self-oscillations in interaction with
//! vocal tract: comparison of incompressible and compressible flow model"
//! (Table 3 and section 2.5): c = 353 m/s, mu = 1.81351e-5 Pa s,
//! rho = 1.205 kg/m^3, kappa = 1.4, R = 287.05 J/(kg K), Cp = 1004 J/(kg K),
//! k = 2.6995e-2 W/(m K), T0 = 309 K, p_atm = 101 350 Pa.

use crate::error::{positive, FlowError, Result};

/// Thermophysical properties of air (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Air {
    /// Speed of sound c [m/s].
    pub sound_speed_m_s: f64,
    /// Dynamic viscosity mu [Pa s].
    pub viscosity_pa_s: f64,
    /// Reference density rho_0 [kg/m^3] (at the reference pressure, gauge 0).
    pub density_kg_m3: f64,
    /// Heat capacity ratio kappa [-].
    pub heat_capacity_ratio: f64,
    /// Specific gas constant R [J/(kg K)].
    pub gas_constant_j_kg_k: f64,
    /// Specific heat at constant pressure Cp [J/(kg K)].
    pub cp_j_kg_k: f64,
    /// Thermal conductivity k [W/(m K)].
    pub conductivity_w_m_k: f64,
    /// Stagnation temperature T0 [K].
    pub stagnation_temperature_k: f64,
    /// Atmospheric (reference) pressure [Pa]; the solver's pressure is gauge.
    pub atmospheric_pressure_pa: f64,
}

impl Default for Air {
    fn default() -> Self {
        Air::paper_36c()
    }
}

impl Air {
    /// Air at 36 °C, the values of the paper (Table 3, section 2.5).
    pub fn paper_36c() -> Self {
        Air {
            sound_speed_m_s: 353.0,
            viscosity_pa_s: 1.81351e-5,
            density_kg_m3: 1.205,
            heat_capacity_ratio: 1.4,
            gas_constant_j_kg_k: 287.05,
            cp_j_kg_k: 1004.0,
            conductivity_w_m_k: 2.6995e-2,
            stagnation_temperature_k: 309.0,
            atmospheric_pressure_pa: 101_350.0,
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        positive("air.sound_speed_m_s", self.sound_speed_m_s)?;
        positive("air.density_kg_m3", self.density_kg_m3)?;
        positive("air.gas_constant_j_kg_k", self.gas_constant_j_kg_k)?;
        positive("air.cp_j_kg_k", self.cp_j_kg_k)?;
        positive(
            "air.stagnation_temperature_k",
            self.stagnation_temperature_k,
        )?;
        positive("air.atmospheric_pressure_pa", self.atmospheric_pressure_pa)?;
        if !(self.viscosity_pa_s.is_finite() && self.viscosity_pa_s >= 0.0) {
            return Err(FlowError::InvalidParameter {
                field: "air.viscosity_pa_s",
                value: format!("{}", self.viscosity_pa_s),
                allowed: "must be finite and >= 0".into(),
            });
        }
        if !(self.conductivity_w_m_k.is_finite() && self.conductivity_w_m_k >= 0.0) {
            return Err(FlowError::InvalidParameter {
                field: "air.conductivity_w_m_k",
                value: format!("{}", self.conductivity_w_m_k),
                allowed: "must be finite and >= 0".into(),
            });
        }
        if !(self.heat_capacity_ratio.is_finite() && self.heat_capacity_ratio > 1.0) {
            return Err(FlowError::InvalidParameter {
                field: "air.heat_capacity_ratio",
                value: format!("{}", self.heat_capacity_ratio),
                allowed: "must be finite and > 1".into(),
            });
        }
        Ok(())
    }

    /// Kinematic viscosity nu = mu / rho_0 [m^2/s].
    pub fn kinematic_viscosity(&self) -> f64 {
        self.viscosity_pa_s / self.density_kg_m3
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_validate_and_bad_values_name_the_field() {
        Air::default().validate().unwrap();
        let a = Air {
            viscosity_pa_s: -1.0,
            ..Air::default()
        };
        let msg = a.validate().unwrap_err().to_string();
        assert!(msg.contains("air.viscosity_pa_s"), "{msg}");
        let a = Air {
            sound_speed_m_s: f64::NAN,
            ..Air::default()
        };
        assert!(a
            .validate()
            .unwrap_err()
            .to_string()
            .contains("sound_speed"));
    }
}
