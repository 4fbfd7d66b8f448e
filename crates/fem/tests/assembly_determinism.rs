//! Parallel assembly equals serial assembly bit for bit, for any thread count,
//! on a mixed mesh with a multi-field, nonsymmetric operator.

mod common;
use common::mixed_mesh;
use voxrs_fem::element::CellValues;
use voxrs_fem::mesh::distort_interior;
use voxrs_fem::{Assembler, DofMap};

fn kernel_assemble(parallel: bool, threads: usize) -> (Vec<f64>, Vec<f64>) {
    let mut mesh = mixed_mesh(12);
    distort_interior(&mut mesh, 0.2, 1.0 / 12.0, 3).unwrap();
    let dm = DofMap::new(mesh.n_nodes(), 3).unwrap();
    let (flat, off) = dm.cell_dofs(&mesh);
    let mut asm = Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap();
    let mut values = vec![0.0; asm.pattern().nnz()];
    let mut rhs = vec![0.0; dm.n_dofs()];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let init = || (CellValues::new(2), Vec::new());
        let kernel = |(cv, xy): &mut (CellValues, Vec<[f64; 2]>),
                      ls: &mut voxrs_fem::LocalSystem<'_>| {
            mesh.cell_coords_into(ls.element, xy);
            cv.reinit(mesh.cell_kind(ls.element), xy)?;
            let n = ls.n();
            let nn = cv.n_nodes();
            for q in 0..cv.n_points() {
                let (nb, g, w) = (cv.basis(q), cv.gradients(q), cv.jxw(q));
                let x = cv.point(q);
                for i in 0..nn {
                    for j in 0..nn {
                        for a in 0..3 {
                            for b in 0..3 {
                                // an irrational, nonsymmetric coupling: rounding differs per term
                                let c = (1.0 + a as f64 * 0.37 + b as f64 * 0.11).sqrt();
                                let v = c * (g[i][0] * g[j][0] + 0.7 * g[i][1] * g[j][1])
                                    + 0.3 * nb[i] * (g[j][0] * x[1] - g[j][1] * x[0]);
                                ls.matrix[(i * 3 + a) * n + j * 3 + b] += w * v;
                            }
                        }
                    }
                    for a in 0..3 {
                        ls.vector[i * 3 + a] += w * nb[i] * (x[0] * 3.1 + a as f64).sin();
                    }
                }
            }
            Ok(())
        };
        if parallel {
            asm.assemble(Some(&mut values), Some(&mut rhs), init, kernel)
                .unwrap();
        } else {
            asm.assemble_serial(Some(&mut values), Some(&mut rhs), init, kernel)
                .unwrap();
        }
    });
    (values, rhs)
}

#[test]
fn parallel_assembly_is_bitwise_equal_to_serial() {
    let (ms, vs) = kernel_assemble(false, 1);
    for threads in [1, 2, 3, 4] {
        let (mp, vp) = kernel_assemble(true, threads);
        let mbits = ms
            .iter()
            .zip(&mp)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        let vbits = vs
            .iter()
            .zip(&vp)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(
            mbits, 0,
            "{threads} threads: {mbits} matrix entries differ in their bits"
        );
        assert_eq!(
            vbits, 0,
            "{threads} threads: {vbits} vector entries differ in their bits"
        );
    }
    // and the assembled operator is not trivial
    assert!(ms.iter().filter(|v| **v != 0.0).count() > ms.len() / 2);
}

#[test]
fn kernel_error_names_lowest_failing_element_and_leaves_output() {
    let mesh = mixed_mesh(4);
    let dm = DofMap::new(mesh.n_nodes(), 1).unwrap();
    let (flat, off) = dm.cell_dofs(&mesh);
    let mut asm = Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap();
    let mut values = vec![7.0; asm.pattern().nnz()];
    let r = asm.assemble(
        Some(&mut values),
        None,
        || (),
        |_, ls| {
            if ls.element == 5 || ls.element == 9 {
                Err(voxrs_fem::FemError::InvalidInput("bad".into()))
            } else {
                Ok(())
            }
        },
    );
    let msg = r.unwrap_err().to_string();
    assert!(msg.contains("element 5"), "{msg}");
    assert!(
        values.iter().all(|v| *v == 7.0),
        "outputs must be untouched on failure"
    );
}
