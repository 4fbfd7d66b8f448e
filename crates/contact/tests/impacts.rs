//! Dynamics: two elastic blocks, each clamped at its far face, thrown at each other
//! and colliding once per period under HHT-alpha, for more than 100 impacts. At
//! every step the penetration stays within the augmented-Lagrangian tolerance and
//! Newton converges; the energy change over each impact is reported.

mod common;
use common::*;
use voxrs_contact::{ContactOptions, ContactPair};
use voxrs_fem::solid::{HhtIntegrator, HhtOptions, MaterialModel, SolidMaterial, SolidState};

fn pair_of(it: &HhtIntegrator) -> &ContactPair {
    it.contributions()[0]
        .as_any()
        .downcast_ref::<ContactPair>()
        .unwrap()
}

/// Runs the colliding blocks with HHT `alpha` and friction `mu`; returns
/// (impacts, largest relative energy change over an impact (positive = gain),
/// Newton iterations per step (max, mean), solves per step (max), the relative
/// energy change of each impact followed by the final energy [J/m]).
fn collide(alpha: f64, mu: f64, steps: usize) -> (usize, f64, (usize, f64), usize, Vec<f64>) {
    let gap = 0.002;
    let mesh = two_blocks(4, 5, 4, 1.0, 1.0, gap);
    let mat = SolidMaterial::undamped(MaterialModel::StVenantKirchhoff, 1e4, 0.3, 1000.0).unwrap();
    let mut m = model(mesh, mat);
    m.fix("low_bottom", &[0, 1]).unwrap();
    m.fix("up_top", &[0, 1]).unwrap();
    // rollers on the sides of the lower block keep the faces from drifting sideways
    // into corner-on-corner impacts
    m.fix("low_left", &[0]).unwrap();
    m.fix("low_right", &[0]).unwrap();
    // in time steps the contact is the default penalty alone (no multiplier
    // updates); the corners, which strike first, penetrate most: the tolerance is
    // 2.5% of the cell depth (6.25 mm; measured: up to 5.5 mm)
    let opts = ContactOptions {
        gap_tolerance_m: Some(6.25e-3),
        ..ContactOptions::with_friction(mu)
    };
    let pair = ContactPair::surfaces(&m, "low_top", "up_bottom", opts).unwrap();
    let tol = pair.gap_tolerance_m();
    // velocities towards each other, growing linearly from the clamps (0.2 m/s at the faces)
    let mut s0 = SolidState::zeros(m.n_dofs());
    for n in 0..m.mesh().n_nodes() {
        let y = m.mesh().node(n)[1];
        s0.v[2 * n + 1] = if y <= 1.0 {
            0.2 * y
        } else {
            -0.2 * (2.0 + gap - y)
        };
    }
    // fundamental period of a clamped-free block ~ 4 L / c, c = sqrt(E/rho) ~ 3.2 m/s
    let dt = 0.01;
    let mut it =
        HhtIntegrator::with_contributions(m, s0, HhtOptions::new(alpha, dt), vec![Box::new(pair)])
            .unwrap();
    let energy = |it: &mut HhtIntegrator| {
        let (k, w) = it.energies().unwrap();
        k + w
    };
    let (mut impacts, mut worst, mut max_its, mut sum_its, mut max_solves) =
        (0, f64::NEG_INFINITY, 0, 0, 0);
    let mut was_closed = false;
    let mut max_pen: f64 = 0.0;
    let mut e_before = energy(&mut it);
    let mut per_impact = Vec::new();
    for _ in 0..steps {
        let rep = it
            .step()
            .unwrap_or_else(|e| panic!("mu {mu}, after {impacts} impacts: {e}"));
        max_its = max_its.max(rep.newton_iterations);
        sum_its += rep.newton_iterations;
        max_solves = max_solves.max(rep.solves);
        let r = pair_of(&it).results();
        max_pen = max_pen.max(r.max_penetration_m);
        assert!(
            r.max_penetration_m <= tol,
            "penetration {} beyond {tol}",
            r.max_penetration_m
        );
        let closed = r
            .surfaces
            .iter()
            .any(|s| s.status.iter().any(|s| s.is_closed()));
        let e = energy(&mut it);
        if closed && !was_closed {
            impacts += 1;
        }
        if !closed && was_closed {
            let change = (e - e_before) / e_before;
            per_impact.push(change);
            worst = worst.max(change);
        }
        if !closed {
            e_before = e;
        }
        was_closed = closed;
    }
    per_impact.push(energy(&mut it));
    eprintln!("largest penetration {max_pen:.3e} m (tolerance {tol:.1e} m)");
    (
        impacts,
        worst,
        (max_its, sum_its as f64 / steps as f64),
        max_solves,
        per_impact,
    )
}

/// The energy over an impact is measured between the last open step before it and
/// the first open step after it (kinetic + strain; no contact energy is stored
/// then). HHT's alpha dissipation outweighs the energy error of the penalty force
/// switching on and off within a step at all but a few impacts, where a gain of
/// at most 0.5% is allowed (measured: one impact of 171 gains 0.19% without
/// friction, none with mu = 1; see docs/contact.md); over the run the energy falls.
#[test]
fn hundred_impacts_within_tolerance_with_newton_converging() {
    for mu in [0.0, 1.0] {
        let alpha = -0.1;
        let (impacts, worst, (max_its, mean_its), max_solves, mut per_impact) =
            collide(alpha, mu, 3000);
        let e_end = per_impact.pop().unwrap();
        let gains = per_impact.iter().filter(|c| **c > 0.0).count();
        eprintln!(
            "alpha {alpha}, mu {mu}: {impacts} impacts, energy change per impact: worst {worst:+.3e}, \
             {gains} of {} with a gain; energy 13.333 J/m -> {e_end:.3} J/m; Newton iterations per \
             step max {max_its}, mean {mean_its:.2}; solves per step max {max_solves}",
            per_impact.len()
        );
        assert!(impacts >= 100, "{impacts} impacts");
        assert!(worst <= 5e-3, "energy gained over an impact: {worst}");
        assert!(e_end < 13.0, "{e_end}");
    }
}
