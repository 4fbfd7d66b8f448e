//! Benchmark problems of the core, shared by `benchmarks/` and the bindings.
//!
//! [`fluid_like_system`] assembles, on a structured channel of quads, a
//! nonsymmetric three-field operator with the block structure and scaling of a
//! linearized, stabilized, weakly compressible flow step (velocity mass /dt,
//! viscosity, advection, pressure gradient and divergence, pressure
//! stabilization and compressibility), and times each stage of its solution.

use crate::element::CellValues;
use crate::error::Result;
use crate::mesh::{structured_rectangle, CellKind};
use crate::{Assembler, CscMatrix, DofMap, SparseLu};
use std::time::Instant;

/// Timings (seconds) and sizes of one run of [`fluid_like_system`].
#[derive(Debug, Clone)]
pub struct CoreTimings {
    pub n_cells: usize,
    pub n_dofs: usize,
    pub nnz: usize,
    pub pattern_build_s: f64,
    pub assembly_s: f64,
    pub symbolic_lu_s: f64,
    pub refactor_lu_s: f64,
    pub solve_s: f64,
    /// Relative residual `|A x - b| / |b|` of the solution.
    pub relative_residual: f64,
}

/// The shortest of `repeats` timed runs of `f` [s] (studies and benchmarks).
pub fn best_of(repeats: usize, mut f: impl FnMut()) -> f64 {
    let mut b = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        f();
        b = b.min(t.elapsed().as_secs_f64());
    }
    b
}

/// Builds and solves the benchmark system on an `nx` x `ny` channel of quads
/// (0.2 m x 0.018 m), 3 unknowns per node. Stage times are the best of `repeats`.
/// Returns the timings, the matrix and the right-hand side.
pub fn fluid_like_system(
    nx: usize,
    ny: usize,
    repeats: usize,
) -> Result<(CoreTimings, CscMatrix, Vec<f64>)> {
    let repeats = repeats.max(1);
    let mesh = structured_rectangle(nx, ny, [0.0, 0.0], [0.2, 0.018], CellKind::Quad4)?;
    let dm = DofMap::new(mesh.n_nodes(), 3)?;
    let (flat, off) = dm.cell_dofs(&mesh);
    let best = |f: &mut dyn FnMut() -> Result<()>| -> Result<f64> {
        // The first failure ends the repeats and is returned.
        let mut outcome = Ok(());
        let t = best_of(repeats, || {
            if outcome.is_ok() {
                outcome = f();
            }
        });
        outcome.map(|()| t)
    };
    let mut asm = None;
    let pattern_build_s = best(&mut || {
        asm = Some(Assembler::new(dm.n_dofs(), &flat, &off, &[])?);
        Ok(())
    })?;
    let mut asm = asm.expect("assembler built above");
    let pattern = asm.pattern().clone();
    let mut a = CscMatrix::zeros(pattern.clone());
    let mut rhs = vec![0.0; dm.n_dofs()];
    let (rho, mu, dt): (f64, f64, f64) = (1.205, 1.81351e-5, 1e-4);
    let bulk = rho * 353.0f64.powi(2);
    let assembly_s = best(&mut || {
        asm.assemble(
            Some(&mut a.values),
            Some(&mut rhs),
            || (CellValues::new(2), Vec::new()),
            |(cv, xy), ls| {
                mesh.cell_coords_into(ls.element, xy);
                cv.reinit(mesh.cell_kind(ls.element), xy)?;
                let n = ls.n();
                let nn = cv.n_nodes();
                let area: f64 = (0..cv.n_points()).map(|q| cv.jxw(q)).sum();
                let h = area.sqrt();
                for q in 0..cv.n_points() {
                    let (nb, g, w) = (cv.basis(q), cv.gradients(q), cv.jxw(q));
                    let x = cv.point(q);
                    let b = [2.0 + 5.0 * (x[1] / 0.018), 0.5 * (x[0] * 40.0).sin()];
                    let bn = b[0].hypot(b[1]);
                    let tau = 1.0
                        / ((2.0 / dt).powi(2)
                            + (2.0 * bn / h).powi(2)
                            + (4.0 * mu / rho / (h * h)).powi(2))
                        .sqrt();
                    for i in 0..nn {
                        for j in 0..nn {
                            let m = nb[i] * nb[j];
                            let k = g[i][0] * g[j][0] + g[i][1] * g[j][1];
                            let adv = nb[i] * (b[0] * g[j][0] + b[1] * g[j][1]);
                            let mom = rho * m / dt + mu * k + rho * adv;
                            for c in 0..2 {
                                ls.matrix[(3 * i + c) * n + 3 * j + c] += w * mom;
                                // -(p, div v) and (q, div u)
                                ls.matrix[(3 * i + c) * n + 3 * j + 2] += -w * g[i][c] * nb[j];
                                ls.matrix[(3 * i + 2) * n + 3 * j + c] += w * nb[i] * g[j][c];
                            }
                            ls.matrix[(3 * i + 2) * n + 3 * j + 2] +=
                                w * (tau / rho * k + m / (bulk * dt));
                        }
                        ls.vector[3 * i] += w * nb[i] * (1.0 + x[1]);
                        ls.vector[3 * i + 2] += w * nb[i] * 1e-3;
                    }
                }
                Ok(())
            },
        )
    })?;
    // Dirichlet-free but nonsingular thanks to the mass and compressibility terms.
    let t = Instant::now();
    let mut lu = SparseLu::new(pattern.clone())?;
    let symbolic_lu_s = t.elapsed().as_secs_f64();
    lu.factorize(&a.values)?; // first numeric factorization sizes the buffers
    let refactor_lu_s = best(&mut || lu.factorize(&a.values))?;
    let mut x = rhs.clone();
    let solve_s = best(&mut || {
        x.copy_from_slice(&rhs);
        lu.solve_in_place(&mut x)
    })?;
    let mut ax = vec![0.0; x.len()];
    a.mul_vec(&x, &mut ax);
    let relative_residual =
        crate::sparse::norm2(&ax.iter().zip(&rhs).map(|(p, q)| p - q).collect::<Vec<_>>())
            / crate::sparse::norm2(&rhs);
    Ok((
        CoreTimings {
            n_cells: mesh.n_cells(),
            n_dofs: dm.n_dofs(),
            nnz: pattern.nnz(),
            pattern_build_s,
            assembly_s,
            symbolic_lu_s,
            refactor_lu_s,
            solve_s,
            relative_residual,
        },
        a,
        rhs,
    ))
}
