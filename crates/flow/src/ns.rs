//! Stabilized ALE Navier–Stokes element kernel (equal-order Q1/Q1 and P1/P1, and
//! Q2/Q2 and P2/P2 on quad9 and tri6 cells).
//!
//! Unknowns per node: `(v_x, v_y, p)` (m/s, m/s, Pa gauge). On the configuration
//! `x_{n+alpha_f}` of the moving mesh, with mesh velocity `w` and advective velocity
//! `a = v - w`, the strong residuals are
//!
//! ```text
//! r_M = rho(p) (dv/dt|_chi + (a·grad) v) + grad p - f          (momentum, N/m^3)
//! r_C = (1/K) (dp/dt|_chi + a·grad p) + div v - s              (continuity, 1/s)
//! ```
//!
//! (`rho(p) = rho_0 (1 + p/K)`). On linear cells the viscous term `- mu lap v` of
//! `r_M` is dropped: it vanishes on affine cells for linear elements, and keeping
//! the verified Q1/P1 results unchanged matters more than the small
//! non-parallelogram term. On quadratic cells it is kept, `r_M = ... - mu lap v`,
//! with `lap v` from the physical second derivatives of the basis
//! ([`CellValues::with_hessians`], map curvature included): then the strong
//! residual vanishes for every solution of the PDE in the discrete space, and the
//! stabilized method is consistent for it (a plane Poiseuille flow, parabolic
//! velocity and linear pressure, is then the exact discrete solution). The weak
//! form, for test functions `(q_v, q_p)`:
//!
//! ```text
//! (q_v, rho(dv/dt + a·grad v) - f) + (mu grad q_v, grad v) - (div q_v, p) - <q_v, t>_N
//!   + sum_e (tau_M a~·grad q_v, r_M)_e              SUPG
//!   + sum_e (rho_0 tau_C div q_v, r_C)_e            LSIC (grad-div on the full r_C)
//! (q_p, r_C) + sum_e (tau_M / rho_0 grad q_p, r_M)_e  PSPG
//! ```
//!
//! The viscous term is the "Laplacian" form `mu grad v : grad q`, whose natural
//! condition `mu dv/dn - p n = t` is the one a plane Poiseuille profile satisfies at a
//! pressure outlet. Stabilization parameters follow Tezduyar (Adv. Appl. Mech. 28,
//! 1992) and Tezduyar & Osawa (CMAME 190, 2000, 411):
//!
//! ```text
//! tau_M = [ (2/dt)^2 + (2|a~|/h_UGN)^2 + (4 nu / h^2)^2 ]^(-1/2)
//! tau_C = (h/2) |a~| z(Re),  Re = |a~| h / (2 nu),  z = Re/3 (Re <= 3), 1 otherwise
//! ```
//!
//! with `h_UGN = 2|a~| / sum_a |a~·grad N_a|` (length in the flow direction) and
//! `h` the cell size (sqrt of the area for quads, sqrt(2 area) for triangles),
//! divided by the element order p on quadratic cells (`h/p`, the node spacing, as
//! in Codina, CMAME 156 (1998) 185, and Tezduyar & Osawa's element-length
//! scaling): used in the viscous limit, in `tau_C` and as `h_UGN` at rest. `h_UGN`
//! itself comes from the basis gradients, so it already carries the order (1D
//! quadratic element: `h` at the centre, `h/4` at the ends) and is not divided
//! again. The `2/dt` limit is unchanged. The
//! parameters (and the SUPG weight) use the advective velocity `a~ = v~ - w` with
//! `v~ = v_n + alpha_f dt v̇_n`, extrapolated to `t_{n+alpha_f}` from known data: it
//! is constant during the Newton iterations, so the Jacobian below is exactly the
//! derivative of the discrete residual (checked by finite differences in the tests),
//! and it lags the solution only at second order in dt.

use crate::state::IdealGas;
use voxrs_fem::{CellKind, CellValues};

/// Quadrature degree of the flow kernels on cells of `kind`: 2 on linear cells (the
/// verified Q1/P1 setting), 5 on quadratic ones (7-point triangle rule, 3 x 3 Gauss):
/// exact for the mass, viscous and pressure terms of straight-sided P2 cells and
/// parallelogram Q2 cells (degree <= 4), and for every term of a Poiseuille flow on
/// any straight-sided cell (its convective term vanishes pointwise); the cubic
/// convective term and the rational integrands of non-parallelogram quads are
/// integrated approximately, as usual.
pub fn volume_degree(kind: CellKind) -> usize {
    if kind.is_quadratic() {
        5
    } else {
        2
    }
}

/// The cell values the kernel needs on cells of `kind` (with second derivatives on
/// quadratic cells, for `mu lap v` in the strong residual).
pub fn cell_values_for(kind: CellKind) -> CellValues {
    if kind.is_quadratic() {
        CellValues::with_hessians(volume_degree(kind))
    } else {
        CellValues::new(volume_degree(kind))
    }
}

/// Parameters of one residual/Jacobian evaluation (constant over the mesh).
#[derive(Debug, Clone, Copy)]
pub struct KernelParams {
    /// Reference density rho_0 [kg/m^3].
    pub rho0: f64,
    /// Bulk modulus K [Pa].
    pub bulk_modulus: f64,
    /// Dynamic viscosity mu [Pa s].
    pub mu: f64,
    /// Time step [s] of the transient limit of tau_M (normally the step itself).
    pub dt: f64,
    /// d(ẏ_{n+alpha_m}) / d(y_{n+1}) = alpha_m / (gamma dt) [1/s].
    pub c_rate: f64,
    /// d(y_{n+alpha_f}) / d(y_{n+1}) = alpha_f (velocity).
    pub c_state: f64,
    /// d(pressure in the residual) / d(p_{n+1}): alpha_f, or 1 when the pressure is
    /// taken at t_{n+1} (see `FlowOptions::pressure_at_step_end`).
    pub c_state_p: f64,
    /// Scale of the SUPG/PSPG terms (1 = on, 0 = off; for studies only).
    pub supg_pspg: f64,
    /// Scale of the LSIC term.
    pub lsic: f64,
    /// Stagnation-temperature ideal gas: `K = rho_0 kappa R T(v~)` per point, with
    /// `T = T0 - |v~|^2/(2 Cp)` from the (known) stabilization velocity `v~` at
    /// t_{n+alpha_f}, instead of the constant `bulk_modulus`. Taking the temperature
    /// from `v~` keeps the system's structure (and the Jacobian exact); it lags the
    /// solution at second order in dt, like tau.
    pub ideal_gas: Option<IdealGas>,
    /// Extra scale of the PSPG term alone (the solver uses 1; for studies).
    pub pspg: f64,
    /// Linearly implicit step: the advective velocity of the convective terms of both
    /// strong residuals is `a~ = v~ - w` (the stabilization velocity, known before the
    /// step) instead of `v - w`, and the density is `rho(p~)` with the known pressure
    /// `p~` ([`CellInput::tau_pressure`]) instead of `rho(p)`. The residual is then
    /// linear (affine) in the unknowns, and one exact linear solve completes the step.
    /// The Jacobian below is its exact derivative in either case.
    pub linearized: bool,
}

/// Nodal input of one cell.
///
/// `state` holds the velocity at t_{n+alpha_f} and the pressure at the level of
/// `KernelParams::c_state_p` (t_{n+alpha_f}, or t_{n+1}).
pub struct CellInput<'a> {
    /// Node coordinates at t_{n+alpha_f} [m].
    pub coords: &'a [[f64; 2]],
    /// Nodal `(v_x, v_y, p)` at t_{n+alpha_f}, node-major.
    pub state: &'a [f64],
    /// Nodal rates at t_{n+alpha_m}, node-major.
    pub rate: &'a [f64],
    /// Nodal mesh velocity [m/s].
    pub mesh_velocity: &'a [[f64; 2]],
    /// Nodal velocity used for the stabilization parameters (start of the step) [m/s].
    pub tau_velocity: &'a [[f64; 2]],
    /// Nodal pressure known before the step, of the density in a linearized step
    /// ([`KernelParams::linearized`]) [Pa]; read only then (may be empty otherwise).
    pub tau_pressure: &'a [f64],
    /// Body force per volume at each quadrature point [N/m^3] and mass source [1/s],
    /// or `None`.
    pub sources: Option<&'a [[f64; 3]]>,
    /// Brinkman drag coefficient of the cell `alpha` [Pa s/m^2]: the momentum
    /// equation gets the force `-alpha (v - w)` (a porous medium moving with the mesh,
    /// e.g. the narrow gap between walls that move with the folds; 0 = none). It enters the
    /// strong residual too, and the stabilization time scale as the reaction rate
    /// `alpha / rho_0` (Codina's tau for the Oseen problem with reaction).
    pub drag: f64,
}

/// Stabilization parameters `(tau_M [s], tau_C [m^2/s])` at one point.
pub fn stabilization(a: [f64; 2], grads: &[[f64; 2]], h: f64, nu: f64, dt: f64) -> (f64, f64) {
    let speed = a[0].hypot(a[1]);
    let mut s = 0.0;
    for g in grads {
        s += (a[0] * g[0] + a[1] * g[1]).abs();
    }
    let h_ugn = if speed > 0.0 && s > 0.0 {
        2.0 * speed / s
    } else {
        h
    };
    let inv2 = (2.0 / dt).powi(2) + (2.0 * speed / h_ugn).powi(2) + (4.0 * nu / (h * h)).powi(2);
    let tau_m = 1.0 / inv2.sqrt();
    let re = if nu > 0.0 {
        speed * h / (2.0 * nu)
    } else {
        f64::INFINITY
    };
    let z = if re <= 3.0 { re / 3.0 } else { 1.0 };
    (tau_m, 0.5 * h * speed * z)
}

/// Cell size h [m] from the area: sqrt(A) (quad) or sqrt(2A) (triangle), for linear
/// cells given by their node count (3: triangle, otherwise quad).
pub fn cell_size(area: f64, n_nodes: usize) -> f64 {
    if n_nodes == 3 {
        (2.0 * area).sqrt()
    } else {
        area.sqrt()
    }
}

/// Length scale of the stabilization parameters on a cell of `kind` [m]: the cell
/// size of its corner cell divided by the element order (`h/p`).
pub fn stabilization_length(area: f64, kind: CellKind) -> f64 {
    let h = if kind.is_triangle() {
        (2.0 * area).sqrt()
    } else {
        area.sqrt()
    };
    h / kind.order() as f64
}

/// Adds the cell residual to `res` (length 3 n) and, if given, the Jacobian
/// `d res / d y_{n+1}` to `jac` (row-major 3n x 3n). `cv` must be reinitialised on
/// `input.coords`; on a quadratic cell it must compute second derivatives
/// ([`cell_values_for`]).
///
/// # Panics
/// On a quadratic cell with `cv` lacking second derivatives (a programming error).
pub fn cell_residual(
    cv: &CellValues,
    p: &KernelParams,
    input: &CellInput<'_>,
    res: &mut [f64],
    jac: Option<&mut [f64]>,
) {
    // One build per node count: with the loop bounds known at compile time the
    // element loops are unrolled and the bounds checks go.
    match cv.n_nodes() {
        3 => cell_residual_n::<3>(cv, p, input, res, jac),
        4 => cell_residual_n::<4>(cv, p, input, res, jac),
        6 => cell_residual_n::<6>(cv, p, input, res, jac),
        9 => cell_residual_n::<9>(cv, p, input, res, jac),
        _ => cell_residual_n::<0>(cv, p, input, res, jac),
    }
}

/// [`cell_residual`] for cells of `NN` nodes (`NN = 0`: any count, read from `cv`).
fn cell_residual_n<const NN: usize>(
    cv: &CellValues,
    p: &KernelParams,
    input: &CellInput<'_>,
    res: &mut [f64],
    mut jac: Option<&mut [f64]>,
) {
    let nn = if NN > 0 { NN } else { cv.n_nodes() };
    let nd = 3 * nn;
    let res = &mut res[..nd];
    let state = &input.state[..nd];
    let rate = &input.rate[..nd];
    let mesh_velocity = &input.mesh_velocity[..nn];
    let tau_velocity = &input.tau_velocity[..nn];
    let inv_k_const = 1.0 / p.bulk_modulus;
    let nu = p.mu / p.rho0;
    let (cm, cf, cfp) = (p.c_rate, p.c_state, p.c_state_p);
    let mut area = 0.0;
    for q in 0..cv.n_points() {
        area += cv.jxw(q);
    }
    let quadratic = cv.kind().is_some_and(|k| k.is_quadratic());
    let h = match cv.kind() {
        Some(k) if quadratic => stabilization_length(area, k),
        _ => cell_size(area, nn),
    };
    assert!(
        !quadratic || cv.computes_hessians(),
        "ns::cell_residual on a quadratic cell needs CellValues::with_hessians (see ns::cell_values_for)"
    );
    let mut lap_n = [0.0; voxrs_fem::element::MAX_CELL_NODES];
    for q in 0..cv.n_points() {
        let nb = &cv.basis(q)[..nn];
        let g = &cv.gradients(q)[..nn];
        let dx = cv.jxw(q);
        // mu lap v of the strong residual: quadratic cells only (see the module docs).
        let mut mu_lap_v = [0.0; 2];
        if quadratic {
            let hs = cv.hessians(q);
            for a in 0..nn {
                lap_n[a] = p.mu * (hs[a][0][0] + hs[a][1][1]);
                mu_lap_v[0] += lap_n[a] * state[3 * a];
                mu_lap_v[1] += lap_n[a] * state[3 * a + 1];
            }
        }
        // Interpolate.
        let (mut v, mut pr, mut gv, mut gp) = ([0.0; 2], 0.0, [[0.0; 2]; 2], [0.0; 2]);
        let (mut vd, mut pd, mut w, mut at) = ([0.0; 2], 0.0, [0.0; 2], [0.0; 2]);
        for a in 0..nn {
            let s = &state[3 * a..3 * a + 3];
            let r = &rate[3 * a..3 * a + 3];
            for i in 0..2 {
                v[i] += nb[a] * s[i];
                vd[i] += nb[a] * r[i];
                w[i] += nb[a] * mesh_velocity[a][i];
                at[i] += nb[a] * (tau_velocity[a][i] - mesh_velocity[a][i]);
                for j in 0..2 {
                    gv[i][j] += s[i] * g[a][j];
                }
                gp[i] += s[2] * g[a][i];
            }
            pr += nb[a] * s[2];
            pd += nb[a] * r[2];
        }
        // Linearized: the known advective velocity and density (see KernelParams).
        let lin = p.linearized;
        let adv = if lin { at } else { [v[0] - w[0], v[1] - w[1]] };
        let p_rho = if lin {
            (0..nn).map(|a| nb[a] * input.tau_pressure[a]).sum::<f64>()
        } else {
            pr
        };
        let inv_k = match &p.ideal_gas {
            Some(gas) => {
                let vt = [at[0] + w[0], at[1] + w[1]];
                let t = gas.temperature(vt[0] * vt[0] + vt[1] * vt[1]);
                1.0 / (p.rho0 * gas.kappa_r * t)
            }
            None => inv_k_const,
        };
        // d rho / d p (0 when the density is taken at the known pressure)
        let beta = if lin { 0.0 } else { p.rho0 * inv_k };
        let rho = p.rho0 * (1.0 + p_rho * inv_k);
        // Whether the convective velocity depends on the unknowns.
        let dconv = if lin { 0.0 } else { 1.0 };
        let (f, src) = match input.sources {
            Some(s) => ([s[q][0], s[q][1]], s[q][2]),
            None => ([0.0; 2], 0.0),
        };
        let (tau_m, tau_c) = stabilization(at, g, h, nu, p.dt);
        let sigma = input.drag / p.rho0;
        let tau_m = if sigma > 0.0 {
            1.0 / (1.0 / (tau_m * tau_m) + sigma * sigma).sqrt()
        } else {
            tau_m
        };
        let tau_m = tau_m * p.supg_pspg;
        let tau_p = tau_m * p.pspg;
        let tau_c = tau_c * p.lsic;
        // Strong residuals.
        let conv = [
            adv[0] * gv[0][0] + adv[1] * gv[0][1],
            adv[0] * gv[1][0] + adv[1] * gv[1][1],
        ];
        let acc = [vd[0] + conv[0], vd[1] + conv[1]];
        let inertia = [
            rho * acc[0] - f[0] + input.drag * (v[0] - w[0]),
            rho * acc[1] - f[1] + input.drag * (v[1] - w[1]),
        ];
        let r_m = [
            inertia[0] + gp[0] - mu_lap_v[0],
            inertia[1] + gp[1] - mu_lap_v[1],
        ];
        let div = gv[0][0] + gv[1][1];
        let r_c = inv_k * (pd + adv[0] * gp[0] + adv[1] * gp[1]) + div - src;
        // Residual.
        for a in 0..nn {
            let adg = at[0] * g[a][0] + at[1] * g[a][1];
            for i in 0..2 {
                let visc = p.mu * (g[a][0] * gv[i][0] + g[a][1] * gv[i][1]);
                res[3 * a + i] += dx
                    * (nb[a] * inertia[i] + visc - g[a][i] * pr
                        + tau_m * adg * r_m[i]
                        + p.rho0 * tau_c * g[a][i] * r_c);
            }
            res[3 * a + 2] +=
                dx * (nb[a] * r_c + tau_p / p.rho0 * (g[a][0] * r_m[0] + g[a][1] * r_m[1]));
        }
        let Some(jac) = jac.as_deref_mut() else {
            continue;
        };
        let jac = &mut jac[..nd * nd];
        // Linearisation of the strong residuals with respect to node b's unknowns.
        for b in 0..nn {
            let adv_gb = adv[0] * g[b][0] + adv[1] * g[b][1];
            // d inertia_i / d v_{b,j} (Galerkin), and d r_M,i / d v_{b,j} with the
            // viscous part of quadratic cells (SUPG, PSPG).
            let mut din_dv = [[0.0; 2]; 2];
            let mut drm_dv = [[0.0; 2]; 2];
            let dlap = if quadratic { cf * lap_n[b] } else { 0.0 };
            for i in 0..2 {
                for j in 0..2 {
                    let delta = if i == j { 1.0 } else { 0.0 };
                    din_dv[i][j] = rho
                        * (cm * delta * nb[b] + cf * (dconv * nb[b] * gv[i][j] + delta * adv_gb))
                        + cf * input.drag * delta * nb[b];
                    drm_dv[i][j] = din_dv[i][j] - delta * dlap;
                }
            }
            // d inertia_i / d p_b and d r_M,i / d p_b
            let din_dp = [cfp * beta * nb[b] * acc[0], cfp * beta * nb[b] * acc[1]];
            let drm_dp = [din_dp[0] + cfp * g[b][0], din_dp[1] + cfp * g[b][1]];
            // d r_C / d v_{b,j} and d r_C / d p_b
            let drc_dv = [
                cf * (dconv * inv_k * nb[b] * gp[0] + g[b][0]),
                cf * (dconv * inv_k * nb[b] * gp[1] + g[b][1]),
            ];
            let drc_dp = inv_k * (cm * nb[b] + cfp * adv_gb);
            let gab = |a: usize| g[a][0] * g[b][0] + g[a][1] * g[b][1];
            for a in 0..nn {
                let adg = at[0] * g[a][0] + at[1] * g[a][1];
                for i in 0..2 {
                    let row = (3 * a + i) * nd;
                    for j in 0..2 {
                        let delta = if i == j { 1.0 } else { 0.0 };
                        jac[row + 3 * b + j] += dx
                            * (nb[a] * din_dv[i][j]
                                + cf * p.mu * delta * gab(a)
                                + tau_m * adg * drm_dv[i][j]
                                + p.rho0 * tau_c * g[a][i] * drc_dv[j]);
                    }
                    jac[row + 3 * b + 2] += dx
                        * (nb[a] * din_dp[i] - cfp * g[a][i] * nb[b]
                            + tau_m * adg * drm_dp[i]
                            + p.rho0 * tau_c * g[a][i] * drc_dp);
                }
                let row = (3 * a + 2) * nd;
                for j in 0..2 {
                    jac[row + 3 * b + j] += dx
                        * (nb[a] * drc_dv[j]
                            + tau_p / p.rho0 * (g[a][0] * drm_dv[0][j] + g[a][1] * drm_dv[1][j]));
                }
                jac[row + 3 * b + 2] += dx
                    * (nb[a] * drc_dp
                        + tau_p / p.rho0 * (g[a][0] * drm_dp[0] + g[a][1] * drm_dp[1]));
            }
        }
    }
}
