//! Shared helpers of the fem integration tests: a Poisson solver built only from
//! the public core API, error norms against an exact solution, and rate fitting.

#![allow(dead_code)]

use voxrs_fem::element::CellValues;
use voxrs_fem::kernels::{add_diffusion, add_source};
use voxrs_fem::mesh::{structured_rectangle, CellKind, Mesh};
use voxrs_fem::{Assembler, DirichletBc, DofMap, SparseLu};

/// Solves `-Δu = f` with `u = g` on every boundary tag; returns nodal values.
pub fn solve_poisson<F, G>(mesh: &Mesh, f: F, g: G) -> Vec<f64>
where
    F: Fn([f64; 2]) -> f64 + Sync + Send,
    G: Fn([f64; 2]) -> f64,
{
    let dm = DofMap::new(mesh.n_nodes(), 1).unwrap();
    let (flat, off) = dm.cell_dofs(mesh);
    let mut asm = Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap();
    let pattern = asm.pattern().clone();
    let mut values = vec![0.0; pattern.nnz()];
    let mut rhs = vec![0.0; dm.n_dofs()];
    asm.assemble(
        Some(&mut values),
        Some(&mut rhs),
        || (CellValues::new(4), Vec::new()),
        |(cv, xy), ls| {
            mesh.cell_coords_into(ls.element, xy);
            cv.reinit(mesh.cell_kind(ls.element), xy)?;
            let n = ls.n();
            add_diffusion(cv, 1.0, 1, 0, n, ls.matrix);
            add_source(cv, &f, 1, 0, ls.vector);
            Ok(())
        },
    )
    .unwrap();
    let bc = DirichletBc::new(&pattern, &mesh.exterior_nodes()).unwrap();
    let gv: Vec<f64> = bc.dofs().iter().map(|&d| g(mesh.node(d))).collect();
    bc.apply(&pattern, &mut values, Some(&mut rhs), Some(&gv));
    let mut lu = SparseLu::new(pattern).unwrap();
    lu.factorize(&values).unwrap();
    lu.solve_in_place(&mut rhs).unwrap();
    rhs
}

/// L2 error and H1-seminorm error of the FE function `uh` against `u`, `grad_u`.
pub fn errors<U, DU>(mesh: &Mesh, uh: &[f64], u: U, grad_u: DU) -> (f64, f64)
where
    U: Fn([f64; 2]) -> f64,
    DU: Fn([f64; 2]) -> [f64; 2],
{
    let mut cv = CellValues::new(6);
    let mut xy = Vec::new();
    let (mut e0, mut e1) = (0.0, 0.0);
    for c in 0..mesh.n_cells() {
        mesh.cell_coords_into(c, &mut xy);
        cv.reinit(mesh.cell_kind(c), &xy).unwrap();
        let conn = mesh.cell(c);
        for q in 0..cv.n_points() {
            let (n, g) = (cv.basis(q), cv.gradients(q));
            let mut v = 0.0;
            let mut gv = [0.0; 2];
            for (i, &node) in conn.iter().enumerate() {
                v += n[i] * uh[node];
                gv[0] += g[i][0] * uh[node];
                gv[1] += g[i][1] * uh[node];
            }
            let x = cv.point(q);
            let ge = grad_u(x);
            e0 += (v - u(x)).powi(2) * cv.jxw(q);
            e1 += ((gv[0] - ge[0]).powi(2) + (gv[1] - ge[1]).powi(2)) * cv.jxw(q);
        }
    }
    (e0.sqrt(), e1.sqrt())
}

/// Least-squares slope of `log(err)` against `log(h)`.
pub fn fitted_rate(h: &[f64], err: &[f64]) -> f64 {
    let n = h.len() as f64;
    let lx: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// Unit square mesh mapped by a smooth distortion that keeps the boundary in place.
pub fn distorted_square(n: usize, kind: CellKind, amplitude: f64) -> Mesh {
    let m = structured_rectangle(n, n, [0.0, 0.0], [1.0, 1.0], kind).unwrap();
    let pi2 = 2.0 * std::f64::consts::PI;
    let nodes: Vec<[f64; 2]> = m
        .nodes()
        .iter()
        .map(|p| {
            let s = amplitude * (pi2 * p[0]).sin() * (pi2 * p[1]).sin();
            [p[0] + s, p[1] + 0.5 * s]
        })
        .collect();
    let mut m = m;
    m.set_nodes(nodes).unwrap();
    m
}

/// A mixed mesh: the left half quads, the right half triangles, sharing nodes.
pub fn mixed_mesh(n: usize) -> Mesh {
    let mut left = structured_rectangle(n, n, [0.0, 0.0], [0.5, 1.0], CellKind::Quad4).unwrap();
    let right = structured_rectangle(n, n, [0.5, 0.0], [0.5, 1.0], CellKind::Tri3).unwrap();
    left.merge(&right, 1e-12).unwrap();
    left
}
