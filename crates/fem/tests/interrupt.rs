//! A requested interrupt stops Newton, Lanczos, assembly and mesh generation with
//! `FemError::Interrupted`, and the same calls succeed once it is cleared; sizes that
//! could not be allocated are refused before allocating. The interrupt flag is global,
//! so everything touching it runs in one test (tests of a file run on parallel threads).

use std::sync::Arc;
use voxrs_fem::eigen::{lowest_eigenpairs, EigenOptions};
use voxrs_fem::element::CellValues;
use voxrs_fem::kernels::{add_diffusion, add_mass};
use voxrs_fem::mesh::{structured_rectangle, CellKind, MAX_RECTANGLE_CELLS};
use voxrs_fem::sparse::{CscMatrix, SparsityPattern};
use voxrs_fem::{interrupt, Assembler, DofMap, FemError, Newton, NewtonOptions};
use voxrs_fem::{NonlinearSystem, SolverKind};

/// r(x) = x^2 - 2 (root sqrt 2).
struct Sqrt2;
impl NonlinearSystem for Sqrt2 {
    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jac: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        r[0] = x[0] * x[0] - 2.0;
        if let Some(j) = jac {
            j[0] = 2.0 * x[0];
        }
        Ok(())
    }
}

fn newton_solve() -> voxrs_fem::Result<f64> {
    let p = Arc::new(SparsityPattern::from_element_dofs(1, [&[0usize][..]]).unwrap());
    let mut newton = Newton::new(p, SolverKind::Lu, NewtonOptions::default())?;
    let mut x = vec![3.0];
    newton.solve(&mut Sqrt2, &mut x)?;
    Ok(x[0])
}

/// Stiffness plus mass (`K + M`) and mass of the Neumann Laplacian: the lowest
/// eigenvalue of `(K + M) x = lambda M x` is exactly 1 (the constant).
fn laplace(
    asm: &mut Assembler,
    mesh: &voxrs_fem::Mesh,
) -> voxrs_fem::Result<(CscMatrix, CscMatrix)> {
    let mut k = CscMatrix::zeros(asm.pattern().clone());
    let mut m = CscMatrix::zeros(asm.pattern().clone());
    for (target, mass) in [(&mut k, false), (&mut m, true)] {
        asm.assemble(
            Some(&mut target.values),
            None,
            || (CellValues::new(2), Vec::new()),
            |(cv, xy), ls| {
                mesh.cell_coords_into(ls.element, xy);
                cv.reinit(mesh.cell_kind(ls.element), xy)?;
                let n = ls.n();
                add_mass(cv, 1.0, 1, 0, n, ls.matrix);
                if !mass {
                    add_diffusion(cv, 1.0, 1, 0, n, ls.matrix);
                }
                Ok(())
            },
        )?;
    }
    Ok((k, m))
}

#[test]
fn requested_interrupt_stops_long_loops_and_clearing_it_restores_them() {
    let mesh = structured_rectangle(6, 6, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4).unwrap();
    let dm = DofMap::new(mesh.n_nodes(), 1).unwrap();
    let (flat, off) = dm.cell_dofs(&mesh);
    let mut asm = Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap();
    let (k, m) = laplace(&mut asm, &mesh).unwrap();
    let opts = EigenOptions::default();

    interrupt::request();
    assert!(interrupt::requested());
    assert_eq!(interrupt::check(), Err(FemError::Interrupted));
    assert_eq!(newton_solve(), Err(FemError::Interrupted));
    assert_eq!(laplace(&mut asm, &mesh).unwrap_err(), FemError::Interrupted);
    assert_eq!(
        Assembler::new(dm.n_dofs(), &flat, &off, &[]).unwrap_err(),
        FemError::Interrupted
    );
    assert_eq!(
        lowest_eigenpairs(&k, &m, 3, opts).unwrap_err(),
        FemError::Interrupted
    );
    assert_eq!(
        structured_rectangle(4, 4, [0.0, 0.0], [1.0, 1.0], CellKind::Tri3).unwrap_err(),
        FemError::Interrupted
    );
    assert_eq!(FemError::Interrupted.to_string(), "interrupted");

    interrupt::clear();
    assert!(interrupt::check().is_ok());
    let root = newton_solve().unwrap();
    assert!((root - 2f64.sqrt()).abs() < 1e-12, "{root}");
    let pairs = lowest_eigenpairs(&k, &m, 3, opts).unwrap();
    assert!((pairs.values[0] - 1.0).abs() < 1e-8, "{:?}", pairs.values);
    assert!(structured_rectangle(4, 4, [0.0, 0.0], [1.0, 1.0], CellKind::Tri3).is_ok());
}

#[test]
fn rectangle_too_large_to_allocate_is_refused_before_allocating() {
    // 1e10 cells: the node array alone would be 160 GB; the refusal must come first.
    let e = structured_rectangle(100_000, 100_000, [0.0, 0.0], [1.0, 1.0], CellKind::Quad4)
        .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, FemError::InvalidInput(_)), "{e:?}");
    assert!(
        msg.contains("100000 x 100000") && msg.contains(&MAX_RECTANGLE_CELLS.to_string()),
        "{msg}"
    );
    // nx * ny overflowing usize is refused the same way, not wrapped.
    assert!(structured_rectangle(usize::MAX, 3, [0.0, 0.0], [1.0, 1.0], CellKind::Tri3).is_err());
}

#[test]
fn zero_threads_is_refused_with_the_allowed_range() {
    let msg = voxrs_fem::assembly::init_thread_pool(0)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("0") && msg.contains("at least 1"), "{msg}");
}
