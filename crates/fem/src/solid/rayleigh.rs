//! Rayleigh damping coefficients from two damping ratios at two frequencies.
//!
//! With `C = alpha M + beta K`, the modal damping ratio at circular frequency
//! `omega` is `zeta(omega) = alpha / (2 omega) + beta omega / 2`. Requiring
//! `zeta(omega_1) = zeta_1`, `zeta(omega_2) = zeta_2` gives
//!
//! `beta = 2 (zeta_2 omega_2 - zeta_1 omega_1) / (omega_2^2 - omega_1^2)`,
//! `alpha = 2 omega_1 (zeta_1 - beta omega_1 / 2)`,
//!
//! i.e. in hertz `beta = (zeta_2 f_2 - zeta_1 f_1) / (pi (f_2^2 - f_1^2))`,
//! `alpha = 4 pi f_1 (zeta_1 - pi f_1 beta)`. (The printed eq. (2) of Hájek et al.
//! has `2 pi f_1` in place of `4 pi f_1`, a typo: only `4 pi` reproduces their
//! stated SLP values alpha = 60.38 1/s, beta = 5.95e-4 s.)

use crate::error::{FemError, Result};
use std::f64::consts::PI;

/// `(alpha [1/s], beta [s])` giving damping ratio `zeta1` at `f1_hz` and `zeta2` at
/// `f2_hz`.
///
/// Errors if a frequency is not positive, the frequencies coincide, a ratio is
/// negative, or the result has a negative coefficient (not a dissipative damping).
pub fn rayleigh_coefficients(zeta1: f64, f1_hz: f64, zeta2: f64, f2_hz: f64) -> Result<(f64, f64)> {
    for (name, f) in [("f1", f1_hz), ("f2", f2_hz)] {
        if !(f > 0.0 && f.is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "Rayleigh frequency {name} = {f} Hz is not allowed (must be finite and > 0)"
            )));
        }
    }
    for (name, z) in [("zeta1", zeta1), ("zeta2", zeta2)] {
        if !(z >= 0.0 && z.is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "damping ratio {name} = {z} is not allowed (must be finite and >= 0)"
            )));
        }
    }
    if (f2_hz - f1_hz).abs() <= 1e-12 * f1_hz.max(f2_hz) {
        return Err(FemError::InvalidInput(format!(
            "Rayleigh frequencies must differ (f1 = {f1_hz} Hz, f2 = {f2_hz} Hz)"
        )));
    }
    let beta = (zeta2 * f2_hz - zeta1 * f1_hz) / (PI * (f2_hz * f2_hz - f1_hz * f1_hz));
    let alpha = 4.0 * PI * f1_hz * (zeta1 - PI * f1_hz * beta);
    if alpha < 0.0 || beta < 0.0 {
        return Err(FemError::InvalidInput(format!(
            "damping ratios {zeta1} at {f1_hz} Hz and {zeta2} at {f2_hz} Hz need a negative \
             Rayleigh coefficient (alpha = {alpha:.4e} 1/s, beta = {beta:.4e} s)"
        )));
    }
    Ok((alpha, beta))
}

/// Damping ratio of Rayleigh damping `(alpha, beta)` at `f_hz`.
pub fn damping_ratio(alpha_per_s: f64, beta_s: f64, f_hz: f64) -> f64 {
    let w = 2.0 * PI * f_hz;
    alpha_per_s / (2.0 * w) + beta_s * w / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's SLP values (Hájek et al., Table 2): zeta 0.2 / 0.3 at 70.65 / 142.54 Hz.
    #[test]
    fn reproduces_the_slp_coefficients() {
        let (a, b) = rayleigh_coefficients(0.2, 70.65, 0.3, 142.54).unwrap();
        assert!((a - 60.38).abs() < 0.01, "alpha = {a}");
        assert!((b - 5.95e-4).abs() < 0.005e-4, "beta = {b}");
        assert!((damping_ratio(a, b, 70.65) - 0.2).abs() < 1e-12);
        assert!((damping_ratio(a, b, 142.54) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(rayleigh_coefficients(0.2, 0.0, 0.3, 10.0).is_err());
        assert!(rayleigh_coefficients(0.2, 10.0, 0.3, 10.0).is_err());
        assert!(rayleigh_coefficients(-0.1, 10.0, 0.3, 20.0).is_err());
    }
}
