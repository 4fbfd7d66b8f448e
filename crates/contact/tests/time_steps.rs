//! Contact in HHT time steps: the first Newton iterate takes the elements closed at
//! the committed state linearized there (`add_force_predicted`), and a node on a
//! master node keeps its committed segment, so that a sticking contact of matching
//! meshes keeps Newton quadratic from step to step.

mod common;
use common::*;
use voxrs_contact::{ContactOptions, ContactPair};
use voxrs_fem::solid::{
    solve_static_with, HhtIntegrator, HhtOptions, SolidContribution, SolidModel, SolidState,
};
use voxrs_fem::NewtonOptions;

const E: f64 = 1e4;
const NU: f64 = 0.3;

/// Two identical blocks (matching meshes: every slave node on a master node), the
/// lower one's bottom clamped, the upper one's top pushed down by `push` (x held);
/// statically pressed, with friction `mu`.
fn pressed_blocks(mu: f64, push: f64) -> (SolidModel, Vec<f64>, ContactPair) {
    let gap = 0.01;
    let mesh = two_blocks(6, 6, 3, 1.0, 1.0, gap);
    let mut m = model(mesh, linear(E, NU));
    m.fix("low_bottom", &[0, 1]).unwrap();
    m.prescribe("up_top", 1, -push).unwrap();
    m.prescribe("up_top", 0, 0.0).unwrap();
    let mut pair = ContactPair::surfaces(
        &m,
        "low_top",
        "up_bottom",
        ContactOptions::with_friction(mu),
    )
    .unwrap();
    let mut u = vec![0.0; m.n_dofs()];
    solve_static_with(
        &mut m,
        &mut u,
        2,
        NewtonOptions::default(),
        &mut [&mut pair],
    )
    .unwrap();
    (m, u, pair)
}

/// `add_force_predicted(u_c, u)` is the committed elements' linearization about `u_c`:
/// at `u = u_c` it is `add_force(u_c)`, elsewhere `f(u_c) + K(u_c) (u - u_c)` with the
/// tangent `K(u_c)`, to round-off.
#[test]
fn predicted_force_is_the_linearization_about_the_committed_state() {
    let (m, u_c, pair) = pressed_blocks(0.5, 0.05);
    let n = m.n_dofs();
    let nnz = m.pattern().nnz();
    let eval = |pair: &mut ContactPair, predicted: Option<&[f64]>, u: &[f64]| {
        let (mut f, mut k) = (vec![0.0; n], vec![0.0; nnz]);
        match predicted {
            Some(uc) => pair.add_force_predicted(&m, uc, u, &mut f, Some(&mut k)),
            None => pair.add_force(&m, u, &mut f, Some(&mut k)),
        }
        .unwrap();
        (f, k)
    };
    let mut p = pair.clone();
    let (f0, k0) = eval(&mut p, None, &u_c);
    let (f1, k1) = eval(&mut p, Some(&u_c), &u_c);
    let scale = f0.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(scale > 0.0);
    for i in 0..n {
        assert!((f0[i] - f1[i]).abs() <= 1e-12 * scale);
    }
    assert_eq!(k0, k1);
    // a perturbation that opens part of the contact and closes the rest deeper: the
    // predicted force stays on the committed branch, linear in u
    let du: Vec<f64> = (0..n)
        .map(|i| 2e-3 * ((0.37 * i as f64).sin() + if i % 2 == 1 { 0.5 } else { 0.0 }))
        .collect();
    let u: Vec<f64> = u_c.iter().zip(&du).map(|(a, b)| a + b).collect();
    let (f2, k2) = eval(&mut p, Some(&u_c), &u);
    let mut kdu = vec![0.0; n];
    voxrs_fem::sparse::mul_vec(m.pattern(), &k0, &du, &mut kdu);
    for i in 0..n {
        let want = f0[i] + kdu[i];
        assert!(
            (f2[i] - want).abs() <= 1e-10 * scale,
            "dof {i}: {} vs {want}",
            f2[i]
        );
    }
    assert_eq!(k0, k2);
    // and it differs from the force evaluated there (the perturbation matters)
    let (f3, _) = eval(&mut p, None, &u);
    let diff = f3
        .iter()
        .zip(&f2)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(diff > 1e-3 * scale, "{diff}");
}

/// The pressed blocks sticking (mu = 1) and shaken sideways by their top: every HHT
/// step converges in at most 3 Newton iterations, with a quadratic last contraction.
/// (Before a node on
/// a master node kept its committed segment, it flipped between the two segments of
/// that node from one iterate to the next and its friction slip was measured from a
/// point of the other segment held fixed: Newton then converged linearly.)
#[test]
fn sticking_matched_meshes_converge_quadratically_in_time_steps() {
    let (mut m, u, pair) = pressed_blocks(1.0, 0.05);
    let n = m.n_dofs();
    let nodes = m.mesh().nodes_named("up_top").unwrap();
    m.prescribe_nodes(&nodes, 0, 0.0).unwrap();
    let state = SolidState {
        u,
        v: vec![0.0; n],
        a: vec![0.0; n],
        t_s: 0.0,
    };
    let dt = 0.01;
    let mut it = HhtIntegrator::with_contributions(
        m,
        state,
        HhtOptions::new(-0.05, dt),
        vec![Box::new(pair) as Box<dyn SolidContribution>],
    )
    .unwrap();
    let mut worst = 0;
    for k in 1..=60 {
        let t = k as f64 * dt;
        // well below sliding: mu N ~ 0.5 N/m against a shear of E/(2(1+nu)) * 1e-3 / 1
        let shift = 1e-3 * (2.0 * std::f64::consts::PI * t / 0.3).sin();
        it.model_mut().prescribe_nodes(&nodes, 0, shift).unwrap();
        let rep = it.step().unwrap();
        worst = worst.max(rep.newton_iterations);
        let h = &rep.residual_history;
        assert!(rep.newton_iterations <= 3, "step {k}: {h:?}");
        if h.len() >= 3 {
            // quadratic: the last contraction at least as fast as the previous squared
            // (relative to the first residual)
            let (b, c) = (h[h.len() - 2] / h[0], h[h.len() - 1] / h[0]);
            assert!(
                c <= 10.0 * b * b || h[h.len() - 1] <= 1e-12 * h[0],
                "step {k}: {h:?}"
            );
        }
    }
    let pair = it.contributions()[0]
        .as_any()
        .downcast_ref::<ContactPair>()
        .unwrap();
    let r = pair.results();
    assert!(r.surfaces[0]
        .status
        .contains(&voxrs_contact::ContactStatus::Stick));
    println!("at most {worst} Newton iterations a step");
}

/// A pair of the same surfaces that takes over `state()` continues exactly as the
/// original: pressed, sheared while sticking, and settled (the static state solved
/// again with the multipliers taken away in stages: the time steps' formulation), the
/// contact force after a first time step from there is the static one; a pair
/// without that history (no stick points: no friction in its first step) lets the
/// shear go.
#[test]
fn a_pair_continues_from_the_committed_state_of_another() {
    let (mut m, mut u, mut pair) = pressed_blocks(0.5, 0.05);
    let top = m.mesh().nodes_named("up_top").unwrap();
    m.prescribe_nodes(&top, 0, 2e-3).unwrap();
    let opts = NewtonOptions::default();
    solve_static_with(&mut m, &mut u, 1, opts, &mut [&mut pair]).unwrap();
    // taking the multipliers away at once fails here (the stick nodes slip in the
    // first iterates, and Newton does not recover within 1/32 load cuts); in 4 stages
    // it settles
    assert!(pair
        .clone()
        .settle(&mut m.clone(), &mut u.clone(), 1, opts)
        .is_err());
    pair.settle(&mut m, &mut u, 4, opts).unwrap();
    assert!(pair
        .state()
        .passes
        .iter()
        .all(|p| p.multiplier_pa.iter().all(|&l| l == 0.0)));
    let static_force = pair.results().surfaces[0].force_n_per_m;
    let n = m.n_dofs();
    let first_step_force = |p: ContactPair| {
        let state = SolidState {
            u: u.clone(),
            v: vec![0.0; n],
            a: vec![0.0; n],
            t_s: 0.0,
        };
        let mut it = HhtIntegrator::with_contributions(
            m.clone(),
            state,
            HhtOptions::new(-0.05, 0.01),
            vec![Box::new(p) as Box<dyn SolidContribution>],
        )
        .unwrap();
        it.step().unwrap();
        let p = it.contributions()[0]
            .as_any()
            .downcast_ref::<ContactPair>()
            .unwrap();
        p.results().surfaces[0].force_n_per_m
    };
    let fresh = || {
        ContactPair::surfaces(
            &m,
            "low_top",
            "up_bottom",
            ContactOptions::with_friction(0.5),
        )
        .unwrap()
    };
    let mut taken = fresh();
    taken.set_state(&pair.state()).unwrap();
    assert_eq!(taken.state(), pair.state());
    let (f_orig, f_taken, f_fresh) = (
        first_step_force(pair.clone()),
        first_step_force(taken),
        first_step_force(fresh()),
    );
    eprintln!("static {static_force:?}, after a step {f_orig:?}, fresh pair {f_fresh:?}");
    assert_eq!(f_orig, f_taken);
    let scale = static_force[0].hypot(static_force[1]);
    // the precondition: the blocks are sheared
    assert!(
        static_force[0].abs() > 1e-3 * scale,
        "no shear: {static_force:?}"
    );
    for c in 0..2 {
        assert!((f_orig[c] - static_force[c]).abs() <= 1e-6 * scale);
    }
    assert!(
        (f_fresh[0] - static_force[0]).abs() > 0.1 * static_force[0].abs(),
        "{f_fresh:?} vs {static_force:?}"
    );
    // a state of another pair is refused, naming what is wrong
    let mut other = pair.state();
    other.passes[0].multiplier_pa.pop();
    let e = fresh().set_state(&other).unwrap_err().to_string();
    assert!(e.contains("multiplier_pa has"), "{e}");
    let mut other = pair.state();
    other.passes.pop();
    let e = fresh().set_state(&other).unwrap_err().to_string();
    assert!(e.contains("1 passes for a pair of 2"), "{e}");
    let mut other = pair.state();
    other.passes[1].segment[0] = Some((99, 0.5));
    let e = fresh().set_state(&other).unwrap_err().to_string();
    assert!(e.contains("segment[0]"), "{e}");
}
