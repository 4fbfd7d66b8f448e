//! Hertz contact in plane strain: an elastic body with a parabolic face
//! `y = x^2 / (2 R)` pressed on a rigid plane. For a total load `P` [N/m] the
//! contact half-width is `a = sqrt(4 P R / (pi E*))` and the peak pressure
//! `p0 = 2 P / (pi a)`, `E* = E / (1 - nu^2)`, with `p(x) = p0 sqrt(1 - x^2/a^2)`.
//! The computed `a` and `p0` come from a least-squares fit of `p^2 = p0^2 (1 -
//! x^2/a^2)` to the nodal pressures (so that `a` is not quantized by the mesh).

mod common;
use common::*;
use voxrs_contact::{ContactOptions, ContactPair};
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::solid::solve_static_with;
use voxrs_fem::{CellKind, NewtonOptions};

const E: f64 = 1e4;
const NU: f64 = 0.3;
const R: f64 = 5.0;

/// (relative error of a, of p0, cell size at the centre [m], Newton iterations).
fn hertz(nx: usize, ny: usize) -> (f64, f64, f64, usize) {
    let (w, hgt) = (2.0, 1.0);
    let mut mesh = structured_rectangle(nx, ny, [-1.0, 0.0], [w, hgt], CellKind::Quad4).unwrap();
    // grade towards the contact: x = sinh(b s)/sinh(b), y = (e^(b t) - 1)/(e^b - 1)
    let b = 3.0f64;
    let nodes: Vec<[f64; 2]> = mesh
        .nodes()
        .iter()
        .map(|p| {
            let x = (b * p[0]).sinh() / b.sinh();
            let y = hgt * ((b * p[1] / hgt).exp() - 1.0) / (b.exp() - 1.0);
            [x, y + (1.0 - y / hgt) * x * x / (2.0 * R)]
        })
        .collect();
    mesh.set_nodes(nodes).unwrap();
    let h_centre = w / nx as f64 * b / b.sinh();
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
    let e_star = E / (1.0 - NU * NU);
    let a_exact = (4.0 * p_total * R / (std::f64::consts::PI * e_star)).sqrt();
    let p0_exact = 2.0 * p_total / (std::f64::consts::PI * a_exact);
    // fit p^2 = A + B x^2 over the closed nodes but the outermost on each side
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
    let (a_fit, p0_fit) = ((-aa / bb).sqrt(), aa.sqrt());
    let ea = (a_fit - a_exact).abs() / a_exact;
    let ep = (p0_fit - p0_exact).abs() / p0_exact;
    eprintln!(
        "Hertz {nx}x{ny}: P = {p_total:.4} N/m, a = {a_fit:.5} (exact {a_exact:.5}, error {:.2}%), \
         p0 = {p0_fit:.3} Pa (exact {p0_exact:.3}, error {:.2}%), {} nodes in contact, \
         centre cell {h_centre:.4} m, {} Newton iterations in {} solves",
        100.0 * ea,
        100.0 * ep,
        pts.len(),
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
