//! Generalized-alpha time integration for first-order systems, and its dispersion.
//!
//! Jansen, Whiting & Hulbert, CMAME 190 (2000) 305: for `M ẏ + F(y) = 0`,
//!
//! ```text
//! M ẏ_{n+alpha_m} + F(y_{n+alpha_f}) = 0
//! y_{n+1} = y_n + dt ((1 - gamma) ẏ_n + gamma ẏ_{n+1})
//! ẏ_{n+alpha_m} = ẏ_n + alpha_m (ẏ_{n+1} - ẏ_n),  y_{n+alpha_f} = y_n + alpha_f (y_{n+1} - y_n)
//! alpha_m = (3 - rho_inf) / (2 (1 + rho_inf)),  alpha_f = 1 / (1 + rho_inf),
//! gamma = 1/2 + alpha_m - alpha_f
//! ```
//!
//! Second order for every `rho_inf` in [0, 1]; `rho_inf` is the spectral radius at
//! `dt -> infinity` (1: no numerical dissipation, the midpoint rule; 0: the most).
//!
//! Dispersion: applied to `ẏ = i omega y` (one mode of the semi-discrete acoustic
//! system) the scheme advances `(y, dt ẏ)` by a 2x2 amplification matrix; its
//! principal eigenvalue `z` gives the discrete frequency `arg(z)/dt` and the
//! amplitude ratio `|z|` per step ([`GeneralizedAlpha::mode_response`]).

use crate::error::{FlowError, Result};
use nalgebra::Complex;

/// The generalized-alpha parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralizedAlpha {
    /// Spectral radius at infinite step.
    pub rho_inf: f64,
    pub alpha_m: f64,
    pub alpha_f: f64,
    pub gamma: f64,
}

/// Discrete response of one oscillation mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeResponse {
    /// Discrete angular frequency divided by the exact one.
    pub frequency_ratio: f64,
    /// Amplitude ratio per time step, |z|.
    pub amplitude_per_step: f64,
    /// Amplitude ratio per period of the discrete oscillation.
    pub amplitude_per_cycle: f64,
}

impl GeneralizedAlpha {
    /// Parameters for `rho_inf` in [0, 1].
    pub fn new(rho_inf: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&rho_inf) {
            return Err(FlowError::InvalidParameter {
                field: "rho_inf",
                value: format!("{rho_inf}"),
                allowed: "must lie in [0, 1]".into(),
            });
        }
        let alpha_m = (3.0 - rho_inf) / (2.0 * (1.0 + rho_inf));
        let alpha_f = 1.0 / (1.0 + rho_inf);
        Ok(GeneralizedAlpha {
            rho_inf,
            alpha_m,
            alpha_f,
            gamma: 0.5 + alpha_m - alpha_f,
        })
    }

    /// Backward Euler in the same form (`alpha_m = alpha_f = gamma = 1`): the residual
    /// and the rate are both at `t_{n+1}`, so after one step the rate `ẏ_{n+1}` is
    /// consistent with `y_{n+1}` (it satisfies the semi-discrete equations there,
    /// also for the algebraic pressure of the incompressible model). Used as the
    /// start step of `rho_inf < 1` runs (see the solver): its local error is
    /// `O(dt^2)`, taken once, so the run stays second order.
    pub fn backward_euler() -> Self {
        GeneralizedAlpha {
            rho_inf: 0.0,
            alpha_m: 1.0,
            alpha_f: 1.0,
            gamma: 1.0,
        }
    }

    /// Response of the mode `ẏ = i omega y` to steps of `dt`: with `s = dt ẏ`,
    /// `y_1 (alpha_m/gamma - z alpha_f) = y_0 (alpha_m/gamma + z (1 - alpha_f))
    /// + s_0 (alpha_m (1-gamma)/gamma - (1 - alpha_m))` and
    /// `s_1 = (y_1 - y_0 - (1-gamma) s_0) / gamma`, `z = i omega dt`.
    pub fn mode_response(&self, omega: f64, dt: f64) -> ModeResponse {
        let (am, af, g) = (self.alpha_m, self.alpha_f, self.gamma);
        let z = Complex::new(0.0, omega * dt);
        let one = Complex::new(1.0, 0.0);
        let den = one * (am / g) - z * af;
        let a11 = (one * (am / g) + z * (1.0 - af)) / den;
        let a12 = one * (am * (1.0 - g) / g - (1.0 - am)) / den;
        let a21 = (a11 - one) / g;
        let a22 = (a12 - one * (1.0 - g)) / g;
        let tr = a11 + a22;
        let det = a11 * a22 - a12 * a21;
        let disc = (tr * tr * 0.25 - det).sqrt();
        let roots = [tr * 0.5 + disc, tr * 0.5 - disc];
        // The principal root approximates exp(i omega dt).
        let exact = Complex::new((omega * dt).cos(), (omega * dt).sin());
        let zp = if (roots[0] - exact).norm() <= (roots[1] - exact).norm() {
            roots[0]
        } else {
            roots[1]
        };
        let phase = zp.arg();
        let amp = zp.norm();
        ModeResponse {
            frequency_ratio: phase / (omega * dt),
            amplitude_per_step: amp,
            amplitude_per_cycle: amp.powf(2.0 * std::f64::consts::PI / phase),
        }
    }

    /// Rate coefficient `d ẏ_{n+alpha_m} / d y_{n+1} = alpha_m / (gamma dt)`.
    pub fn rate_coefficient(&self, dt: f64) -> f64 {
        self.alpha_m / (self.gamma * dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn midpoint_limit_is_undamped_with_the_trapezoidal_phase() {
        let ga = GeneralizedAlpha::new(1.0).unwrap();
        let (w, dt) = (2.0 * std::f64::consts::PI * 2000.0, 1e-4);
        let r = ga.mode_response(w, dt);
        assert!((r.amplitude_per_step - 1.0).abs() < 1e-12);
        // Midpoint rule: omega_h dt = 2 atan(omega dt / 2).
        let expect = 2.0 * (w * dt / 2.0).atan() / (w * dt);
        assert!((r.frequency_ratio - expect).abs() < 1e-12);
    }

    #[test]
    fn dissipation_grows_as_rho_inf_falls_and_phase_error_is_second_order() {
        let w = 2.0 * std::f64::consts::PI * 1000.0;
        let a = GeneralizedAlpha::new(0.5).unwrap();
        let e1 = 1.0 - a.mode_response(w, 1e-4).frequency_ratio;
        let e2 = 1.0 - a.mode_response(w, 0.5e-4).frequency_ratio;
        assert!((e1 / e2 - 4.0).abs() < 0.3, "phase error ratio {}", e1 / e2);
        let d5 = a.mode_response(w, 1e-4).amplitude_per_cycle;
        let d0 = GeneralizedAlpha::new(0.0)
            .unwrap()
            .mode_response(w, 1e-4)
            .amplitude_per_cycle;
        assert!(d0 < d5 && d5 < 1.0);
        assert!(GeneralizedAlpha::new(1.5).is_err());
    }
}
