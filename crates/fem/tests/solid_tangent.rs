//! The consistent tangent equals central finite differences of the internal force
//! (and the internal force those of the stored energy), for every material x element
//! type, and the follower-pressure stiffness those of the pressure load.

use voxrs_fem::mesh::{distort_interior, structured_rectangle, CellKind, Mesh};
use voxrs_fem::solid::{MaterialModel, QuadFormulation, SolidMaterial, SolidModel};

fn mesh(kind: CellKind) -> Mesh {
    let mut m = structured_rectangle(3, 2, [0.0, 0.0], [1.5, 1.0], kind).unwrap();
    distort_interior(&mut m, 0.2, 0.5, 7).unwrap();
    m
}

/// A smooth, sizeable displacement field (rotation ~0.3 rad plus stretch).
fn displacement(m: &Mesh) -> Vec<f64> {
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let mut u = vec![0.0; 2 * m.n_nodes()];
    for (n, p) in m.nodes().iter().enumerate() {
        let (x, y) = (p[0], p[1]);
        let xr = c * x - s * y + 0.1 * x * y + 0.05 * y * y;
        let yr = s * x + c * y - 0.08 * x * x + 0.03 * x * y;
        u[2 * n] = xr - x;
        u[2 * n + 1] = yr - y;
    }
    u
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt();
    let n: f64 = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    d / n
}

/// Dense jacobian of `f` by central differences.
fn fd_jacobian(n: usize, u: &[f64], h: f64, mut f: impl FnMut(&[f64], &mut [f64])) -> Vec<f64> {
    let mut jac = vec![0.0; n * n];
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let mut x = u.to_vec();
    for j in 0..n {
        x[j] = u[j] + h;
        f(&x, &mut fp);
        x[j] = u[j] - h;
        f(&x, &mut fm);
        x[j] = u[j];
        for i in 0..n {
            jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    jac
}

#[test]
fn tangent_matches_central_differences_for_each_material_and_element() {
    let cases = [
        (CellKind::Quad4, QuadFormulation::FBar, "quad4 F-bar"),
        (CellKind::Quad4, QuadFormulation::Standard, "quad4 standard"),
        (CellKind::Tri3, QuadFormulation::FBar, "tri3"),
    ];
    for model_kind in [
        MaterialModel::LinearElastic,
        MaterialModel::StVenantKirchhoff,
        MaterialModel::NeoHookean,
    ] {
        for (kind, form, name) in cases {
            let m = mesh(kind);
            let mat = SolidMaterial::undamped(model_kind, 1.0e4, 0.45, 1000.0).unwrap();
            let mut model = SolidModel::with_formulation(m.clone(), &[(0, mat)], form).unwrap();
            let u = displacement(&m);
            let n = model.n_dofs();
            let k = model.tangent_matrix(&u).unwrap().to_dense();
            let fd = fd_jacobian(n, &u, 1e-6, |x, f| {
                model.internal_force(x, Some(f), None).unwrap()
            });
            let e = rel_err(&fd, &k);
            println!("{model_kind:?} {name}: |K_fd - K| / |K| = {e:.2e}");
            assert!(e < 1e-6, "{model_kind:?} {name}: relative error {e:.2e}");
            // Symmetric (hyperelastic, variational F-bar).
            let asym: f64 = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| (k[i * n + j] - k[j * n + i]).abs())
                .fold(0.0, f64::max);
            let kmax = k.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            assert!(
                asym < 1e-10 * kmax,
                "{model_kind:?} {name}: asymmetry {asym:e}"
            );
            // Internal force = gradient of the stored energy.
            let mut f = vec![0.0; n];
            model.internal_force(&u, Some(&mut f), None).unwrap();
            let mut grad = vec![0.0; n];
            let mut x = u.clone();
            let h = 1e-6;
            for j in 0..n {
                x[j] = u[j] + h;
                let wp = model.strain_energy(&x).unwrap();
                x[j] = u[j] - h;
                let wm = model.strain_energy(&x).unwrap();
                x[j] = u[j];
                grad[j] = (wp - wm) / (2.0 * h);
            }
            let eg = rel_err(&grad, &f);
            println!("{model_kind:?} {name}: |f_fd - f_int| / |f_int| = {eg:.2e}");
            assert!(eg < 1e-6, "{model_kind:?} {name}: force vs energy {eg:.2e}");
        }
    }
}

#[test]
fn follower_pressure_tangent_matches_central_differences() {
    for kind in [CellKind::Quad4, CellKind::Tri3] {
        let m = mesh(kind);
        let mat = SolidMaterial::undamped(MaterialModel::NeoHookean, 1.0e4, 0.3, 1000.0).unwrap();
        let mut model = SolidModel::new(m.clone(), &[(0, mat)]).unwrap();
        model.add_pressure("top", 2.5e3).unwrap();
        model.add_pressure("right", -1.0e3).unwrap();
        model.add_traction("bottom", [100.0, -50.0]).unwrap();
        let u = displacement(&m);
        let n = model.n_dofs();
        // Residual r(u) = f_int(u) - f_ext(u); its Jacobian K_T - K_ext.
        let mut jac = vec![0.0; model.pattern().nnz()];
        let mut r = vec![0.0; n];
        model
            .internal_force(&u, Some(&mut r), Some(&mut jac))
            .unwrap();
        let mut fext = vec![0.0; n];
        model.external_force(&u, 1.0, &mut fext, Some(&mut jac));
        let mut kmat = voxrs_fem::CscMatrix::zeros(model.pattern().clone());
        kmat.values = jac;
        let k = kmat.to_dense();
        let fd = fd_jacobian(n, &u, 1e-6, |x, f| {
            model.internal_force(x, Some(f), None).unwrap();
            let mut fe = vec![0.0; f.len()];
            model.external_force(x, 1.0, &mut fe, None);
            for (a, b) in f.iter_mut().zip(&fe) {
                *a -= b;
            }
        });
        let e = rel_err(&fd, &k);
        // The pressure part alone, to make sure it is not swamped by f_int.
        let mut jp = vec![0.0; model.pattern().nnz()];
        let mut tmp = vec![0.0; n];
        model.external_force(&u, 1.0, &mut tmp, Some(&mut jp));
        let mut kp = voxrs_fem::CscMatrix::zeros(model.pattern().clone());
        kp.values = jp;
        let kp = kp.to_dense();
        let fdp = fd_jacobian(n, &u, 1e-6, |x, f| {
            model.external_force(x, 1.0, f, None);
            f.iter_mut().for_each(|v| *v = -*v);
        });
        let ep = rel_err(&fdp, &kp);
        println!("{kind:?}: residual Jacobian error {e:.2e}, pressure stiffness error {ep:.2e}");
        assert!(e < 1e-6 && ep < 1e-6, "{kind:?}: {e:.2e} {ep:.2e}");
        assert!(
            kp.iter().any(|v| v.abs() > 100.0),
            "pressure stiffness is not exercised"
        );
    }
}
