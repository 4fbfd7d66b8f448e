//! The element Jacobian is the derivative of the element residual (finite differences),
//! for quads and triangles (linear and quadratic), with convection, mesh velocity,
//! compressibility and sources.

use voxrs_fem::{CellKind, CellValues};
use voxrs_flow::air::Air;
use voxrs_flow::ns::{cell_residual, cell_values_for, CellInput, KernelParams};
use voxrs_flow::state::IdealGas;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
}

fn check(kind: CellKind, coords: &[[f64; 2]], bulk: f64, ideal: bool) {
    check_mode(kind, coords, bulk, ideal, false, 0.0);
    // The linearly implicit step (known advective velocity and density): its residual is
    // affine, and the Jacobian must still be its derivative.
    check_mode(kind, coords, bulk, ideal, true, 0.0);
    // A Brinkman drag (porous closure) of the size of a 15 um gap's: in the residual,
    // the strong residual and tau.
    check_mode(kind, coords, bulk, ideal, false, 1e5);
}

fn check_mode(
    kind: CellKind,
    coords: &[[f64; 2]],
    bulk: f64,
    ideal: bool,
    linearized: bool,
    drag: f64,
) {
    let nn = coords.len();
    let nd = 3 * nn;
    let mut seed = 42u64;
    let state: Vec<f64> = (0..nd)
        .map(|k| {
            if k % 3 == 2 {
                50.0 * lcg(&mut seed)
            } else {
                3.0 * lcg(&mut seed)
            }
        })
        .collect();
    let rate: Vec<f64> = (0..nd).map(|_| 1e3 * lcg(&mut seed)).collect();
    let w: Vec<[f64; 2]> = (0..nn).map(|_| [lcg(&mut seed), lcg(&mut seed)]).collect();
    let vt: Vec<[f64; 2]> = (0..nn)
        .map(|_| [2.0 * lcg(&mut seed), 2.0 * lcg(&mut seed)])
        .collect();
    let p = KernelParams {
        rho0: 1.205,
        bulk_modulus: bulk,
        mu: 1.81351e-5,
        dt: 1e-4,
        c_rate: 1.0 / (0.75e-4),
        c_state: 0.6,
        // Pressure at another level than the velocity (as with pressure_at_step_end).
        c_state_p: 0.9,
        supg_pspg: 1.0,
        lsic: 1.0,
        ideal_gas: ideal.then(|| IdealGas::of(&Air::default())),
        pspg: 0.3,
        linearized,
    };
    let pt: Vec<f64> = (0..nn).map(|_| 40.0 * lcg(&mut seed)).collect();
    let mut cv: CellValues = cell_values_for(kind);
    cv.reinit(kind, coords).unwrap();
    let src = vec![[3.0, -2.0, 0.5]; cv.n_points()];
    let eval = |s: &[f64], r: &[f64], jac: Option<&mut [f64]>| {
        let mut res = vec![0.0; nd];
        let input = CellInput {
            coords,
            state: s,
            rate: r,
            mesh_velocity: &w,
            tau_velocity: &vt,
            tau_pressure: &pt,
            sources: Some(&src),
            drag,
        };
        cell_residual(&cv, &p, &input, &mut res, jac);
        res
    };
    let mut jac = vec![0.0; nd * nd];
    let r0 = eval(&state, &rate, Some(&mut jac));
    let mut max_err: f64 = 0.0;
    let mut max_entry: f64 = 0.0;
    for k in 0..nd {
        let eps = 1e-6 * (1.0 + state[k].abs());
        let (mut sp, mut rp, mut sm, mut rm) =
            (state.clone(), rate.clone(), state.clone(), rate.clone());
        let cs = if k % 3 == 2 { p.c_state_p } else { p.c_state };
        sp[k] += cs * eps;
        rp[k] += p.c_rate * eps;
        sm[k] -= cs * eps;
        rm[k] -= p.c_rate * eps;
        let (fp, fm) = (eval(&sp, &rp, None), eval(&sm, &rm, None));
        for i in 0..nd {
            let fd = (fp[i] - fm[i]) / (2.0 * eps);
            max_err = max_err.max((fd - jac[i * nd + k]).abs());
            max_entry = max_entry.max(jac[i * nd + k].abs());
        }
    }
    assert!(r0.iter().all(|v| v.is_finite()));
    assert!(
        max_err <= 1e-7 * max_entry,
        "Jacobian error {max_err:.3e} vs max entry {max_entry:.3e}"
    );
}

#[test]
fn jacobian_matches_finite_differences_on_a_distorted_quad() {
    let c = [
        [0.0, 0.0],
        [1.1e-3, 0.1e-3],
        [1.3e-3, 0.9e-3],
        [-0.1e-3, 1.2e-3],
    ];
    check(CellKind::Quad4, &c, 1.205 * 353.0 * 353.0, false);
    // Stagnation-temperature ideal gas (K per point from the stabilization velocity).
    check(CellKind::Quad4, &c, 1.205 * 353.0 * 353.0, true);
    check(CellKind::Quad4, &c, 1e15, false);
}

#[test]
fn jacobian_matches_finite_differences_on_a_triangle() {
    let c = [[0.0, 0.0], [1.0e-3, 0.2e-3], [0.3e-3, 0.8e-3]];
    check(CellKind::Tri3, &c, 1.205 * 353.0 * 353.0, false);
    check(CellKind::Tri3, &c, 1.205 * 353.0 * 353.0, true);
}

fn mid(p: [f64; 2], q: [f64; 2]) -> [f64; 2] {
    [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])]
}

/// Quad9 on the distorted quad above (straight-sided) and a curved one (mid node and
/// centre moved): the Jacobian includes the `- mu lap v` part of the strong residual.
#[test]
fn jacobian_matches_finite_differences_on_quad9() {
    let c = [
        [0.0, 0.0],
        [1.1e-3, 0.1e-3],
        [1.3e-3, 0.9e-3],
        [-0.1e-3, 1.2e-3],
    ];
    let mut q: Vec<[f64; 2]> = c.to_vec();
    for k in 0..4 {
        q.push(mid(c[k], c[(k + 1) % 4]));
    }
    q.push([
        0.25 * (c[0][0] + c[1][0] + c[2][0] + c[3][0]),
        0.25 * (c[0][1] + c[1][1] + c[2][1] + c[3][1]),
    ]);
    check(CellKind::Quad9, &q, 1.205 * 353.0 * 353.0, false);
    check(CellKind::Quad9, &q, 1.205 * 353.0 * 353.0, true);
    check(CellKind::Quad9, &q, 1e15, false);
    q[5][0] += 0.1e-3;
    q[8][1] += 0.05e-3;
    check(CellKind::Quad9, &q, 1.205 * 353.0 * 353.0, false);
}

#[test]
fn jacobian_matches_finite_differences_on_tri6() {
    let c = [[0.0, 0.0], [1.0e-3, 0.2e-3], [0.3e-3, 0.8e-3]];
    let mut t: Vec<[f64; 2]> = c.to_vec();
    for k in 0..3 {
        t.push(mid(c[k], c[(k + 1) % 3]));
    }
    check(CellKind::Tri6, &t, 1.205 * 353.0 * 353.0, false);
    check(CellKind::Tri6, &t, 1.205 * 353.0 * 353.0, true);
    check(CellKind::Tri6, &t, 1e15, false);
    t[4][1] += 0.08e-3;
    check(CellKind::Tri6, &t, 1.205 * 353.0 * 353.0, false);
}
