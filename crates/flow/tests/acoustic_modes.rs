//! Helmholtz modes of a 2D rectangle against the closed form, cross modes included:
//! walls rigid, p = 0 on the top side y = Ly. Modes are
//! f = (c / 2 pi) sqrt((m pi / Lx)^2 + ((2n - 1) pi / (2 Ly))^2), m >= 0, n >= 1.

use voxrs_fem::mesh::{distort_interior, structured_rectangle, CellKind};
use voxrs_flow::acoustic::helmholtz_modes;

fn exact(lx: f64, ly: f64, c: f64, count: usize) -> Vec<f64> {
    let mut f = Vec::new();
    for m in 0..6 {
        for n in 1..6 {
            let kx = m as f64 * std::f64::consts::PI / lx;
            let ky = (2 * n - 1) as f64 * std::f64::consts::PI / (2.0 * ly);
            f.push(c / (2.0 * std::f64::consts::PI) * (kx * kx + ky * ky).sqrt());
        }
    }
    f.sort_by(|a, b| a.partial_cmp(b).unwrap());
    f.truncate(count);
    f
}

#[test]
fn rectangle_modes_with_cross_modes_converge_at_second_order() {
    let (lx, ly, c) = (0.03, 0.05, 343.0);
    let want = exact(lx, ly, c, 6);
    let mut errs = Vec::new();
    let mut hs = Vec::new();
    for &n in &[12usize, 24, 48] {
        let mut mesh =
            structured_rectangle(n * 3 / 5, n, [0.0, 0.0], [lx, ly], CellKind::Quad4).unwrap();
        distort_interior(&mut mesh, 0.15, ly / n as f64, 7).unwrap();
        let f = helmholtz_modes(&mesh, c, &["top"], 6)
            .unwrap()
            .frequencies_hz;
        let e = f
            .iter()
            .zip(&want)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        println!("n = {n}: {f:.1?} vs {want:.1?}, worst {e:.2e}");
        errs.push(e);
        hs.push(ly / n as f64);
    }
    let k = errs.len() as f64;
    let lx_: Vec<f64> = hs.iter().map(|h| h.ln()).collect();
    let ly_: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let (mx, my) = (lx_.iter().sum::<f64>() / k, ly_.iter().sum::<f64>() / k);
    let slope = lx_
        .iter()
        .zip(&ly_)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / lx_.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    println!("fitted rate {slope:.2}");
    assert!((slope - 2.0).abs() < 0.25, "rate {slope}");
    assert!(errs[2] < 2e-3);
}
