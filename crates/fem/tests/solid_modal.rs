//! Modal analysis: a slender cantilever's lowest bending frequencies against
//! Euler–Bernoulli theory, convergent under refinement; shapes mass-normalized and
//! zero where constrained.
//!
//! L = 1 m, h = 0.02 m (L/h = 50, shear and rotary inertia change the first three
//! frequencies by under 0.4%), plane strain with nu = 0 (beam modulus E), E = 1e7 Pa,
//! rho = 1000 kg/m^3: `f_k = (beta_k L)^2 / (2 pi L^2) sqrt(E I / (rho A))` with
//! `beta_k L = 1.875104, 4.694091, 7.854757`, `I = h^3/12`, `A = h` per unit depth.

use std::f64::consts::PI;
use voxrs_fem::mesh::{structured_rectangle, CellKind};
use voxrs_fem::solid::{modal, MaterialModel, SolidMaterial, SolidModel};

fn cantilever_modes(nx: usize, ny: usize, n: usize) -> (SolidModel, modal::Modes) {
    let mesh = structured_rectangle(nx, ny, [0.0, 0.0], [1.0, 0.02], CellKind::Quad4).unwrap();
    let mat = SolidMaterial::undamped(MaterialModel::StVenantKirchhoff, 1e7, 0.0, 1000.0).unwrap();
    let mut model = SolidModel::new(mesh, &[(0, mat)]).unwrap();
    model.fix("left", &[0, 1]).unwrap();
    let modes = modal::natural_frequencies(&model, n).unwrap();
    (model, modes)
}

#[test]
fn cantilever_frequencies_converge_to_euler_bernoulli() {
    let (e, rho, h, l): (f64, f64, f64, f64) = (1e7, 1000.0, 0.02, 1.0);
    let c = (e * h * h * h / 12.0 / (rho * h)).sqrt() / (2.0 * PI * l * l);
    let analytic: Vec<f64> = [1.875104, 4.694091, 7.854757]
        .iter()
        .map(|b: &f64| b * b * c)
        .collect();
    let mut last_errors = vec![f64::INFINITY; 3];
    for (nx, ny) in [(50, 2), (100, 4), (200, 8), (400, 8)] {
        let (model, modes) = cantilever_modes(nx, ny, 3);
        let errors: Vec<f64> = (0..3)
            .map(|k| (modes.freq_hz[k] - analytic[k]).abs() / analytic[k])
            .collect();
        println!(
            "{nx} x {ny}: f = {:.4?} Hz, Euler-Bernoulli {:.4?} Hz, errors {:.3?} %",
            modes.freq_hz,
            analytic,
            errors.iter().map(|e| 100.0 * e).collect::<Vec<_>>()
        );
        for k in 0..3 {
            assert!(errors[k] < last_errors[k], "mode {k} does not converge");
        }
        last_errors = errors;
        // Mass-normalized, M-orthogonal, zero at constrained dofs.
        let m = model.mass_matrix();
        let mut mx = vec![0.0; model.n_dofs()];
        for i in 0..3 {
            m.mul_vec(modes.shape(i), &mut mx);
            for j in 0..3 {
                let p: f64 = modes.shape(j).iter().zip(&mx).map(|(a, b)| a * b).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((p - want).abs() < 1e-8, "phi_{j}^T M phi_{i} = {p}");
            }
            for &d in model.dirichlet().dofs() {
                assert_eq!(modes.shape(i)[d], 0.0);
            }
        }
    }
    assert!(
        last_errors.iter().all(|&e| e < 0.01),
        "finest errors {last_errors:?}"
    );
}

#[test]
fn modal_rejects_bad_mode_counts() {
    let (model, _) = cantilever_modes(4, 1, 1);
    assert!(modal::natural_frequencies(&model, 0).is_err());
    assert!(modal::natural_frequencies(&model, 10_000).is_err());
}
