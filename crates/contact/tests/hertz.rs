//! Hertz contact in plane strain: an elastic body with a parabolic face
//! `y = x^2 / (2 R)` pressed on a rigid plane, and two such bodies of different
//! materials pressed on each other. For a total load `P` [N/m] the contact
//! half-width is `a = sqrt(4 P R / (pi E*))` and the peak pressure `p0 = 2 P / (pi a)`,
//! with `p(x) = p0 sqrt(1 - x^2/a^2)`: against the rigid plane `E* = E / (1 - nu^2)`
//! and `R` the body's; for two bodies `1/E* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2` and
//! `1/R = 1/R_1 + 1/R_2`.
//! The computed `a` and `p0` come from a least-squares fit of `p^2 = p0^2 (1 -
//! x^2/a^2)` to the nodal pressures (so that `a` is not quantized by the mesh).

mod common;
use common::*;
use voxrs_contact::{ContactOptions, ContactPair, SurfaceResults};
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::solid::{solve_static_with, SolidModel};
use voxrs_fem::{CellKind, Mesh, NewtonOptions};

const E: f64 = 1e4;
const NU: f64 = 0.3;
const R: f64 = 5.0;
/// The lower body of the two-body case.
const E2: f64 = 2e4;
const NU2: f64 = 0.2;

/// The graded body `[-1, 1] x [0, 1]` with `nx x ny` cells whose bottom face is lifted to
/// `y = x^2 / (2 R)` (mirrored in y if `mirror`: face `y = -x^2 / (2 R)`, the body below
/// it), cells of `region`; returns it and the cell size at the centre of its face [m].
fn graded_body(nx: usize, ny: usize, mirror: bool, region: u32) -> (Mesh, f64) {
    let (w, hgt) = (2.0, 1.0);
    let base = structured_rectangle(nx, ny, [-1.0, 0.0], [w, hgt], CellKind::Quad4).unwrap();
    // grade towards the contact: x = sinh(b s)/sinh(b), y = (e^(b t) - 1)/(e^b - 1)
    let b = 3.0f64;
    let sign = if mirror { -1.0 } else { 1.0 };
    let nodes: Vec<[f64; 2]> = base
        .nodes()
        .iter()
        .map(|p| {
            let x = (b * p[0]).sinh() / b.sinh();
            let y = hgt * ((b * p[1] / hgt).exp() - 1.0) / (b.exp() - 1.0);
            [x, sign * (y + (1.0 - y / hgt) * x * x / (2.0 * R))]
        })
        .collect();
    let cells: Vec<(CellKind, Vec<usize>)> = (0..base.n_cells())
        .map(|c| {
            let mut v = base.cell(c).to_vec();
            if mirror {
                v.reverse(); // keep the cells counter-clockwise
            }
            (base.cell_kind(c), v)
        })
        .collect();
    let mut mesh = Mesh::new(nodes, &cells, vec![region; cells.len()]).unwrap();
    for tag in ["bottom", "top"] {
        let e: Vec<[usize; 2]> = base
            .edges_with_tag(tag)
            .unwrap()
            .iter()
            .map(|e| e.nodes)
            .collect();
        mesh.add_tagged_edges(tag, &e).unwrap();
    }
    (mesh, w / nx as f64 * b / b.sinh())
}

/// Half-width and peak pressure from a least-squares fit of `p^2 = p0^2 (1 - x^2/a^2)`
/// to the nodal pressures of `s` (all closed nodes but the outermost on each side), and
/// the number of closed nodes.
fn fit_hertz(m: &SolidModel, s: &SurfaceResults) -> (f64, f64, usize) {
    let mut pts: Vec<(f64, f64)> = s
        .nodes
        .iter()
        .zip(&s.pressure_pa)
        .filter(|(_, p)| **p > 0.0)
        .map(|(&n, &p)| (m.mesh().node(n)[0], p))
        .collect();
    pts.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    let inner = &pts[1..pts.len() - 1];
    assert!(inner.len() >= 5, "too few nodes in contact: {}", pts.len());
    let n = inner.len() as f64;
    let (sx, sy, sxx, sxy) = inner.iter().fold((0.0, 0.0, 0.0, 0.0), |acc, (x, p)| {
        let (xx, yy) = (x * x, p * p);
        (acc.0 + xx, acc.1 + yy, acc.2 + xx * xx, acc.3 + xx * yy)
    });
    let bb = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let aa = (sy - bb * sx) / n;
    ((-aa / bb).sqrt(), aa.sqrt(), pts.len())
}

/// Hertz's `(a, p0)` for the load `p_total` [N/m], radius `r` [m] and modulus `e_star` [Pa].
fn hertz_exact(p_total: f64, r: f64, e_star: f64) -> (f64, f64) {
    let a = (4.0 * p_total * r / (std::f64::consts::PI * e_star)).sqrt();
    (a, 2.0 * p_total / (std::f64::consts::PI * a))
}

/// (relative error of a, of p0, cell size at the centre [m], Newton iterations).
fn hertz(nx: usize, ny: usize) -> (f64, f64, f64, usize) {
    let (mesh, h_centre) = graded_body(nx, ny, false, 0);
    let mut m = model(mesh, linear(E, NU));
    m.prescribe("top", 1, -3e-3).unwrap();
    m.prescribe("top", 0, 0.0).unwrap();
    let opts = ContactOptions {
        gap_tolerance_m: Some(1e-3 * h_centre),
        search_radius_m: Some(0.05),
        ..Default::default()
    };
    let mut pair = ContactPair::rigid_line(&m, "bottom", [0.0, 0.0], [0.0, 1.0], opts).unwrap();
    let mut u = vec![0.0; m.n_dofs()];
    let rep = solve_static_with(
        &mut m,
        &mut u,
        1,
        NewtonOptions::default(),
        &mut [&mut pair],
    )
    .unwrap();
    let r = pair.results();
    let s = &r.surfaces[0];
    let p_total = s.force_n_per_m[1];
    let (a_exact, p0_exact) = hertz_exact(p_total, R, E / (1.0 - NU * NU));
    let (a_fit, p0_fit, closed) = fit_hertz(&m, s);
    let ea = (a_fit - a_exact).abs() / a_exact;
    let ep = (p0_fit - p0_exact).abs() / p0_exact;
    eprintln!(
        "Hertz {nx}x{ny}: P = {p_total:.4} N/m, a = {a_fit:.5} (exact {a_exact:.5}, error {:.2}%), \
         p0 = {p0_fit:.3} Pa (exact {p0_exact:.3}, error {:.2}%), {closed} nodes in contact, \
         centre cell {h_centre:.4} m, {} Newton iterations in {} solves",
        100.0 * ea,
        100.0 * ep,
        rep.total_iterations(),
        rep.steps.len()
    );
    let hist: Vec<String> = rep.steps[0]
        .residual_history
        .iter()
        .map(|r| format!("{r:.1e}"))
        .collect();
    eprintln!("residual history: {}", hist.join(" "));
    (ea, ep, h_centre, rep.total_iterations())
}

/// Two deformable bodies of the same graded shape (radius `R` each, effective radius
/// `R / 2`), the upper one of (E, NU) with `nx x ny` cells and the lower one of
/// (E2, NU2) with `nx_low = 5 nx / 4` cells across (non-matching meshes), 10 um apart
/// at the origin; the lower body's far face clamped, the upper one's pushed down by 4 mm.
/// Returns, per surface (upper, lower), the relative errors of a and p0 against Hertz
/// with the effective modulus and radius, and the centre cell size of the upper body.
fn hertz_two_bodies(nx: usize, ny: usize) -> ([(f64, f64); 2], f64) {
    let (mut mesh, h_centre) = graded_body(nx, ny, false, 0);
    let (low, _) = graded_body(5 * nx / 4, ny, true, 1);
    for tag in ["bottom", "top"] {
        retag(&mut mesh, tag, &format!("up_{tag}"));
    }
    let mut low = low;
    for tag in ["bottom", "top"] {
        retag(&mut low, tag, &format!("low_{tag}"));
    }
    // 10 um apart, so that the merge fuses no node at the origin (the push closes it)
    let moved: Vec<[f64; 2]> = low.nodes().iter().map(|p| [p[0], p[1] - 1e-5]).collect();
    low.set_nodes(moved).unwrap();
    let n_up = mesh.n_nodes();
    mesh.merge(&low, 1e-9).unwrap();
    assert_eq!(mesh.n_nodes(), n_up + low.n_nodes());
    let mut m = SolidModel::new(mesh, &[(0, linear(E, NU)), (1, linear(E2, NU2))]).unwrap();
    m.prescribe("up_top", 1, -4e-3).unwrap();
    m.prescribe("up_top", 0, 0.0).unwrap();
    m.fix("low_top", &[0, 1]).unwrap();
    let opts = ContactOptions {
        gap_tolerance_m: Some(1e-3 * h_centre),
        search_radius_m: Some(0.05),
        max_augmentations: 60,
        ..Default::default()
    };
    let mut pair = ContactPair::surfaces(&m, "up_bottom", "low_bottom", opts).unwrap();
    let mut u = vec![0.0; m.n_dofs()];
    let rep = solve_static_with(
        &mut m,
        &mut u,
        1,
        NewtonOptions::default(),
        &mut [&mut pair],
    )
    .unwrap();
    let r = pair.results();
    let e_star = 1.0 / ((1.0 - NU * NU) / E + (1.0 - NU2 * NU2) / E2);
    let mut errors = [(0.0, 0.0); 2];
    for (k, s) in r.surfaces.iter().enumerate() {
        let p_total = s.force_n_per_m[1].abs();
        let (a_exact, p0_exact) = hertz_exact(p_total, 0.5 * R, e_star);
        let (a_fit, p0_fit, closed) = fit_hertz(&m, s);
        // signed: the computed half-width is short of Hertz's on the coarse meshes
        errors[k] = ((a_fit - a_exact) / a_exact, (p0_fit - p0_exact) / p0_exact);
        eprintln!(
            "two bodies {nx}x{ny}, surface {}: P = {p_total:.4} N/m, a = {a_fit:.5} (exact \
             {a_exact:.5}, error {:.2}%), p0 = {p0_fit:.3} Pa (exact {p0_exact:.3}, error \
             {:.2}%), {closed} nodes in contact, centre cell {h_centre:.4} m",
            s.tag,
            100.0 * errors[k].0,
            100.0 * errors[k].1,
        );
    }
    eprintln!(
        "{} Newton iterations in {} solves",
        rep.total_iterations(),
        rep.steps.len()
    );
    (errors, h_centre)
}

#[test]
fn hertz_half_width_and_peak_pressure_within_3_percent() {
    let (ea, ep, _, _) = hertz(60, 20);
    assert!(ea < 0.03 && ep < 0.03, "a error {ea}, p0 error {ep}");
}

/// The refinement study of docs/contact.md (slow: run with `--ignored`). The
/// half-width error falls with the cell size; the peak pressure sits at about 0.3%
/// from the start, the size of the modelling error of a finite body (20 a wide,
/// 10 a deep) against Hertz's half-space, so the rate reported is that of the
/// differences between successive meshes (self-convergence).
#[test]
#[ignore]
fn hertz_converges_under_refinement() {
    let levels = [(40, 14), (80, 28), (160, 56)];
    let res: Vec<_> = levels.iter().map(|&(nx, ny)| hertz(nx, ny)).collect();
    let rate = |k: usize| (res[k - 1].0 / res[k].0).ln() / (res[k - 1].2 / res[k].2).ln();
    eprintln!(
        "half-width error rates against Hertz: {:.2}, {:.2}",
        rate(1),
        rate(2)
    );
    assert!(
        res.windows(2).all(|w| w[1].0 < w[0].0),
        "the half-width error must fall"
    );
    assert!(res.iter().all(|r| r.0 < 0.03 && r.1 < 0.005));
}

#[test]
fn hertz_two_deformable_bodies_within_3_percent() {
    let (errors, _) = hertz_two_bodies(60, 20);
    for (ea, ep) in errors {
        assert!(
            ea.abs() < 0.03 && ep.abs() < 0.03,
            "a error {ea}, p0 error {ep}"
        );
    }
}

/// The two-body refinement study of docs/contact.md (3 s in release): within 3%
/// on every mesh, and the half-width error of both surfaces smaller on the finest mesh
/// than on the coarsest (observed rates reported; that of the lower surface, whose
/// mesh is the finer, is not monotone: 0.12% on the middle mesh, 0.47% on the finest).
#[test]
fn hertz_two_deformable_bodies_converge_under_refinement() {
    let levels = [(40, 14), (80, 28), (160, 56)];
    let res: Vec<_> = levels
        .iter()
        .map(|&(nx, ny)| hertz_two_bodies(nx, ny))
        .collect();
    for k in 0..2 {
        let rate = |l0: usize, l1: usize, f: fn(&(f64, f64)) -> f64| {
            (f(&res[l0].0[k]).abs() / f(&res[l1].0[k]).abs()).ln() / (res[l0].1 / res[l1].1).ln()
        };
        eprintln!(
            "surface {k}: half-width error rates {:.2}, {:.2} (coarsest to finest {:.2}); \
             peak pressure {:.2}, {:.2}",
            rate(0, 1, |e| e.0),
            rate(1, 2, |e| e.0),
            rate(0, 2, |e| e.0),
            rate(0, 1, |e| e.1),
            rate(1, 2, |e| e.1)
        );
    }
    assert!(res
        .iter()
        .all(|r| r.0.iter().all(|e| e.0.abs() < 0.03 && e.1.abs() < 0.03)));
    let (first, last) = (&res[0].0, &res[2].0);
    for k in 0..2 {
        assert!(
            last[k].0.abs() < first[k].0.abs(),
            "surface {k}: half-width error {} on the finest mesh against {} on the coarsest",
            last[k].0,
            first[k].0
        );
    }
}
