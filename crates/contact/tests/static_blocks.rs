//! Static contact of blocks: the patch test across a non-matching interface (both
//! ways), two identical blocks against one block on a rigid plane, bad input.

mod common;
use common::*;
use voxrs_contact::{ContactOptions, ContactPair, ContactStatus};
use voxrs_fem::solid::{solve_static_with, SolidContribution, SolidModel};
use voxrs_fem::NewtonOptions;

const E: f64 = 1e4;
const NU: f64 = 0.3;

/// Lower block's bottom on rollers (x fixed at its left corner), upper block's top
/// pushed down by `push` (x fixed at its left corner): a uniaxial state.
fn pressed_pair(
    nx_low: usize,
    nx_up: usize,
    gap: f64,
    push: f64,
    tol: f64,
) -> (SolidModel, Vec<f64>, ContactPair, usize) {
    let mesh = two_blocks(nx_low, nx_up, 3, 1.0, 1.0, gap);
    let mut m = model(mesh, linear(E, NU));
    m.fix("low_bottom", &[1]).unwrap();
    let c = node_near(&m, "low_bottom", [0.0, 0.0]);
    m.fix_nodes(&[c], &[0]).unwrap();
    m.prescribe("up_top", 1, -push).unwrap();
    let c = node_near(&m, "up_top", [0.0, 2.0 + gap]);
    m.fix_nodes(&[c], &[0]).unwrap();
    let opts = ContactOptions {
        gap_tolerance_m: Some(tol),
        max_augmentations: 200,
        ..Default::default()
    };
    let mut pair = ContactPair::surfaces(&m, "low_top", "up_bottom", opts).unwrap();
    let mut u = vec![0.0; m.n_dofs()];
    let rep = solve_static_with(
        &mut m,
        &mut u,
        2,
        NewtonOptions::default(),
        &mut [&mut pair],
    )
    .unwrap();
    (m, u, pair, rep.total_iterations())
}

/// The uniform uniaxial plane-strain state: `sigma_yy = -E/(1 - nu^2) * eps`, with both
/// blocks (height 1 each) sharing the shortening `push - gap`.
fn uniform_pressure(push: f64, gap: f64) -> f64 {
    E / (1.0 - NU * NU) * (push - gap) / 2.0
}

/// Two-pass node-to-segment passes the patch test in the limit of the exact
/// constraint: with the augmented Lagrangian the error in the uniform pressure and
/// stress falls with the gap tolerance (at least first order), and is below 0.1% at
/// a tolerance of 1e-5 of the shortening.
#[test]
fn patch_test_across_non_matching_interface_both_ways() {
    let (gap, push) = (0.01, 0.03);
    let p_exact = uniform_pressure(push, gap);
    for (nx_low, nx_up) in [(4, 7), (7, 4)] {
        let mut errs = vec![];
        let tols = [1e-6, 2e-7];
        for tol in tols {
            let (m, u, pair, its) = pressed_pair(nx_low, nx_up, gap, push, tol);
            let r = pair.results();
            assert!(r.max_penetration_m <= tol, "{}", r.max_penetration_m);
            let mut err: f64 = 0.0;
            for s in &r.surfaces {
                for (k, (&p, st)) in s.pressure_pa.iter().zip(&s.status).enumerate() {
                    assert_eq!(*st, ContactStatus::Slip, "{} node {k}", s.tag);
                    err = err.max((p - p_exact).abs() / p_exact);
                }
                // the resultant carries the whole load
                assert!((s.force_n_per_m[1].abs() - p_exact).abs() <= 10.0 * tol / push * p_exact);
                assert_eq!(s.contact_elements, s.segments.len());
                assert!((s.contact_length_m - 1.0).abs() < 1e-12);
            }
            for cs in m.cell_stresses(&u).unwrap() {
                err = err.max((cs.cauchy[1] + p_exact).abs() / p_exact);
                err = err.max(cs.cauchy[0].abs() / p_exact);
            }
            eprintln!(
                "patch test {nx_low}/{nx_up} cells, tolerance {tol:e} m: max relative error {err:.3e}, \
                 {its} Newton iterations"
            );
            errs.push(err);
        }
        let rate = (errs[0] / errs[1]).ln() / (tols[0] / tols[1]).ln();
        eprintln!("error rate in the gap tolerance: {rate:.2}");
        assert!(rate > 0.8, "rate {rate}");
        assert!(errs[1] < 1e-3, "{errs:?}");
    }
}

#[test]
fn identical_blocks_see_equal_pressures_and_match_a_block_on_a_rigid_plane() {
    let (gap, push) = (0.01, 0.05);
    let (_, _, pair, _) = pressed_pair(5, 5, gap, push, 1e-6);
    let r = pair.results();
    let (a, b) = (&r.surfaces[0], &r.surfaces[1]);
    // node by node (the upper nodes are the lower ones shifted up), within 1%
    for (pa, pb) in a.pressure_pa.iter().zip(&b.pressure_pa) {
        assert!(
            (pa - pb).abs() <= 0.01 * pa.abs().max(pb.abs()),
            "{pa} vs {pb}"
        );
    }
    // the half model: one block, the same material, on a rigid plane at the symmetry
    // line, pushed by half the closing
    let mesh = voxrs_fem::mesh::structured_rectangle(
        5,
        3,
        [0.0, 0.0],
        [1.0, 1.0],
        voxrs_fem::CellKind::Quad4,
    )
    .unwrap();
    let mut m = model(mesh, linear(E, NU));
    m.prescribe("top", 1, -0.5 * (push - gap)).unwrap();
    let c = node_near(&m, "top", [0.0, 1.0]);
    m.fix_nodes(&[c], &[0]).unwrap();
    let opts = ContactOptions {
        gap_tolerance_m: Some(5e-6),
        ..Default::default()
    };
    let mut half = ContactPair::rigid_line(&m, "bottom", [0.0, 0.0], [0.0, 1.0], opts).unwrap();
    let mut u = vec![0.0; m.n_dofs()];
    solve_static_with(
        &mut m,
        &mut u,
        1,
        NewtonOptions::default(),
        &mut [&mut half],
    )
    .unwrap();
    let h = half.results();
    for (ph, pa) in h.surfaces[0].pressure_pa.iter().zip(&a.pressure_pa) {
        assert!(
            (ph - pa).abs() <= 0.01 * pa.abs(),
            "rigid {ph} vs pair {pa}"
        );
    }
    // the rigid plane is below the block, as the lower block is below the upper one
    let (fh, fa) = (h.surfaces[0].force_n_per_m[1], b.force_n_per_m[1]);
    assert!((fh - fa).abs() <= 0.01 * fa.abs(), "{fh} vs {fa}");
    // equal and opposite resultants on the two surfaces
    assert!((a.force_n_per_m[1] + b.force_n_per_m[1]).abs() <= 1e-12 * fa.abs());
}

#[test]
fn bad_contact_input_is_an_error_naming_it() {
    let mesh = two_blocks(2, 2, 1, 1.0, 1.0, 0.1);
    let m = model(mesh, linear(E, NU));
    let o = ContactOptions::default();
    let err = |r: voxrs_contact::Result<ContactPair>| r.unwrap_err().to_string();
    assert!(err(ContactPair::surfaces(&m, "low_top", "low_top", o)).contains("twice"));
    assert!(err(ContactPair::surfaces(&m, "low_top", "nope", o)).contains("nope"));
    let neg = ContactOptions::with_friction(-0.5);
    assert!(err(ContactPair::surfaces(&m, "low_top", "up_bottom", neg))
        .contains("friction_coefficient"));
    let zero = ContactOptions {
        penalty_factor: 0.0,
        ..o
    };
    assert!(err(ContactPair::surfaces(&m, "low_top", "up_bottom", zero)).contains("penalty_factor"));
    let tol = ContactOptions {
        gap_tolerance_m: Some(-1.0),
        ..o
    };
    assert!(err(ContactPair::surfaces(&m, "low_top", "up_bottom", tol)).contains("gap_tolerance_m"));
    assert!(err(ContactPair::rigid_line(
        &m,
        "low_top",
        [0.0, 0.0],
        [0.0, 0.0],
        o
    ))
    .contains("normal"));
    // surfaces sharing a node (a block's top and its own side)
    assert!(err(ContactPair::surfaces(&m, "low_top", "low_left", o)).contains("share"));
    let mut pair = ContactPair::surfaces(&m, "low_top", "up_bottom", o).unwrap();
    assert!(pair.set_friction(f64::NAN).is_err());
    // a wrong displacement length is an error, not a panic
    let mut f = vec![0.0; 3];
    assert!(pair.add_force(&m, &[0.0; 3], &mut f, None).is_err());
}
