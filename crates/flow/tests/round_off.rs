//! Newton at the round-off floor: a step whose tolerances lie below what rounding
//! allows stops there instead of spending its iterations (issue 14), and the pressure
//! level of an enclosed flow can be fixed.

mod common;
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::solver::{FlowOptions, FlowSolver};

/// The Re 100 cavity marched with `atol = 0` and steps of 1000 s until a step starts
/// at 1e-8 of the first step's initial residual (a converged state).
fn cavity_at_steady_state(kind: CellKind, opts_of: impl Fn(&mut FlowOptions)) -> FlowSolver {
    let (mesh, mut opts, bcs) = cavity(12, kind, 100.0);
    opts.dt = 1e3;
    opts.rho_inf = 0.0;
    opts.atol = 0.0;
    opts.max_iterations = 30;
    opts.max_step_cuts = 0;
    opts_of(&mut opts);
    let mut s = FlowSolver::new(mesh, opts, bcs).unwrap();
    let mut first = f64::NAN;
    for k in 0..40 {
        let r = s
            .step()
            .unwrap_or_else(|e| panic!("{kind:?} step {k}: {e}"));
        println!(
            "{kind:?} step {k}: {} iterations, floor {:.3e}, at floor {}, history {:?}",
            r.iterations, r.residual_floor, r.stopped_at_floor, r.residual_history
        );
        if k == 0 {
            first = r.residual_history[0];
        } else if r.residual_history[0] <= 1e-8 * first {
            return s;
        }
    }
    panic!("{kind:?}: no steady state in 40 steps");
}

#[test]
fn cavity_with_atol_zero_from_a_converged_state_stops_at_the_floor() {
    for kind in [CellKind::Quad9, CellKind::Tri6, CellKind::Quad4] {
        let mut s = cavity_at_steady_state(kind, |_| {});
        let r = s.step().unwrap();
        println!(
            "{kind:?} from the converged state: {} iterations, history {:?}, floor {:.3e}",
            r.iterations, r.residual_history, r.residual_floor
        );
        assert!(r.iterations <= 1, "{kind:?}: {} iterations", r.iterations);
        assert!(r.residual_floor > 0.0);
    }
}

/// The control: without the floor test the same step spends its iterations and fails
/// (the residual stalls at the rounding level, above rtol r0).
#[test]
fn without_the_floor_test_the_same_step_fails() {
    let (mesh, mut opts, bcs) = cavity(12, CellKind::Quad9, 100.0);
    opts.dt = 1e3;
    opts.rho_inf = 0.0;
    opts.max_step_cuts = 0;
    opts.max_iterations = 30;
    // March with the default tolerances to the steady state ...
    let mut s = FlowSolver::new(mesh.clone(), opts, bcs.clone()).unwrap();
    for _ in 0..12 {
        s.step().unwrap();
    }
    // (the state of `cavity_at_steady_state`, reached with the floor test on)
    let y = s.state().to_vec();
    // ... then one step from it with atol = 0 and the floor test off.
    opts.atol = 0.0;
    opts.round_off_factor = 0.0;
    let mut t = FlowSolver::new(mesh, opts, bcs).unwrap();
    t.set_state(&y).unwrap();
    let out = t.step();
    println!("floor test off: {out:?}");
    assert!(out.is_err(), "{out:?}");
}

/// A fixed pressure level: the enclosed cavity's pressure is unique and the
/// velocity is the same as without the reference.
#[test]
fn pressure_reference_fixes_the_level_of_an_enclosed_flow() {
    let free = cavity_at_steady_state(CellKind::Quad9, |_| {});
    let fixed = cavity_at_steady_state(CellKind::Quad9, |o| o.pressure_reference = Some((0, 0.25)));
    let (a, b) = (free.state(), fixed.state());
    let vmax = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let dv = (0..a.len() / 3)
        .flat_map(|n| [3 * n, 3 * n + 1])
        .fold(0.0f64, |m, i| m.max((a[i] - b[i]).abs()));
    assert_eq!(b[2], 0.25);
    // the pressures differ by a constant
    let shift = b[2] - a[2];
    let dp = (0..a.len() / 3).fold(0.0f64, |m, n| {
        m.max((b[3 * n + 2] - a[3 * n + 2] - shift).abs())
    });
    println!("velocity difference {dv:.3e} of {vmax:.3e}; pressure beyond the constant {dp:.3e}");
    assert!(dv < 1e-9 * vmax && dp < 1e-8, "{dv} {dp}");
    let (mesh, mut opts, bcs) = cavity(4, CellKind::Quad9, 100.0);
    opts.pressure_reference = Some((mesh.n_nodes(), 0.0));
    let e = FlowSolver::new(mesh, opts, bcs).err().unwrap().to_string();
    assert!(
        e.contains("pressure_reference") && e.contains("node"),
        "{e}"
    );
}
