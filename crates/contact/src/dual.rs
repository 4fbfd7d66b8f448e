//! Forward-mode dual numbers with six derivative components.
//!
//! A node-to-segment contact element has six dofs (the slave node and the two
//! nodes of its master segment). Its force is written once, generically over
//! [`Scalar`], and evaluated with `f64` for the residual and with [`Dual6`] for
//! the residual and its exact derivative: the tangent is consistent by
//! construction (within the active branch of the stick/slip/open decision), and
//! the finite-difference tests check that the branch logic is right.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The arithmetic the contact kernel needs.
pub(crate) trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    fn cst(v: f64) -> Self;
    fn val(&self) -> f64;
    fn sqrt(self) -> Self;
}

impl Scalar for f64 {
    fn cst(v: f64) -> Self {
        v
    }
    fn val(&self) -> f64 {
        *self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// A value with its gradient with respect to six variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dual6 {
    pub v: f64,
    pub d: [f64; 6],
}

impl Dual6 {
    /// The `k`-th independent variable with value `v`.
    pub fn var(v: f64, k: usize) -> Self {
        let mut d = [0.0; 6];
        d[k] = 1.0;
        Dual6 { v, d }
    }
}

impl Add for Dual6 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(&o.d) {
            *a += b;
        }
        Dual6 { v: self.v + o.v, d }
    }
}
impl Sub for Dual6 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for (a, b) in d.iter_mut().zip(&o.d) {
            *a -= b;
        }
        Dual6 { v: self.v - o.v, d }
    }
}
impl Mul for Dual6 {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut d = [0.0; 6];
        for k in 0..6 {
            d[k] = self.d[k] * o.v + self.v * o.d[k];
        }
        Dual6 { v: self.v * o.v, d }
    }
}
impl Div for Dual6 {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.v;
        let q = self.v * inv;
        let mut d = [0.0; 6];
        for k in 0..6 {
            d[k] = (self.d[k] - q * o.d[k]) * inv;
        }
        Dual6 { v: q, d }
    }
}
impl Neg for Dual6 {
    type Output = Self;
    fn neg(self) -> Self {
        let mut d = self.d;
        d.iter_mut().for_each(|x| *x = -*x);
        Dual6 { v: -self.v, d }
    }
}
impl Add<f64> for Dual6 {
    type Output = Self;
    fn add(self, o: f64) -> Self {
        Dual6 {
            v: self.v + o,
            d: self.d,
        }
    }
}
impl Mul<f64> for Dual6 {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        let mut d = self.d;
        d.iter_mut().for_each(|x| *x *= o);
        Dual6 { v: self.v * o, d }
    }
}

impl Scalar for Dual6 {
    fn cst(v: f64) -> Self {
        Dual6 { v, d: [0.0; 6] }
    }
    fn val(&self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        let f = if s > 0.0 { 0.5 / s } else { 0.0 };
        let mut d = self.d;
        d.iter_mut().for_each(|x| *x *= f);
        Dual6 { v: s, d }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_derivatives_match_the_calculus() {
        // f(x, y) = sqrt(x^2 + y^2) / (x - y) at (3, 1)
        let x = Dual6::var(3.0, 0);
        let y = Dual6::var(1.0, 1);
        let f = (x * x + y * y).sqrt() / (x - y);
        let r = 10f64.sqrt();
        assert!((f.v - r / 2.0).abs() < 1e-15);
        let dfdx = (3.0 / r) / 2.0 - r / 4.0;
        let dfdy = (1.0 / r) / 2.0 + r / 4.0;
        assert!((f.d[0] - dfdx).abs() < 1e-14 && (f.d[1] - dfdy).abs() < 1e-14);
    }
}
