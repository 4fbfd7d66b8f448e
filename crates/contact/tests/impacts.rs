//! Dynamics: two elastic blocks, each clamped at its far face, thrown at each other
//! and colliding once per period under HHT-alpha, for more than 100 impacts. At
//! every step Newton converges and the penetration stays within a bound stated
//! before the run (from the initial energy and the penalty); the energy change over
//! each impact stays within the error bound of the steps in which nodes open.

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

/// Reference tributary length of each node of each surface of `pair`'s results [m].
fn tributaries(it: &HhtIntegrator) -> Vec<Vec<f64>> {
    let mesh = it.model().mesh();
    pair_of(it)
        .results()
        .surfaces
        .iter()
        .map(|s| {
            let mut t = vec![0.0; s.nodes.len()];
            for seg in &s.segments {
                let (a, b) = (mesh.node(seg[0]), mesh.node(seg[1]));
                let l = (b[0] - a[0]).hypot(b[1] - a[1]);
                for n in seg {
                    t[s.nodes.binary_search(n).unwrap()] += 0.5 * l;
                }
            }
            t
        })
        .collect()
}

/// What a run of the colliding blocks measures.
struct Run {
    impacts: usize,
    /// Relative energy change over each impact (positive = gain).
    per_impact: Vec<f64>,
    /// The a-priori bound of each impact's gain, relative to its energy before.
    gain_bound: Vec<f64>,
    energy_end: f64,
    max_iterations: usize,
    mean_iterations: f64,
    max_solves: usize,
    max_penetration_m: f64,
    /// The penetration bound from the initial energy [m].
    penetration_bound_m: f64,
}

/// Runs the colliding blocks with HHT `alpha` and friction `mu` for `steps` steps.
///
/// In time steps the contact is the penalty alone (`lambda = 0`): a slave node is
/// closed where its gap `g < 0`, and its pass stores the energy `eps_N W g^2 / 2`
/// (`W` = half its tributary length). The penalty energy `Pi` cannot exceed the
/// energy the blocks had before the impact, `E_b`, as long as the step does not gain
/// energy: so no node penetrates beyond `sqrt(2 E_0 / (eps_N W_min))` (`E_0` the
/// initial energy, `W_min` the smallest weight), the tolerance stated before the run,
/// and at every closed step `Pi <= E_b` is checked too. The energy gained over an
/// impact is bounded by the error of the steps in which nodes open: with the contact
/// force in full at `t_{n+1}`, Newmark's update releases `(1 - gamma) F_n` times the
/// opening displacement, `eps_N W |g_n| (|g_n| + g_{n+1}) (1 - gamma)`, against the
/// stored `eps_N W g_n^2 / 2`, a gain of at most `eps_N W |g_n| g_{n+1} / 2` per node
/// for `gamma >= 1/2` (the trapezoidal rule's; HHT's dissipation only lowers it).
fn collide(alpha: f64, mu: f64, steps: usize) -> Run {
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
    // the default options: in time steps the contact is the penalty alone
    let pair = ContactPair::surfaces(
        &m,
        "low_top",
        "up_bottom",
        ContactOptions::with_friction(mu),
    )
    .unwrap();
    let eps_n = pair.normal_penalty_pa_m();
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
    let weights: Vec<Vec<f64>> = tributaries(&it)
        .into_iter()
        .map(|t| t.into_iter().map(|l| 0.5 * l).collect())
        .collect();
    let w_min = weights
        .iter()
        .flatten()
        .fold(f64::INFINITY, |a, &b| a.min(b));
    let e0 = energy(&mut it);
    let penetration_bound_m = (2.0 * e0 / (eps_n * w_min)).sqrt();
    let (mut impacts, mut max_its, mut sum_its, mut max_solves) = (0, 0, 0, 0);
    let mut was_closed = false;
    let mut max_pen: f64 = 0.0;
    let mut e_before = e0;
    let (mut per_impact, mut gain_bound) = (Vec::new(), Vec::new());
    let mut opening_error = 0.0;
    let mut gaps_prev: Vec<Vec<f64>> = weights.iter().map(|w| vec![f64::NAN; w.len()]).collect();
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
            r.max_penetration_m <= penetration_bound_m,
            "penetration {} beyond {penetration_bound_m}",
            r.max_penetration_m
        );
        let mut penalty_energy = 0.0;
        for (k, s) in r.surfaces.iter().enumerate() {
            for (i, &g) in s.gap_m.iter().enumerate() {
                let w = weights[k][i];
                if g < 0.0 {
                    penalty_energy += 0.5 * eps_n * w * g * g;
                }
                let g_prev = gaps_prev[k][i];
                if g_prev < 0.0 && g >= 0.0 {
                    opening_error += 0.5 * eps_n * w * g_prev.abs() * g;
                }
            }
            gaps_prev[k].copy_from_slice(&s.gap_m);
        }
        let closed = r
            .surfaces
            .iter()
            .any(|s| s.status.iter().any(|s| s.is_closed()));
        let e = energy(&mut it);
        if closed && !was_closed {
            impacts += 1;
        }
        if closed {
            assert!(
                penalty_energy <= e_before,
                "penalty energy {penalty_energy} J/m beyond the energy before the impact, {e_before}"
            );
        }
        if !closed && was_closed {
            per_impact.push((e - e_before) / e_before);
            gain_bound.push(opening_error / e_before);
        }
        if !closed {
            e_before = e;
            opening_error = 0.0;
        }
        was_closed = closed;
    }
    Run {
        impacts,
        per_impact,
        gain_bound,
        energy_end: energy(&mut it),
        max_iterations: max_its,
        mean_iterations: sum_its as f64 / steps as f64,
        max_solves,
        max_penetration_m: max_pen,
        penetration_bound_m,
    }
}

/// The energy over an impact is measured between the last open step before it and
/// the first open step after it (kinetic + strain; no contact energy is stored then):
/// it may not grow by more than the bound of [`collide`] (the opening steps' error,
/// from the run's own gaps), and over the run it falls. No node penetrates beyond the
/// bound from the initial energy, and the penalty energy never exceeds the energy
/// before the impact.
#[test]
fn hundred_impacts_within_tolerance_with_newton_converging() {
    for mu in [0.0, 1.0] {
        let alpha = -0.1;
        let run = collide(alpha, mu, 3000);
        let gains = run.per_impact.iter().filter(|c| **c > 0.0).count();
        let (worst, worst_k) =
            run.per_impact
                .iter()
                .enumerate()
                .fold(
                    (f64::NEG_INFINITY, 0),
                    |a, (k, &c)| if c > a.0 { (c, k) } else { a },
                );
        let e0 = 0.2f64.powi(2) * 1000.0 / 3.0;
        eprintln!(
            "alpha {alpha}, mu {mu}: {} impacts, energy change per impact: worst {worst:+.3e} \
             (bound there {:+.3e}), {gains} of {} with a gain; energy {e0:.3} J/m -> {:.3} J/m; \
             largest penetration {:.3e} m (bound {:.3e} m); Newton iterations per step max {}, \
             mean {:.2}; solves per step max {}",
            run.impacts,
            run.gain_bound[worst_k],
            run.per_impact.len(),
            run.energy_end,
            run.max_penetration_m,
            run.penetration_bound_m,
            run.max_iterations,
            run.mean_iterations,
            run.max_solves
        );
        assert!(run.impacts >= 100, "{} impacts", run.impacts);
        for (k, (c, b)) in run.per_impact.iter().zip(&run.gain_bound).enumerate() {
            assert!(
                c <= b,
                "impact {k}: energy change {c:+.3e} beyond the bound {b:+.3e}"
            );
        }
        assert!(run.energy_end < e0, "{}", run.energy_end);
    }
}
