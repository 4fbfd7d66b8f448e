//! Coulomb friction: a block pressed on a rigid plane and sheared by its top.
//! It sticks below mu N, slides at mu N, and the slip reverses with the motion;
//! the frictional work of full sliding is mu N times the slip. Also: the assembled
//! tangent of a two-body frictional pair against finite differences.

mod common;
use common::*;
use voxrs_contact::{ContactOptions, ContactPair, ContactStatus};
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::solid::{solve_static_with, SolidContribution};
use voxrs_fem::{CellKind, NewtonOptions};

/// A 1 x 0.5 m block (6 x 3 quads) on a rigid plane with friction `mu`, its top pressed
/// down by 0.01 m and held at x = 0: the model, the pair and the solved displacement.
fn pressed_block(mu: f64) -> (voxrs_fem::solid::SolidModel, ContactPair, Vec<f64>) {
    let mesh = structured_rectangle(6, 3, [0.0, 0.0], [1.0, 0.5], CellKind::Quad4).unwrap();
    let mut m = model(mesh, linear(1e4, 0.3));
    let opts = ContactOptions {
        gap_tolerance_m: Some(1e-7),
        ..ContactOptions::with_friction(mu)
    };
    let mut pair = ContactPair::rigid_line(&m, "bottom", [0.0, 0.0], [0.0, 1.0], opts).unwrap();
    let mut u = vec![0.0; m.n_dofs()];
    m.prescribe("top", 1, -0.01).unwrap();
    m.prescribe("top", 0, 0.0).unwrap();
    solve_static_with(
        &mut m,
        &mut u,
        1,
        NewtonOptions::default(),
        &mut [&mut pair],
    )
    .unwrap();
    (m, pair, u)
}

#[test]
fn block_sticks_below_mu_n_slides_at_mu_n_and_reverses() {
    let mu = 0.3;
    let (mut m, mut pair, mut u) = pressed_block(mu);
    // shear the top forward to 0.02 m, then back to -0.02 m
    let path: Vec<f64> = (1..=20)
        .map(|k| 0.001 * k as f64)
        .chain((1..=40).map(|k| 0.02 - 0.001 * k as f64))
        .collect();
    let (mut stuck_seen, mut slid_fwd, mut slid_back) = (false, false, false);
    let mut last_work = 0.0;
    let mut last_s = 0.0;
    let mut last_all_slip_dir = 0.0;
    for &s in &path {
        m.prescribe("top", 0, s).unwrap();
        solve_static_with(
            &mut m,
            &mut u,
            1,
            NewtonOptions::default(),
            &mut [&mut pair],
        )
        .unwrap();
        let r = pair.results();
        let sr = &r.surfaces[0];
        let (ft, fn_) = (sr.force_n_per_m[0], sr.force_n_per_m[1]);
        assert!(fn_ > 0.0);
        // never beyond the Coulomb limit
        assert!(
            ft.abs() <= mu * fn_ * (1.0 + 1e-9),
            "s = {s}: {ft} vs {}",
            mu * fn_
        );
        let closed: Vec<_> = sr.status.iter().filter(|s| s.is_closed()).collect();
        let all_slip = closed.iter().all(|s| **s == ContactStatus::Slip);
        if closed.iter().all(|s| **s == ContactStatus::Stick) {
            stuck_seen = true;
            assert!(ft.abs() < mu * fn_);
        }
        if all_slip {
            // sliding: the friction force is mu N (within 1%) and opposes the motion
            assert!((ft.abs() - mu * fn_).abs() <= 0.01 * mu * fn_, "{ft} {fn_}");
            let ds: f64 = s - last_s;
            // sliding on through the whole step, the block moves with its top: the
            // work of the step is mu N |ds|
            if last_all_slip_dir == ds.signum() {
                let dw = r.frictional_work_j_per_m - last_work;
                assert!(
                    (dw - mu * fn_ * ds.abs()).abs() <= 0.01 * mu * fn_ * ds.abs(),
                    "s = {s}: work {dw} vs {}",
                    mu * fn_ * ds.abs()
                );
            }
            last_all_slip_dir = ds.signum();
            // the friction on the block points against the motion of the top
            if ds > 0.0 {
                assert!(ft < 0.0);
                slid_fwd = true;
            } else {
                assert!(ft > 0.0);
                slid_back = true;
            }
        }
        if !all_slip {
            last_all_slip_dir = 0.0;
        }
        assert!(r.frictional_work_j_per_m >= last_work - 1e-15);
        last_work = r.frictional_work_j_per_m;
        last_s = s;
    }
    assert!(stuck_seen && slid_fwd && slid_back);
}

/// Ramps the shear in fine steps and reads where the block breaks loose: the
/// largest friction force before full sliding is within 1% of mu N.
#[test]
fn stick_slip_transition_is_at_mu_n() {
    let mu = 0.5;
    let (mut m, mut pair, mut u) = pressed_block(mu);
    let mut ratio_at_break = None;
    let mut last_ratio = 0.0;
    for k in 1..=200 {
        m.prescribe("top", 0, 2e-4 * k as f64).unwrap();
        solve_static_with(
            &mut m,
            &mut u,
            1,
            NewtonOptions::default(),
            &mut [&mut pair],
        )
        .unwrap();
        let r = pair.results();
        let sr = &r.surfaces[0];
        let ratio = sr.force_n_per_m[0].abs() / (mu * sr.force_n_per_m[1]);
        assert!(
            ratio >= last_ratio - 1e-9,
            "the friction force grows monotonically to the limit"
        );
        last_ratio = ratio;
        if sr.status.iter().all(|s| *s == ContactStatus::Slip) {
            ratio_at_break = Some(ratio);
            break;
        }
    }
    let ratio = ratio_at_break.expect("the block never slid");
    eprintln!("friction force at full sliding / (mu N) = {ratio:.6}");
    assert!((ratio - 1.0).abs() <= 0.01, "{ratio}");
}

/// The tangent the pair adds to the structure equals central differences of its
/// force, for two deformable bodies with friction, in stick and in slip.
#[test]
fn pair_tangent_matches_finite_differences() {
    let mesh = two_blocks(3, 4, 1, 1.0, 0.5, 1e-4);
    let m = model(mesh, linear(1e4, 0.3));
    for (mu, shift) in [(0.8, 1e-5), (0.2, 3e-2), (0.0, 1e-2)] {
        let opts = ContactOptions::with_friction(mu);
        let mut pair = ContactPair::surfaces(&m, "low_top", "up_bottom", opts).unwrap();
        let mut mm = m.clone();
        mm.reserve_couplings(&pair.couplings(&m).unwrap()).unwrap();
        let n = mm.n_dofs();
        // commit a state with the upper block sunk in by 1e-3 and tilted a little
        let up = mm.mesh().nodes_named("up_bottom").unwrap();
        let mut u0 = vec![0.0; n];
        let all_up: Vec<usize> = (0..mm.mesh().n_nodes())
            .filter(|&i| mm.mesh().node(i)[1] > 0.50005)
            .collect();
        for &i in &all_up {
            let x = mm.mesh().node(i)[0];
            u0[2 * i + 1] = -1.1e-3 - 2e-4 * x;
        }
        assert!(!up.is_empty());
        pair.commit(&mm, &u0, 0.0).unwrap();
        // then slide it sideways by `shift` (small: stick; large: slip)
        let mut u = u0.clone();
        for &i in &all_up {
            u[2 * i] += shift;
        }
        let mut k = vec![0.0; mm.pattern().nnz()];
        let mut f0 = vec![0.0; n];
        pair.add_force(&mm, &u, &mut f0, Some(&mut k)).unwrap();
        let status = pair.results().surfaces[0].status.clone();
        let want = if mu > 0.0 && shift < 1e-4 {
            ContactStatus::Stick
        } else {
            ContactStatus::Slip
        };
        assert!(
            status.iter().filter(|s| s.is_closed()).count() >= 3,
            "{status:?}"
        );
        assert!(
            status.iter().filter(|s| s.is_closed()).all(|s| *s == want),
            "{mu}: {status:?}"
        );
        let h = 1e-8;
        let kmax = k.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for j in 0..n {
            let (mut up_, mut um) = (u.clone(), u.clone());
            up_[j] += h;
            um[j] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            pair.add_force(&mm, &up_, &mut fp, None).unwrap();
            pair.add_force(&mm, &um, &mut fm, None).unwrap();
            for i in 0..n {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                let an = mm.pattern().find(i, j).map_or(0.0, |s| k[s]);
                assert!(
                    (fd - an).abs() <= 1e-5 * kmax,
                    "mu {mu}: d f_{i} / d u_{j}: fd {fd} vs tangent {an}"
                );
            }
        }
    }
}
