//! Transient dynamics with HHT-alpha: energy conservation (alpha = 0), Rayleigh
//! damping decay rate, numerical damping of high modes against the spectral radius
//! of the HHT amplification matrix, state save/restore, and the energy drift of a
//! large-deformation free vibration (reported).

use nalgebra::{Complex, Matrix3};
use std::f64::consts::PI;
use voxrs_fem::mesh::{structured_rectangle, CellKind};
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{
    modal, rayleigh_coefficients, solve_static, HhtIntegrator, HhtOptions, MaterialModel,
    SolidMaterial, SolidModel, SolidState,
};

/// A cantilever L = 1 m, h = 0.05 m, clamped on the left, 20 x 2 quads.
fn cantilever(model: MaterialModel, alpha: f64, beta: f64) -> SolidModel {
    let mesh = structured_rectangle(20, 2, [0.0, 0.0], [1.0, 0.05], CellKind::Quad4).unwrap();
    let mat = SolidMaterial::new(model, 1.0e6, 0.3, 1000.0, alpha, beta).unwrap();
    let mut m = SolidModel::new(mesh, &[(0, mat)]).unwrap();
    m.fix("left", &[0, 1]).unwrap();
    m
}

/// Newton to 1e-10 relative (a linear step converges in one iteration to round-off);
/// no line search: for a slender beam the residual norm is dominated by membrane
/// forces and a norm-decrease test rejects good bending steps.
fn tight_newton() -> NewtonOptions {
    NewtonOptions {
        rtol: 1e-10,
        atol: 1e-300,
        line_search: false,
        ..NewtonOptions::default()
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Modal coordinate `phi^T M x` of a mass-normalized shape.
fn modal_coordinate(model: &SolidModel, phi: &[f64], x: &[f64]) -> f64 {
    let mut mx = vec![0.0; x.len()];
    model.mass_matrix().mul_vec(x, &mut mx);
    dot(phi, &mx)
}

#[test]
fn trapezoidal_rule_conserves_energy_of_linear_free_vibration() {
    let mut model = cantilever(MaterialModel::LinearElastic, 0.0, 0.0);
    // Initial state: the static deflection under a tip load, released at rest.
    model.add_traction("right", [0.0, 200.0]).unwrap();
    let mut u0 = vec![0.0; model.n_dofs()];
    solve_static(&mut model, &mut u0, 1, tight_newton()).unwrap();
    let free = cantilever(MaterialModel::LinearElastic, 0.0, 0.0);
    let f1 = modal::natural_frequencies(&free, 1).unwrap().freq_hz[0];
    let dt = 1.0 / (f1 * 40.0);
    let n = free.n_dofs();
    let init = SolidState {
        u: u0,
        v: vec![0.0; n],
        a: vec![0.0; n],
        t_s: 0.0,
    };
    let mut opts = HhtOptions::new(0.0, dt);
    opts.newton = tight_newton();
    let mut hht = HhtIntegrator::new(free, init, opts).unwrap();
    let (k0, w0) = hht.energies().unwrap();
    let e0 = k0 + w0;
    let mut worst: f64 = 0.0;
    let mut max_kinetic: f64 = 0.0;
    for _ in 0..1000 {
        hht.step().unwrap();
        let (k, w) = hht.energies().unwrap();
        worst = worst.max(((k + w) - e0).abs() / e0);
        max_kinetic = max_kinetic.max(k);
    }
    println!(
        "alpha = 0, 1000 steps of T1/40: max relative energy error {worst:.3e} (E0 = {e0:.4e} J/m)"
    );
    assert!(max_kinetic > 0.5 * e0, "the beam did not vibrate");
    assert!(worst < 1e-6, "energy error {worst:e}");
}

#[test]
fn rayleigh_damped_mode_decays_at_the_predicted_rate() {
    let probe = cantilever(MaterialModel::LinearElastic, 0.0, 0.0);
    let modes = modal::natural_frequencies(&probe, 2).unwrap();
    let (f1, f2) = (modes.freq_hz[0], modes.freq_hz[1]);
    // zeta = 0.03 at f1 and 0.05 at f2 (both coefficients non-zero).
    let (alpha, beta) = rayleigh_coefficients(0.03, f1, 0.05, f2).unwrap();
    let model = cantilever(MaterialModel::LinearElastic, alpha, beta);
    let phi = modes.shape(0).to_vec();
    let n = model.n_dofs();
    let init = SolidState {
        u: phi.iter().map(|p| 1e-3 * p).collect(),
        v: vec![0.0; n],
        a: vec![0.0; n],
        t_s: 0.0,
    };
    let steps_per_period = 200;
    let dt = 1.0 / (f1 * steps_per_period as f64);
    let mut opts = HhtOptions::new(0.0, dt);
    opts.newton = tight_newton();
    let mut hht = HhtIntegrator::new(model, init, opts).unwrap();
    let mut q = vec![modal_coordinate(hht.model(), &phi, &hht.state().u)];
    let periods = 8;
    for _ in 0..periods * steps_per_period {
        hht.step().unwrap();
        q.push(modal_coordinate(hht.model(), &phi, &hht.state().u));
    }
    // Peaks of q (parabolic interpolation through the three samples around each).
    let mut peaks = vec![];
    for i in 1..q.len() - 1 {
        if q[i] > q[i - 1] && q[i] >= q[i + 1] && q[i] > 0.0 {
            let (a, b, c) = (q[i - 1], q[i], q[i + 1]);
            let d = 0.5 * (a - c) / (a - 2.0 * b + c);
            peaks.push(b - 0.25 * (a - c) * d);
        }
    }
    assert!(peaks.len() >= 5, "found {} peaks", peaks.len());
    let m = peaks.len() - 1;
    let delta = (peaks[0] / peaks[m]).ln() / m as f64;
    let zeta_measured = delta / (4.0 * PI * PI + delta * delta).sqrt();
    let zeta_predicted = 0.03;
    let rel = (zeta_measured - zeta_predicted).abs() / zeta_predicted;
    println!(
        "mode 1 ({f1:.3} Hz), alpha = {alpha:.4} 1/s, beta = {beta:.4e} s: measured zeta \
         {zeta_measured:.5} from {m} cycles, predicted {zeta_predicted:.5} (error {:.3}%)",
        100.0 * rel
    );
    assert!(rel < 0.01, "damping ratio error {rel}");
}

/// Spectral radius of the HHT amplification matrix at `omega_dt`.
fn hht_spectral_radius(alpha: f64, omega_dt: f64) -> f64 {
    hht_amplification(alpha, omega_dt)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The HHT amplification matrix of an undamped oscillator at `omega_dt`, acting on
/// `(u, dt v, dt^2 a)`.
fn hht_amplification(alpha: f64, omega_dt: f64) -> Matrix3<f64> {
    let gamma = 0.5 * (1.0 - 2.0 * alpha);
    let beta = 0.25 * (1.0 - alpha) * (1.0 - alpha);
    let w2 = omega_dt * omega_dt;
    let l = Matrix3::new(
        (1.0 + alpha) * w2,
        0.0,
        1.0, //
        1.0,
        0.0,
        -beta, //
        0.0,
        1.0,
        -gamma,
    );
    let r = Matrix3::new(
        alpha * w2,
        0.0,
        0.0, //
        1.0,
        1.0,
        0.5 - beta, //
        0.0,
        1.0,
        1.0 - gamma,
    );
    l.try_inverse().unwrap() * r
}

/// Left eigenvector `w` (`w^T A = lambda w^T`) of the principal (largest-modulus)
/// eigenvalue of `a`, as the cross product of two rows of `A^T - lambda I`.
fn principal_left_eigenvector(a: &Matrix3<f64>) -> [Complex<f64>; 3] {
    let lam = a
        .complex_eigenvalues()
        .iter()
        .cloned()
        .max_by(|x, y| x.norm().partial_cmp(&y.norm()).unwrap())
        .unwrap();
    let b = |i: usize, j: usize| -> Complex<f64> {
        Complex::new(a[(j, i)], 0.0) - if i == j { lam } else { Complex::new(0.0, 0.0) }
    };
    let (r0, r1) = ([b(0, 0), b(0, 1), b(0, 2)], [b(1, 0), b(1, 1), b(1, 2)]);
    [
        r0[1] * r1[2] - r0[2] * r1[1],
        r0[2] * r1[0] - r0[0] * r1[2],
        r0[0] * r1[1] - r0[1] * r1[0],
    ]
}

/// Per-step amplitude factor of mode `j` integrated by the finite-element HHT with
/// `alpha` at `omega_j dt = omega_dt`, measured over `steps` steps on the modal state
/// `x_n = (q, dt q', dt^2 q'')` of the transient. The principal component `w^T x_n`
/// (w: the left eigenvector of the principal root of the SDOF amplification matrix)
/// isolates the physical root from the spurious one, so `|w^T x_n|` decays exactly
/// geometrically if the finite-element run follows HHT theory.
fn measured_decay(alpha: f64, j: usize, omega_dt: f64, steps: usize) -> (f64, f64) {
    let probe = cantilever(MaterialModel::LinearElastic, 0.0, 0.0);
    let modes = modal::natural_frequencies(&probe, j + 1).unwrap();
    let omega = modes.omega_rad_s[j];
    let phi = modes.shape(j).to_vec();
    let dt = omega_dt / omega;
    let n = probe.n_dofs();
    let init = SolidState {
        u: phi.clone(),
        v: vec![0.0; n],
        a: vec![0.0; n],
        t_s: 0.0,
    };
    let mut opts = HhtOptions::new(alpha, dt);
    opts.newton = tight_newton();
    let mut hht = HhtIntegrator::new(probe, init, opts).unwrap();
    let w = principal_left_eigenvector(&hht_amplification(alpha, omega_dt));
    let mut amp = vec![];
    for _ in 0..steps {
        hht.step().unwrap();
        let s = hht.state();
        let q = modal_coordinate(hht.model(), &phi, &s.u);
        let qv = dt * modal_coordinate(hht.model(), &phi, &s.v);
        let qa = dt * dt * modal_coordinate(hht.model(), &phi, &s.a);
        amp.push((w[0] * q + w[1] * qv + w[2] * qa).norm());
    }
    let m = (steps - 1) as f64;
    ((amp[steps - 1] / amp[0]).powf(1.0 / m), omega)
}

#[test]
fn hht_alpha_damps_high_modes_as_its_spectral_radius_says() {
    let alpha = -0.3;
    // The infinite-frequency limit of the theory: rho_inf = (1 + alpha) / (1 - alpha).
    let rho_inf = hht_spectral_radius(alpha, 1e6);
    assert!(
        (rho_inf - (1.0 + alpha) / (1.0 - alpha)).abs() < 1e-6,
        "rho_inf {rho_inf}"
    );
    // The 8th mode at several omega dt: the measured decay follows the theory.
    for omega_dt in [0.2, 0.8, 1.5, 3.0] {
        let theory = hht_spectral_radius(alpha, omega_dt);
        // Stop when the mode has decayed to 1e-6 of its start (the shape from the
        // eigen solver carries other modes at about its residual, 1e-7, which the
        // high mode must stay well above).
        let steps = ((1e-6f64.ln() / theory.ln()).ceil() as usize).clamp(20, 300);
        let (rho, omega) = measured_decay(alpha, 7, omega_dt, steps);
        let rel = ((1.0 - rho) - (1.0 - theory)).abs() / (1.0 - theory);
        println!(
            "mode 8 (omega = {omega:.1} rad/s), omega dt = {omega_dt}: measured per-step \
             amplitude factor {rho:.6} over {steps} steps, HHT spectral radius {theory:.6} \
             (relative error in 1 - rho {rel:.1e})"
        );
        assert!(
            rel < 0.01,
            "omega dt {omega_dt}: measured {rho}, theory {theory}"
        );
    }
    // The lowest mode at the same time step as omega_8 dt = 1.5 is hardly damped.
    let probe = cantilever(MaterialModel::LinearElastic, 0.0, 0.0);
    let w = modal::natural_frequencies(&probe, 8).unwrap().omega_rad_s;
    let low = 1.5 * w[0] / w[7];
    let (rho_low, _) = measured_decay(alpha, 0, low, 300);
    let theory_low = hht_spectral_radius(alpha, low);
    println!(
        "mode 1 at the same dt (omega dt = {low:.4}): per-step factor {rho_low:.7}, \
         theory {theory_low:.9}"
    );
    let rel_low = ((1.0 - rho_low) - (1.0 - theory_low)).abs() / (1.0 - theory_low);
    assert!(
        rel_low < 0.01 && 1.0 - theory_low < 1e-5,
        "low mode: {rho_low} vs {theory_low}"
    );
    // And alpha = 0 does not damp at all.
    let (rho0, _) = measured_decay(0.0, 7, 1.5, 200);
    println!("alpha = 0, mode 8 at omega dt = 1.5: per-step factor {rho0:.9}");
    assert!((rho0 - 1.0).abs() < 1e-6);
}

#[test]
fn saved_state_restores_the_trajectory_exactly() {
    let mut model = cantilever(MaterialModel::StVenantKirchhoff, 5.0, 1e-4);
    model.add_pressure("top", 500.0).unwrap();
    let n = model.n_dofs();
    let mut hht =
        HhtIntegrator::new(model, SolidState::zeros(n), HhtOptions::new(-0.1, 1e-3)).unwrap();
    for _ in 0..5 {
        hht.step().unwrap();
    }
    let saved = hht.state().clone();
    for _ in 0..5 {
        hht.step().unwrap();
    }
    let first = hht.state().clone();
    hht.set_state(saved).unwrap();
    for _ in 0..5 {
        hht.step().unwrap();
    }
    assert_eq!(hht.state(), &first);
    assert!(first.u.iter().any(|v| v.abs() > 1e-6), "nothing moved");
}

#[test]
fn large_deformation_free_vibration_energy_drift_is_small() {
    // SVK cantilever released from a large static deflection (tip ~ 0.3 L).
    let mut loaded = cantilever(MaterialModel::StVenantKirchhoff, 0.0, 0.0);
    let ei = 1.0e6 * 0.05f64.powi(3) / 12.0 / (1.0 - 0.3 * 0.3);
    loaded
        .add_traction("right", [0.0, 1.0 * ei / 0.05])
        .unwrap();
    let mut u0 = vec![0.0; loaded.n_dofs()];
    solve_static(&mut loaded, &mut u0, 4, tight_newton()).unwrap();
    let free = cantilever(MaterialModel::StVenantKirchhoff, 0.0, 0.0);
    let f1 = modal::natural_frequencies(&free, 1).unwrap().freq_hz[0];
    let n = free.n_dofs();
    let tip_rise = u0.iter().skip(1).step_by(2).cloned().fold(0.0, f64::max);
    let init = SolidState {
        u: u0,
        v: vec![0.0; n],
        a: vec![0.0; n],
        t_s: 0.0,
    };
    // T1/200: with T1/40 the tip moves so far in one step that Newton's first
    // iterate inverts elements (the step is then refused with an error).
    let mut opts = HhtOptions::new(0.0, 1.0 / (f1 * 200.0));
    opts.newton = tight_newton();
    let mut hht = HhtIntegrator::new(free, init, opts).unwrap();
    let (k0, w0) = hht.energies().unwrap();
    let e0 = k0 + w0;
    let mut worst: f64 = 0.0;
    let mut iters = 0;
    for _ in 0..1000 {
        iters += hht.step().unwrap().newton_iterations;
        let (k, w) = hht.energies().unwrap();
        worst = worst.max(((k + w) - e0).abs() / e0);
    }
    println!(
        "SVK, tip deflection {tip_rise:.3} m of 1 m, alpha = 0, 1000 steps of T1/200: max relative \
         energy drift {worst:.3e}, {:.2} Newton iterations per step",
        iters as f64 / 1000.0
    );
    assert!(worst < 0.01, "energy drift {worst}");
}

#[test]
fn steps_taken_in_halves_converge_to_the_fine_trajectory() {
    // The same 8 ms of a pressure-loaded SVK cantilever with dt = 1 ms, then dt/2,
    // dt/4 (or dt/16, the reference) set on the integrator after 4 steps, as a
    // coupled step retried in sub-steps does. The difference to the reference falls
    // with each halving (measured 2.2e-6, 1.1e-6, 3.5e-7 m: the sudden load excites
    // modes no step here resolves, so the rate is below the asymptotic 4).
    let run = |parts: usize| {
        let mut model = cantilever(MaterialModel::StVenantKirchhoff, 5.0, 1e-4);
        model.add_pressure("top", 500.0).unwrap();
        let n = model.n_dofs();
        let mut opts = HhtOptions::new(-0.1, 1e-3);
        opts.newton = tight_newton();
        let mut hht = HhtIntegrator::new(model, SolidState::zeros(n), opts).unwrap();
        for _ in 0..4 {
            hht.step().unwrap();
        }
        hht.set_time_step(1e-3 / parts as f64).unwrap();
        for _ in 0..4 * parts {
            hht.step().unwrap();
        }
        assert!((hht.state().t_s - 8e-3).abs() < 1e-12);
        hht.set_time_step(1e-3).unwrap();
        assert_eq!(hht.options().dt_s, 1e-3);
        hht.state().u.clone()
    };
    let (u1, u2, u4, u8) = (run(1), run(2), run(4), run(16));
    let diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let (d1, d2) = (diff(&u1, &u8), diff(&u2, &u8));
    let d4 = diff(&u4, &u8);
    assert!(d1 > 0.0 && u8.iter().any(|v| v.abs() > 1e-6));
    assert!(d2 < 0.7 * d1 && d4 < 0.5 * d2, "{d1:e} {d2:e} {d4:e}");
    // A bad step is refused and changes nothing.
    let model = cantilever(MaterialModel::LinearElastic, 0.0, 0.0);
    let n = model.n_dofs();
    let mut hht =
        HhtIntegrator::new(model, SolidState::zeros(n), HhtOptions::new(0.0, 1e-3)).unwrap();
    assert!(hht
        .set_time_step(0.0)
        .unwrap_err()
        .to_string()
        .contains("time step"));
    assert_eq!(hht.options().dt_s, 1e-3);
}
