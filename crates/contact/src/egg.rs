//! The simulated electroglottogram (paper, section 2.6).
//!
//! The EGG value of a step is the fraction of the medial surface elements in
//! contact (the paper counts 24): 1 with all of them in contact, 0 with none. The
//! raw fraction jumps by `1/24` whenever one element opens or closes, so it is
//! smoothed by a Gaussian kernel of standard deviation `sigma_s` [s] (the paper
//! smoothed in MATLAB without giving the width), truncated at 4 sigma and
//! renormalized near the ends of the record so a constant signal stays constant.

use crate::error::{ContactError, Result};

/// The raw EGG signal: `elements_in_contact[k] / total_elements`.
pub fn egg_raw(elements_in_contact: &[usize], total_elements: usize) -> Result<Vec<f64>> {
    if total_elements == 0 {
        return Err(ContactError::InvalidInput(
            "EGG total_elements = 0 is not allowed (must be >= 1)".into(),
        ));
    }
    if let Some(&c) = elements_in_contact.iter().find(|&&c| c > total_elements) {
        return Err(ContactError::InvalidInput(format!(
            "EGG: {c} elements in contact out of {total_elements}"
        )));
    }
    Ok(elements_in_contact
        .iter()
        .map(|&c| c as f64 / total_elements as f64)
        .collect())
}

/// Gaussian smoothing of a signal sampled every `dt_s` [s] with standard
/// deviation `sigma_s` [s] (`sigma_s = 0` returns the signal unchanged).
pub fn gaussian_smooth(signal: &[f64], dt_s: f64, sigma_s: f64) -> Result<Vec<f64>> {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return Err(ContactError::InvalidInput(format!(
            "smoothing dt_s = {dt_s} s is not allowed (must be finite and > 0)"
        )));
    }
    if !(sigma_s >= 0.0 && sigma_s.is_finite()) {
        return Err(ContactError::InvalidInput(format!(
            "smoothing sigma_s = {sigma_s} s is not allowed (must be finite and >= 0)"
        )));
    }
    if sigma_s == 0.0 {
        return Ok(signal.to_vec());
    }
    let s = sigma_s / dt_s;
    let half = (4.0 * s).ceil() as usize;
    let w: Vec<f64> = (0..=half)
        .map(|k| (-0.5 * (k as f64 / s).powi(2)).exp())
        .collect();
    let n = signal.len();
    Ok((0..n)
        .map(|i| {
            let (mut acc, mut norm) = (0.0, 0.0);
            let lo = i.saturating_sub(half);
            let hi = (i + half).min(n.saturating_sub(1));
            for j in lo..=hi {
                let wk = w[i.abs_diff(j)];
                acc += wk * signal[j];
                norm += wk;
            }
            acc / norm
        })
        .collect())
}

/// The smoothed EGG signal (see the module docs).
pub fn egg_signal(
    elements_in_contact: &[usize],
    total_elements: usize,
    dt_s: f64,
    sigma_s: f64,
) -> Result<Vec<f64>> {
    gaussian_smooth(
        &egg_raw(elements_in_contact, total_elements)?,
        dt_s,
        sigma_s,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_keeps_constants_and_spreads_a_step_symmetrically() {
        let c = gaussian_smooth(&[0.7; 50], 1e-4, 3e-4).unwrap();
        assert!(c.iter().all(|v| (v - 0.7).abs() < 1e-14));
        // a step from 0 to 1 at the middle: 0.5 at the jump (between samples 49 and 50),
        // antisymmetric about it, monotone
        let step: Vec<f64> = (0..100).map(|i| if i < 50 { 0.0 } else { 1.0 }).collect();
        let s = gaussian_smooth(&step, 1e-4, 2e-4).unwrap();
        for i in 0..50 {
            assert!((s[i] + s[99 - i] - 1.0).abs() < 1e-12);
        }
        assert!(s.windows(2).all(|w| w[1] >= w[0]));
        assert!(s[49] > 0.3 && s[49] < 0.5);
    }

    #[test]
    fn egg_is_the_fraction_of_elements_in_contact() {
        let e = egg_signal(&[0, 12, 24], 24, 1e-4, 0.0).unwrap();
        assert_eq!(e, vec![0.0, 0.5, 1.0]);
        assert!(egg_raw(&[25], 24).is_err());
        assert!(egg_raw(&[1], 0).is_err());
        assert!(gaussian_smooth(&[1.0], 0.0, 1.0).is_err());
        assert!(gaussian_smooth(&[1.0], 1.0, -1.0).is_err());
    }
}
