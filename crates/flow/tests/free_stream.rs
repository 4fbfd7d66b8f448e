//! Free-stream preservation on a mesh moved by a large smooth motion (the discrete
//! geometric conservation law of the convective ALE form).

mod common;
use common::*;
use voxrs_fem::CellKind;
use voxrs_flow::state::FlowModel;

fn run(model: FlowModel, kind: CellKind) -> f64 {
    let (l, h) = (0.02, 0.01);
    free_stream_deviation(channel(16, 8, l, h, kind, 0.2), model, (l, h), 40)
}

#[test]
fn uniform_flow_stays_uniform_on_a_moving_mesh() {
    for model in [FlowModel::Compressible, FlowModel::Incompressible] {
        for kind in [CellKind::Quad4, CellKind::Tri3] {
            let e = run(model, kind);
            println!("{model:?} {kind:?}: max deviation from uniform flow {e:.3e}");
            assert!(e < 1e-10, "{e}");
        }
    }
}
