//! Lossless 1D resonances of a tube of sections by the chain (transfer) matrix.
//!
//! Each section of length `l` and area `A` relates pressure and volume velocity at
//! its two ends by
//!
//! ```text
//! [p_in]   [ cos kl        j Z sin kl ] [p_out]
//! [U_in] = [ j sin kl / Z   cos kl    ] [U_out],   Z = rho c / A,  k = omega / c.
//! ```
//!
//! The product over all sections keeps the form `[[a, j b], [j c, d]]` with real
//! `a, b, c, d`, so it is accumulated in real arithmetic. With `p = 0` at the lips
//! and a closed glottis (`U = 0`) the resonances are the zeros of `d(f)`, found by a
//! scan in 1 Hz steps and bisection. `rho c` cancels; only area ratios matter, so a
//! 2D channel uses its widths as areas. This is the independent oracle of the 2D
//! Helmholtz formants: it shares no code with the finite-element side.

/// Resonance frequencies (Hz) below `f_max_hz` of the sections (`lengths_m`,
/// `areas`: any consistent unit), closed at the first section's start, `p = 0` at
/// the last one's end, sound speed `c` (m/s).
pub fn resonances(lengths_m: &[f64], areas: &[f64], c: f64, f_max_hz: f64) -> Vec<f64> {
    let d_of = |f: f64| -> f64 {
        let k = 2.0 * std::f64::consts::PI * f / c;
        // Running product M = M_1 M_2 ... as (a, b, c, d).
        let (mut a, mut b, mut cc, mut d) = (1.0, 0.0, 0.0, 1.0);
        for (l, area) in lengths_m.iter().zip(areas) {
            let (s, co) = (k * l).sin_cos();
            let z = 1.0 / area;
            // [[a, jb],[jc, d]] * [[co, j z s],[j s / z, co]]
            let na = a * co - b * s / z;
            let nb = a * z * s + b * co;
            let nc = cc * co + d * s / z;
            let nd = -cc * z * s + d * co;
            a = na;
            b = nb;
            cc = nc;
            d = nd;
        }
        // U_in = j c p_out + d U_out; with p_out = 0, U_in = d U_out = 0 at resonance.
        d
    };
    let mut out = Vec::new();
    let step = 1.0;
    let mut f0 = step;
    let mut v0 = d_of(f0);
    while f0 < f_max_hz {
        let f1 = f0 + step;
        let v1 = d_of(f1);
        if v0 == 0.0 {
            out.push(f0);
        } else if v0 * v1 < 0.0 {
            let (mut lo, mut hi, mut vlo) = (f0, f1, v0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let vm = d_of(mid);
                if vm * vlo <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                    vlo = vm;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        f0 = f1;
        v0 = v1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_tube_is_a_quarter_wave_resonator() {
        let f = resonances(&[0.05; 4], &[2.0; 4], 350.0, 5000.0);
        for (n, fi) in f.iter().enumerate() {
            let exact = (2 * n + 1) as f64 * 350.0 / (4.0 * 0.2);
            assert!((fi - exact).abs() < 1e-6, "{fi} vs {exact}");
        }
        assert_eq!(f.len(), 6);
    }

    #[test]
    fn two_tube_resonator_matches_its_closed_form() {
        // Closed back tube (A1, l1) and open front tube (A2, l2): resonances solve
        // A1 tan(k l1) tan(k l2) = A2 ... i.e. (A2/A1) = tan(k l1) tan(k l2).
        let (l1, l2, a1, a2, c) = (0.09, 0.08, 5.0, 1.0, 350.0);
        let f = resonances(&[l1, l2], &[a1, a2], c, 4000.0);
        for fi in &f {
            let k = 2.0 * std::f64::consts::PI * fi / c;
            let r = (k * l1).tan() * (k * l2).tan() - a2 / a1;
            assert!(r.abs() < 1e-6, "f {fi}: residual {r}");
        }
        assert!(f.len() >= 3);
    }
}
