//! Quadrature rules on the reference line `[-1, 1]`, square `[-1, 1]^2` and
//! triangle `{(r, s) : r, s >= 0, r + s <= 1}`.
//!
//! Gauss–Legendre points of any order are computed by Newton's method on the
//! Legendre recurrence. Triangle rules are symmetric rules (Strang & Fix,
//! Radon) up to degree 5 and collapsed (Duffy) Gauss rules beyond.

use crate::error::{FemError, Result};

/// Points and weights of a quadrature rule. Points have two coordinates; on the
/// reference line only the first is used.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadratureRule {
    pub points: Vec<[f64; 2]>,
    pub weights: Vec<f64>,
}

impl QuadratureRule {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }
    /// True if the rule has no points.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
}

/// Gauss–Legendre points and weights on `[-1, 1]` with `n >= 1` points (exact to degree `2n-1`).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let n = n.max(1);
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        // Chebyshev-like initial guess, then Newton on P_n.
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            if n == 1 {
                p1 = z;
                p0 = 1.0;
            } else {
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
            }
            // p1 = P_n(z), p0 = P_{n-1}(z)
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            if n == 1 {
                dp = 1.0;
            }
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    if n % 2 == 1 {
        x[n / 2] = 0.0;
    }
    (x, w)
}

/// Gauss rule on the reference line exact to polynomial `degree`.
pub fn line_rule(degree: usize) -> QuadratureRule {
    let (x, w) = gauss_legendre(degree / 2 + 1);
    QuadratureRule {
        points: x.iter().map(|&xi| [xi, 0.0]).collect(),
        weights: w,
    }
}

/// Tensor Gauss rule on the reference square exact to `degree` in each variable.
pub fn quad_rule(degree: usize) -> QuadratureRule {
    let (x, w) = gauss_legendre(degree / 2 + 1);
    let mut points = Vec::with_capacity(x.len() * x.len());
    let mut weights = Vec::with_capacity(x.len() * x.len());
    for (j, &yj) in x.iter().enumerate() {
        for (i, &xi) in x.iter().enumerate() {
            points.push([xi, yj]);
            weights.push(w[i] * w[j]);
        }
    }
    QuadratureRule { points, weights }
}

/// Rule on the reference triangle (area 1/2) exact to total `degree`.
pub fn triangle_rule(degree: usize) -> QuadratureRule {
    let sym3 = |a: f64, w: f64, pts: &mut Vec<[f64; 2]>, ws: &mut Vec<f64>| {
        let b = 1.0 - 2.0 * a;
        pts.extend_from_slice(&[[a, a], [b, a], [a, b]]);
        ws.extend_from_slice(&[w, w, w]);
    };
    let mut p = Vec::new();
    let mut w = Vec::new();
    match degree {
        0 | 1 => {
            p.push([1.0 / 3.0, 1.0 / 3.0]);
            w.push(0.5);
        }
        2 => sym3(1.0 / 6.0, 1.0 / 6.0, &mut p, &mut w),
        3 | 4 => {
            sym3(
                0.445_948_490_915_965,
                0.223_381_589_678_011 / 2.0,
                &mut p,
                &mut w,
            );
            sym3(
                0.091_576_213_509_771,
                0.109_951_743_655_322 / 2.0,
                &mut p,
                &mut w,
            );
        }
        5 => {
            let s15 = 15f64.sqrt();
            p.push([1.0 / 3.0, 1.0 / 3.0]);
            w.push(9.0 / 80.0);
            sym3((6.0 - s15) / 21.0, (155.0 - s15) / 2400.0, &mut p, &mut w);
            sym3((6.0 + s15) / 21.0, (155.0 + s15) / 2400.0, &mut p, &mut w);
        }
        _ => {
            // Collapsed Gauss (Duffy): r = (1+u)/2 (1-s), s = (1+v)/2, Jacobian (1-s)/4.
            let n = degree / 2 + 2;
            let (x, wx) = gauss_legendre(n);
            for (j, &v) in x.iter().enumerate() {
                for (i, &u) in x.iter().enumerate() {
                    let s = 0.5 * (1.0 + v);
                    let r = 0.5 * (1.0 + u) * (1.0 - s);
                    p.push([r, s]);
                    w.push(wx[i] * wx[j] * (1.0 - s) / 4.0);
                }
            }
        }
    }
    QuadratureRule {
        points: p,
        weights: w,
    }
}

/// Checks a requested degree (guards the Python boundary from absurd values).
pub fn check_degree(degree: usize) -> Result<usize> {
    if degree > 40 {
        return Err(FemError::InvalidInput(format!(
            "quadrature degree {degree} is out of range (0..=40)"
        )));
    }
    Ok(degree)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binom_int_triangle(a: i32, b: i32) -> f64 {
        // ∫_T r^a s^b = a! b! / (a+b+2)!
        let f = |n: i32| (1..=n).map(|k| k as f64).product::<f64>();
        f(a) * f(b) / f(a + b + 2)
    }

    #[test]
    fn gauss_legendre_integrates_monomials_exactly() {
        for n in 1..12 {
            let (x, w) = gauss_legendre(n);
            for k in 0..(2 * n) {
                let exact = if k % 2 == 1 {
                    0.0
                } else {
                    2.0 / (k as f64 + 1.0)
                };
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
                assert!((q - exact).abs() < 1e-13, "n={n} k={k}: {q} vs {exact}");
            }
        }
    }

    #[test]
    fn triangle_rules_reach_their_degree() {
        for deg in 0..12 {
            let r = triangle_rule(deg);
            for a in 0..=deg as i32 {
                for b in 0..=(deg as i32 - a) {
                    let q: f64 = r
                        .points
                        .iter()
                        .zip(&r.weights)
                        .map(|(p, w)| w * p[0].powi(a) * p[1].powi(b))
                        .sum();
                    let exact = binom_int_triangle(a, b);
                    assert!(
                        (q - exact).abs() < 1e-12,
                        "deg {deg}: r^{a} s^{b}: {q} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn quad_rule_reaches_its_degree() {
        for deg in 0..9 {
            let r = quad_rule(deg);
            for a in 0..=deg as i32 {
                for b in 0..=deg as i32 {
                    let ex = |k: i32| {
                        if k % 2 == 1 {
                            0.0
                        } else {
                            2.0 / (k as f64 + 1.0)
                        }
                    };
                    let q: f64 = r
                        .points
                        .iter()
                        .zip(&r.weights)
                        .map(|(p, w)| w * p[0].powi(a) * p[1].powi(b))
                        .sum();
                    assert!((q - ex(a) * ex(b)).abs() < 1e-12);
                }
            }
        }
    }
}
