//! A classic FSI check with an exact answer, on the general coupling (any fluid and
//! solid meshes sharing a tagged interface): the "fluid piston". A channel of
//! incompressible liquid, driven by a pressure step at its inlet, ends on an elastic
//! block clamped at its far end; slip walls, so the liquid moves as a rigid column
//! and the block in uniaxial strain. The block's interface
//!
//! * settles at `u_s = p L_s / M`, `M = E (1 - nu) / ((1 + nu)(1 - 2 nu))`;
//! * oscillates about it at `omega = k c_s`, `c_s = sqrt(M / rho_s)`, where
//!   `k L_s tan(k L_s) = rho_s L_s / (rho_f L_f)` (a bar with the liquid column as
//!   the added mass at its end).
//!
//! With the added mass five times the block's mass the explicit staggered scheme is
//! unstable (the classic added-mass instability); the implicit scheme with Aitken
//! relaxation or with IQN-ILS converges and reproduces both numbers (IQN-ILS in fewer
//! sub-iterations).

use std::sync::Arc;
use voxrs_coupling::{
    Acceleration, CouplingOptions, InterfaceMap, InterfacePredictor, Scheme, Simulation,
};
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::solid::{
    HhtIntegrator, HhtOptions, MaterialModel, SolidMaterial, SolidModel, SolidState,
};
use voxrs_fem::CellKind;
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::mesh_motion::{MeshMotion, MeshMotionOptions};
use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode};
use voxrs_flow::state::FlowModel;

const H: f64 = 0.01;
const LF: f64 = 0.05;
const LS: f64 = 0.01;
const RHO_F: f64 = 1000.0;
const RHO_S: f64 = 1000.0;
const E: f64 = 1e5;
const NU: f64 = 0.3;
const P: f64 = 100.0;
const DT: f64 = 1e-4;

fn piston(scheme: Scheme, acceleration: Acceleration) -> (Simulation, usize) {
    piston_with(scheme, acceleration, 50, 1e-14)
}

fn piston_with(
    scheme: Scheme,
    acceleration: Acceleration,
    max_subiterations: usize,
    tolerance_m: f64,
) -> (Simulation, usize) {
    let fluid =
        Arc::new(structured_rectangle(40, 4, [0.0, 0.0], [LF, H], CellKind::Quad4).unwrap());
    let solid_mesh = structured_rectangle(10, 4, [LF, 0.0], [LS, H], CellKind::Quad4).unwrap();
    let air = Air {
        density_kg_m3: RHO_F,
        viscosity_pa_s: 1e-3,
        ..Air::paper_36c()
    };
    let opts = FlowOptions {
        model: FlowModel::Incompressible,
        air,
        dt: DT,
        linear_solver: LinearSolverMode::Direct,
        ..Default::default()
    };
    let bcs = vec![
        BoundaryCondition::pressure("left", P),
        BoundaryCondition::slip("top", 1),
        BoundaryCondition::slip("bottom", 1),
        BoundaryCondition::MovingWall {
            tag: "right".into(),
        },
    ];
    let flow = FlowSolver::new(fluid.clone(), opts, bcs).unwrap();
    let motion = MeshMotion::new(fluid.clone(), MeshMotionOptions::default(), None).unwrap();
    let mat = SolidMaterial::new(MaterialModel::LinearElastic, E, NU, RHO_S, 0.0, 0.0).unwrap();
    let mut model = SolidModel::new(solid_mesh.clone(), &[(0, mat)]).unwrap();
    model.fix("right", &[0, 1]).unwrap();
    model.fix("top", &[1]).unwrap();
    model.fix("bottom", &[1]).unwrap();
    let n = model.n_dofs();
    let solid =
        HhtIntegrator::new(model, SolidState::zeros(n), HhtOptions::new(-0.05, DT)).unwrap();
    let interface = InterfaceMap::new(&fluid, "right", &solid_mesh, "left", 1e-12).unwrap();
    // The interface node at mid-height.
    let probe = solid_mesh
        .tag_nodes("left")
        .unwrap()
        .into_iter()
        .find(|&k| (solid_mesh.node(k)[1] - 0.5 * H).abs() < 1e-12)
        .unwrap();
    let options = CouplingOptions {
        scheme,
        predictor: InterfacePredictor::Linear,
        tolerance: 1e-6,
        tolerance_m,
        max_subiterations,
        acceleration,
        ..Default::default()
    };
    let sim = Simulation::new(flow, solid, motion, interface, "right", None, options).unwrap();
    (sim, probe)
}

fn exact() -> (f64, f64) {
    let m = E * (1.0 - NU) / ((1.0 + NU) * (1.0 - 2.0 * NU));
    let u_static = P * LS / m;
    let ratio = RHO_S * LS / (RHO_F * LF);
    // k L tan(k L) = ratio on (0, pi/2), by bisection.
    let (mut a, mut b) = (1e-9, std::f64::consts::FRAC_PI_2 - 1e-9);
    for _ in 0..200 {
        let c = 0.5 * (a + b);
        if c * c.tan() < ratio {
            a = c
        } else {
            b = c
        }
    }
    let kl = 0.5 * (a + b);
    let omega = kl / LS * (m / RHO_S).sqrt();
    (u_static, omega / (2.0 * std::f64::consts::PI))
}

/// Runs the implicit piston: its frequency, mean deflection and sub-iterations a step.
fn implicit_piston(acceleration: Acceleration) -> (f64, f64, f64) {
    let (u_static, _) = exact();
    let (mut sim, probe) = piston(Scheme::Implicit, acceleration);
    let mut t = Vec::new();
    let mut u = Vec::new();
    let mut sub = 0;
    let steps = 500; // about four periods
    for _ in 0..steps {
        let r = sim.step().unwrap();
        sub += r.subiterations;
        t.push(sim.time());
        u.push(sim.solid().state().u[2 * probe]);
    }
    // Period from the upward crossings of the static value (linear interpolation).
    let mut ups = Vec::new();
    for k in 1..u.len() {
        let (a, b) = (u[k - 1] - u_static, u[k] - u_static);
        if a < 0.0 && b >= 0.0 {
            ups.push(t[k - 1] + DT * a / (a - b));
        }
    }
    assert!(ups.len() >= 3, "{} crossings", ups.len());
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let mean: f64 = u.iter().sum::<f64>() / u.len() as f64;
    // The force balance: the liquid pushes the block with p h at rest.
    let fx: f64 = sim.interface_forces().iter().step_by(2).sum();
    assert!(fx > 0.0);
    (1.0 / period, mean, sub as f64 / steps as f64)
}

#[test]
fn implicit_coupling_gives_the_static_deflection_and_the_added_mass_frequency() {
    let (u_static, f_exact) = exact();
    let mut subs = Vec::new();
    for acc in [Acceleration::Aitken, Acceleration::IqnIls] {
        let (f, mean, sub) = implicit_piston(acc);
        println!(
            "fluid piston, {}: f = {f:.3} Hz (exact {f_exact:.3}), mean u = {mean:.4e} m (static {u_static:.4e}), {sub:.2} sub-iterations a step",
            acc.name()
        );
        assert!(
            (f / f_exact - 1.0).abs() < 0.02,
            "{}: f = {f}, exact {f_exact}",
            acc.name()
        );
        assert!(
            (mean / u_static - 1.0).abs() < 0.05,
            "{}: mean {mean}, static {u_static}",
            acc.name()
        );
        subs.push(sub);
    }
    // The quasi-Newton model of the interface needs fewer passes than relaxation.
    assert!(
        subs[1] < subs[0],
        "sub-iterations: Aitken {}, IQN-ILS {}",
        subs[0],
        subs[1]
    );
}

#[test]
fn explicit_coupling_shows_the_added_mass_instability() {
    let (u_static, _) = exact();
    let (mut sim, probe) = piston(Scheme::Explicit, Acceleration::Aitken);
    let mut worst: f64 = 0.0;
    let mut failed = false;
    for _ in 0..200 {
        let (t_before, u_before) = (sim.time(), sim.solid().state().u.clone());
        match sim.step() {
            Ok(_) => {
                let u = sim.solid().state().u[2 * probe];
                if !u.is_finite() {
                    failed = true;
                    break;
                }
                worst = worst.max((u - u_static).abs());
            }
            Err(e) => {
                // A failed step names its phase and leaves the state at its start.
                assert!(e.to_string().contains("failed in the"), "{e}");
                assert_eq!(sim.time(), t_before);
                assert_eq!(sim.solid().state().u, u_before);
                failed = true;
                break;
            }
        }
    }
    // Either it broke down, or it grew far beyond the physical amplitude (2 u_s at most).
    assert!(
        failed || worst > 10.0 * u_static,
        "explicit stayed bounded: {worst:.3e}"
    );
}

/// Implicit sub-iterations capped below what some steps need: those steps are taken
/// again as 2 (or 4) coupled sub-steps, each converged, and the run goes on with the
/// same physics.
#[test]
fn steps_whose_sub_iterations_do_not_converge_are_taken_in_parts() {
    let (u_static, f_exact) = exact();
    let (mut sim, probe) = piston_with(Scheme::Implicit, Acceleration::Aitken, 3, 1e-12);
    let mut cut = 0;
    let mut t = Vec::new();
    let mut u = Vec::new();
    for _ in 0..300 {
        let r = sim.step().unwrap();
        if r.coupled_substeps > 1 {
            cut += 1;
        }
        t.push(sim.time());
        u.push(sim.solid().state().u[2 * probe]);
    }
    assert!(cut > 0, "no step was cut");
    assert!((sim.time() - 300.0 * DT).abs() < 1e-12);
    let mut ups = Vec::new();
    for k in 1..u.len() {
        let (a, b) = (u[k - 1] - u_static, u[k] - u_static);
        if a < 0.0 && b >= 0.0 {
            ups.push(t[k - 1] + DT * a / (a - b));
        }
    }
    let f = (ups.len() - 1) as f64 / (ups[ups.len() - 1] - ups[0]);
    println!("fluid piston, 3 sub-iterations at most: {cut} of 300 steps cut, f = {f:.3} Hz (exact {f_exact:.3})");
    assert!((f / f_exact - 1.0).abs() < 0.02, "f = {f}, exact {f_exact}");
}
