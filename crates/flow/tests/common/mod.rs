//! Shared helpers of the flow integration tests.
#![allow(dead_code)]

use std::sync::Arc;
use voxrs_fem::mesh::{distort_interior, structured_rectangle};
use voxrs_fem::{CellKind, Mesh};

/// A channel [0, l] x [0, h] of nx x ny cells, optionally with interior distortion.
pub fn channel(nx: usize, ny: usize, l: f64, h: f64, kind: CellKind, distortion: f64) -> Arc<Mesh> {
    let mut m = structured_rectangle(nx, ny, [0.0, 0.0], [l, h], kind).unwrap();
    if distortion > 0.0 {
        distort_interior(&mut m, distortion, (l / nx as f64).min(h / ny as f64), 7).unwrap();
    }
    Arc::new(m)
}

/// Least-squares slope of log(e) against log(h).
pub fn fitted_rate(h: &[f64], e: &[f64]) -> f64 {
    let n = h.len() as f64;
    let lx: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = e.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let num: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    num / den
}

/// |Hann-windowed DTFT| of `x` (sample step `dt`) at frequency `f` [Hz].
pub fn windowed_amplitude(x: &[f64], dt: f64, f: f64) -> f64 {
    let n = x.len();
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
        let ph = 2.0 * std::f64::consts::PI * f * k as f64 * dt;
        re += w * v * ph.cos();
        im -= w * v * ph.sin();
    }
    re.hypot(im) * 2.0 / (0.5 * n as f64)
}

/// Frequency of the spectral peak of `x` in [f_lo, f_hi]: a coarse scan of the
/// windowed DTFT, then golden-section refinement of its maximum.
pub fn peak_frequency(x: &[f64], dt: f64, f_lo: f64, f_hi: f64) -> f64 {
    let t = x.len() as f64 * dt;
    let df = 0.25 / t;
    let mut best = (f_lo, 0.0);
    let mut f = f_lo;
    while f <= f_hi {
        let a = windowed_amplitude(x, dt, f);
        if a > best.1 {
            best = (f, a);
        }
        f += df;
    }
    let (mut a, mut b) = (best.0 - df, best.0 + df);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if windowed_amplitude(x, dt, c) > windowed_amplitude(x, dt, d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}
