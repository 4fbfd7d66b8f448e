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
