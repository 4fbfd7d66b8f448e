//! Micro-benchmark of the flow element kernel (`voxrs_flow::ns::cell_residual`): time
//! per call with and without the Jacobian, one thread, on one cell of each kind (a
//! slightly sheared cell of 1 mm, air, dt = 1e-4 s, SUPG/PSPG/LSIC on), best of 5 runs
//! of 200 000 calls; and the geometry it needs (`CellValues::reinit`: basis gradients
//! and weights on the cell). `cargo run --release -p voxrs-flow --example kernel_bench`.
//! Figures: `docs/flow.md` (benchmark section).
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::CellKind;
use voxrs_flow::ns::{cell_residual, cell_values_for, CellInput, KernelParams};

fn main() {
    let p = KernelParams {
        rho0: 1.205,
        bulk_modulus: 1.42e5,
        mu: 1.81e-5,
        dt: 1e-4,
        c_rate: 2e4,
        c_state: 0.5,
        c_state_p: 0.5,
        supg_pspg: 1.0,
        lsic: 1.0,
        ideal_gas: None,
        pspg: 1.0,
        linearized: false,
    };
    for kind in [
        CellKind::Tri3,
        CellKind::Quad4,
        CellKind::Tri6,
        CellKind::Quad9,
    ] {
        let mesh = structured_rectangle(1, 1, [0.0, 0.0], [1e-3, 1e-3], kind).unwrap();
        let coords: Vec<[f64; 2]> = mesh
            .cell(0)
            .iter()
            .map(|&n| {
                let [x, y] = mesh.nodes()[n];
                [x + 0.1 * y, y]
            })
            .collect();
        let nn = coords.len();
        let mut cv = cell_values_for(kind);
        cv.reinit(kind, &coords).unwrap();
        let state: Vec<f64> = (0..3 * nn).map(|k| 0.1 * (k as f64).sin()).collect();
        let rate: Vec<f64> = (0..3 * nn).map(|k| 10.0 * (k as f64).cos()).collect();
        let (w, vt) = (vec![[0.0; 2]; nn], vec![[0.1, 0.02]; nn]);
        let input = CellInput {
            coords: &coords,
            state: &state,
            rate: &rate,
            mesh_velocity: &w,
            tau_velocity: &vt,
            tau_pressure: &[],
            sources: None,
            drag: 0.0,
        };
        let mut res = vec![0.0; 3 * nn];
        let mut jac = vec![0.0; 9 * nn * nn];
        let calls = 200_000;
        let mut time = |with_jac: bool| {
            voxrs_fem::bench::best_of(5, || {
                for _ in 0..calls {
                    let j = if with_jac {
                        Some(jac.as_mut_slice())
                    } else {
                        None
                    };
                    cell_residual(&cv, &p, std::hint::black_box(&input), &mut res, j);
                }
            }) / calls as f64
        };
        let (tj, tr) = (time(true), time(false));
        let tg = voxrs_fem::bench::best_of(5, || {
            for _ in 0..calls {
                cv.reinit(kind, std::hint::black_box(&coords)).unwrap();
            }
        }) / calls as f64;
        println!(
            "{kind:?}: residual + Jacobian {:.3} us, residual {:.3} us, geometry (CellValues::reinit) {:.3} us",
            tj * 1e6,
            tr * 1e6,
            tg * 1e6
        );
    }
}
