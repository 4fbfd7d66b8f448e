//! Hyperelastic materials for 2D plane-strain solids.
//!
//! Each material is a stored energy `W(F)` [J/m^3] of the in-plane deformation
//! gradient `F` (2 x 2; plane strain: `F_33 = 1`, `F_13 = F_23 = 0`). It returns
//! `W`, the first Piola–Kirchhoff stress `P = dW/dF` [Pa] and the material
//! tangent `A = d^2 W / dF dF` [Pa], all in the vector ordering
//! `[F_11, F_12, F_21, F_22]` (`F_iJ = dx_i / dX_J`). The models:
//!
//! * [`MaterialModel::LinearElastic`]: Hooke's law in the small-strain
//!   `eps = sym(F - I)`, `W = lambda/2 (tr eps)^2 + mu eps:eps` (for verification and
//!   the small-strain limit; not frame invariant).
//! * [`MaterialModel::StVenantKirchhoff`]: `E = (C - I)/2`, `S = lambda tr(E) I + 2 mu E`,
//!   `W = lambda/2 (tr E)^2 + mu E:E` (the paper's "linear elastic with large
//!   deformations").
//! * [`MaterialModel::NeoHookean`]: compressible, `W = mu/2 (I_1 - 3) - mu ln J +
//!   lambda/2 (ln J)^2` with `I_1 = tr C + 1` (plane strain).
//!
//! The Lamé constants come from Young's modulus `E` and Poisson's ratio `nu`:
//! `lambda = E nu / ((1 + nu)(1 - 2 nu))`, `mu = E / (2 (1 + nu))`; all three models
//! share the same linearization at `F = I`.

// Index loops mirror the tensor index notation of the formulas.
#![allow(clippy::needless_range_loop)]

use crate::error::{FemError, Result};

/// Which stored energy a region uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MaterialModel {
    /// Small-strain Hooke (geometrically linear).
    LinearElastic,
    /// St. Venant–Kirchhoff (large deformation, Green–Lagrange strain).
    StVenantKirchhoff,
    /// Compressible neo-Hookean.
    NeoHookean,
}

impl MaterialModel {
    /// Parses `"linear"`, `"svk"` / `"st_venant_kirchhoff"`, `"neo_hookean"` / `"neohookean"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "linear" | "linear_elastic" => Ok(MaterialModel::LinearElastic),
            "svk" | "st_venant_kirchhoff" | "saint_venant_kirchhoff" => {
                Ok(MaterialModel::StVenantKirchhoff)
            }
            "neo_hookean" | "neohookean" | "neo-hookean" => Ok(MaterialModel::NeoHookean),
            other => Err(FemError::InvalidInput(format!(
                "material model '{other}' is unknown (allowed: 'linear', 'svk', 'neo_hookean')"
            ))),
        }
    }
    /// True if the model is geometrically nonlinear.
    pub fn is_nonlinear(self) -> bool {
        !matches!(self, MaterialModel::LinearElastic)
    }
}

/// Material of one region: elasticity, density and Rayleigh damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolidMaterial {
    pub model: MaterialModel,
    /// Young's modulus `E` [Pa], > 0.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio `nu`, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Density `rho` [kg/m^3], > 0.
    pub density_kg_m3: f64,
    /// Mass-proportional Rayleigh coefficient `alpha` [1/s], >= 0.
    pub rayleigh_alpha_per_s: f64,
    /// Stiffness-proportional Rayleigh coefficient `beta` [s], >= 0.
    pub rayleigh_beta_s: f64,
}

/// Energy, first Piola–Kirchhoff stress and tangent at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressState {
    /// Stored energy `W` [J/m^3].
    pub energy: f64,
    /// `P` in the order `[P_11, P_12, P_21, P_22]` [Pa].
    pub pk1: [f64; 4],
    /// `A[m][n] = d P_m / d F_n` [Pa].
    pub tangent: [[f64; 4]; 4],
}

#[inline]
fn det2(f: &[f64; 4]) -> f64 {
    f[0] * f[3] - f[1] * f[2]
}

/// `F^{-T}` in vector order.
#[inline]
pub(crate) fn inv_transpose(f: &[f64; 4]) -> Result<[f64; 4]> {
    let j = det2(f);
    if j.is_nan() || j <= 0.0 || j.is_infinite() {
        return Err(FemError::InvalidInput(format!(
            "deformation gradient with det F = {j:.3e} <= 0 (element inverted)"
        )));
    }
    Ok([f[3] / j, -f[2] / j, -f[1] / j, f[0] / j])
}

impl SolidMaterial {
    /// A validated material.
    ///
    /// Errors name the field: `E > 0`, `-1 < nu < 0.5`, `rho > 0`, Rayleigh
    /// coefficients finite and `>= 0`.
    pub fn new(
        model: MaterialModel,
        youngs_modulus_pa: f64,
        poisson_ratio: f64,
        density_kg_m3: f64,
        rayleigh_alpha_per_s: f64,
        rayleigh_beta_s: f64,
    ) -> Result<Self> {
        let m = SolidMaterial {
            model,
            youngs_modulus_pa,
            poisson_ratio,
            density_kg_m3,
            rayleigh_alpha_per_s,
            rayleigh_beta_s,
        };
        m.validate()?;
        Ok(m)
    }

    /// An undamped material.
    pub fn undamped(model: MaterialModel, e_pa: f64, nu: f64, rho: f64) -> Result<Self> {
        Self::new(model, e_pa, nu, rho, 0.0, 0.0)
    }

    /// Checks the ranges of all fields.
    pub fn validate(&self) -> Result<()> {
        let e = self.youngs_modulus_pa;
        if !(e > 0.0 && e.is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "Young's modulus E = {e} Pa is not allowed (must be finite and > 0)"
            )));
        }
        let nu = self.poisson_ratio;
        if !(nu > -1.0 && nu < 0.5) {
            return Err(FemError::InvalidInput(format!(
                "Poisson's ratio nu = {nu} is not allowed (must be in (-1, 0.5))"
            )));
        }
        let rho = self.density_kg_m3;
        if !(rho > 0.0 && rho.is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "density rho = {rho} kg/m^3 is not allowed (must be finite and > 0)"
            )));
        }
        for (name, v) in [
            ("rayleigh_alpha [1/s]", self.rayleigh_alpha_per_s),
            ("rayleigh_beta [s]", self.rayleigh_beta_s),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(FemError::InvalidInput(format!(
                    "Rayleigh coefficient {name} = {v} is not allowed (must be finite and >= 0)"
                )));
            }
        }
        Ok(())
    }

    /// Lamé constants `(lambda, mu)` [Pa] (plane strain uses the 3D values).
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.youngs_modulus_pa, self.poisson_ratio);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }

    /// `W`, `P` and `dP/dF` at the in-plane deformation gradient `f` (vector order).
    ///
    /// Fails if `det F <= 0` for the models that need it (neo-Hookean).
    pub fn stress(&self, f: &[f64; 4]) -> Result<StressState> {
        let (lam, mu) = self.lame();
        let d = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
        let mut tangent = [[0.0; 4]; 4];
        match self.model {
            MaterialModel::LinearElastic => {
                let eps = [
                    f[0] - 1.0,
                    0.5 * (f[1] + f[2]),
                    0.5 * (f[1] + f[2]),
                    f[3] - 1.0,
                ];
                let tr = eps[0] + eps[3];
                let mut p = [0.0; 4];
                for i in 0..2 {
                    for jj in 0..2 {
                        p[i * 2 + jj] = lam * tr * d(i, jj) + 2.0 * mu * eps[i * 2 + jj];
                    }
                }
                let energy = 0.5 * lam * tr * tr + mu * eps.iter().map(|e| e * e).sum::<f64>();
                for i in 0..2 {
                    for jj in 0..2 {
                        for k in 0..2 {
                            for l in 0..2 {
                                tangent[i * 2 + jj][k * 2 + l] = lam * d(i, jj) * d(k, l)
                                    + mu * (d(i, k) * d(jj, l) + d(i, l) * d(jj, k));
                            }
                        }
                    }
                }
                Ok(StressState {
                    energy,
                    pk1: p,
                    tangent,
                })
            }
            MaterialModel::StVenantKirchhoff => {
                // C_IJ = F_kI F_kJ, E = (C - I)/2, S = lam trE I + 2 mu E, P = F S.
                let mut e = [0.0; 4];
                for ii in 0..2 {
                    for jj in 0..2 {
                        let c = f[ii] * f[jj] + f[2 + ii] * f[2 + jj];
                        e[ii * 2 + jj] = 0.5 * (c - d(ii, jj));
                    }
                }
                let tr = e[0] + e[3];
                let mut s = [0.0; 4];
                for ii in 0..2 {
                    for jj in 0..2 {
                        s[ii * 2 + jj] = lam * tr * d(ii, jj) + 2.0 * mu * e[ii * 2 + jj];
                    }
                }
                let mut p = [0.0; 4];
                for i in 0..2 {
                    for jj in 0..2 {
                        p[i * 2 + jj] = f[i * 2] * s[jj] + f[i * 2 + 1] * s[2 + jj];
                    }
                }
                let energy = 0.5 * lam * tr * tr + mu * e.iter().map(|x| x * x).sum::<f64>();
                // A_iJkL = d_ik S_JL + F_iI CC_IJKL F_kK, CC = lam d_IJ d_KL + mu (d_IK d_JL + d_IL d_JK).
                for i in 0..2 {
                    for jj in 0..2 {
                        for k in 0..2 {
                            for l in 0..2 {
                                let mut a = d(i, k) * s[jj * 2 + l];
                                for ii in 0..2 {
                                    for kk in 0..2 {
                                        let cc = lam * d(ii, jj) * d(kk, l)
                                            + mu * (d(ii, kk) * d(jj, l) + d(ii, l) * d(jj, kk));
                                        a += f[i * 2 + ii] * cc * f[k * 2 + kk];
                                    }
                                }
                                tangent[i * 2 + jj][k * 2 + l] = a;
                            }
                        }
                    }
                }
                Ok(StressState {
                    energy,
                    pk1: p,
                    tangent,
                })
            }
            MaterialModel::NeoHookean => {
                let j = det2(f);
                let g = inv_transpose(f)?; // g[iJ] = F^{-T}_iJ = F^{-1}_Ji
                let lnj = j.ln();
                let i1 = f.iter().map(|x| x * x).sum::<f64>() + 1.0;
                let energy = 0.5 * mu * (i1 - 3.0) - mu * lnj + 0.5 * lam * lnj * lnj;
                let c1 = lam * lnj - mu;
                let mut p = [0.0; 4];
                for m in 0..4 {
                    p[m] = mu * f[m] + c1 * g[m];
                }
                // d(F^{-T})_iJ / dF_kL = -F^{-1}_Li F^{-1}_Jk = -g[iL] g[kJ].
                for i in 0..2 {
                    for jj in 0..2 {
                        for k in 0..2 {
                            for l in 0..2 {
                                tangent[i * 2 + jj][k * 2 + l] = mu * d(i, k) * d(jj, l)
                                    + lam * g[i * 2 + jj] * g[k * 2 + l]
                                    - c1 * g[i * 2 + l] * g[k * 2 + jj];
                            }
                        }
                    }
                }
                Ok(StressState {
                    energy,
                    pk1: p,
                    tangent,
                })
            }
        }
    }

    /// Second Piola–Kirchhoff stress `[S_11, S_12, S_21, S_22, S_33]` [Pa] at `f`.
    ///
    /// For the linear model this is the small-strain stress (all stress measures coincide).
    pub fn pk2(&self, f: &[f64; 4]) -> Result<[f64; 5]> {
        let (lam, _) = self.lame();
        match self.model {
            MaterialModel::LinearElastic => {
                let st = self.stress(f)?;
                let tr = f[0] - 1.0 + f[3] - 1.0;
                Ok([st.pk1[0], st.pk1[1], st.pk1[2], st.pk1[3], lam * tr])
            }
            _ => {
                let st = self.stress(f)?;
                // S = F^{-1} P.
                let g = inv_transpose(f)?; // F^{-1}_Ji = g[iJ]
                let mut s = [0.0; 5];
                for ii in 0..2 {
                    for jj in 0..2 {
                        let mut v = 0.0;
                        for k in 0..2 {
                            v += g[k * 2 + ii] * st.pk1[k * 2 + jj];
                        }
                        s[ii * 2 + jj] = v;
                    }
                }
                s[4] = match self.model {
                    MaterialModel::StVenantKirchhoff => {
                        let tr_e = 0.5 * (f.iter().map(|x| x * x).sum::<f64>() - 2.0);
                        lam * tr_e
                    }
                    _ => lam * det2(f).ln(),
                };
                Ok(s)
            }
        }
    }

    /// Cauchy stress `[s_xx, s_xy, s_yx, s_yy, s_zz]` [Pa] at `f`: `sigma = P F^T / J`.
    pub fn cauchy(&self, f: &[f64; 4]) -> Result<[f64; 5]> {
        if self.model == MaterialModel::LinearElastic {
            return self.pk2(f);
        }
        let st = self.stress(f)?;
        let j = det2(f);
        let s = self.pk2(f)?;
        let mut sig = [0.0; 5];
        for i in 0..2 {
            for k in 0..2 {
                let mut v = 0.0;
                for jj in 0..2 {
                    v += st.pk1[i * 2 + jj] * f[k * 2 + jj];
                }
                sig[i * 2 + k] = v / j;
            }
        }
        sig[4] = s[4] / j;
        Ok(sig)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_out_of_range_parameters() {
        let m = MaterialModel::StVenantKirchhoff;
        let e = SolidMaterial::new(m, -1.0, 0.3, 1000.0, 0.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("Young"), "{e}");
        let e = SolidMaterial::new(m, 1.0, 0.5, 1000.0, 0.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("Poisson"), "{e}");
        let e = SolidMaterial::new(m, 1.0, 0.3, 0.0, 0.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("density"), "{e}");
        let e = SolidMaterial::new(m, 1.0, 0.3, 1.0, -1.0, 0.0).unwrap_err();
        assert!(e.to_string().contains("rayleigh_alpha"), "{e}");
        assert!(MaterialModel::parse("rubber").is_err());
    }

    /// P = dW/dF and A = dP/dF by central differences, for each model.
    #[test]
    fn stress_and_tangent_match_finite_differences() {
        let f0 = [1.1, 0.2, -0.15, 0.93];
        for model in [
            MaterialModel::LinearElastic,
            MaterialModel::StVenantKirchhoff,
            MaterialModel::NeoHookean,
        ] {
            let mat = SolidMaterial::undamped(model, 1000.0, 0.3, 1.0).unwrap();
            let st = mat.stress(&f0).unwrap();
            let h = 1e-6;
            for n in 0..4 {
                let mut fp = f0;
                let mut fm = f0;
                fp[n] += h;
                fm[n] -= h;
                let (sp, sm) = (mat.stress(&fp).unwrap(), mat.stress(&fm).unwrap());
                let dw = (sp.energy - sm.energy) / (2.0 * h);
                assert!((dw - st.pk1[n]).abs() < 1e-6 * 1000.0, "{model:?} P[{n}]");
                for m in 0..4 {
                    let da = (sp.pk1[m] - sm.pk1[m]) / (2.0 * h);
                    assert!(
                        (da - st.tangent[m][n]).abs() < 1e-6 * 1000.0,
                        "{model:?} A[{m}][{n}]: {da} vs {}",
                        st.tangent[m][n]
                    );
                }
            }
            // Cauchy stress is symmetric.
            let s = mat.cauchy(&f0).unwrap();
            assert!((s[1] - s[2]).abs() < 1e-9 * 1000.0, "{model:?}");
        }
    }
}
