//! The extra-contribution hook of the solid solvers: a spring to the ground added
//! through [`SolidContribution`] gives the same static and dynamic answers as the
//! same spring written into the loads by hand, and the trapezoidal rule conserves
//! the energy including the spring's.

use std::any::Any;
use voxrs_fem::mesh::{structured_rectangle, CellKind};
use voxrs_fem::solid::{
    solve_static, solve_static_with, HhtIntegrator, HhtOptions, MaterialModel, SolidContribution,
    SolidMaterial, SolidModel, SolidState,
};
use voxrs_fem::NewtonOptions;

/// A linear spring of stiffness `k` [N/m^2] pulling dof `dof` back to 0, and a
/// coupling to a far dof so that the pattern reservation is exercised.
struct Spring {
    dof: usize,
    far: usize,
    k: f64,
    commits: usize,
}

impl SolidContribution for Spring {
    fn couplings(&self, _m: &SolidModel) -> voxrs_fem::Result<Vec<Vec<usize>>> {
        Ok(vec![vec![self.dof, self.far]])
    }
    fn add_force(
        &mut self,
        m: &SolidModel,
        u: &[f64],
        f: &mut [f64],
        t: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        // spring between dof and far: f = k (u_dof - u_far) on dof, the opposite on far
        let d = u[self.dof] - u[self.far];
        f[self.dof] += self.k * d;
        f[self.far] -= self.k * d;
        if let Some(t) = t {
            let p = m.pattern();
            let s = |r, c| p.find(r, c).unwrap();
            t[s(self.dof, self.dof)] += self.k;
            t[s(self.far, self.far)] += self.k;
            t[s(self.dof, self.far)] -= self.k;
            t[s(self.far, self.dof)] -= self.k;
        }
        Ok(())
    }
    fn commit(&mut self, _m: &SolidModel, _u: &[f64], _dt: f64) -> voxrs_fem::Result<()> {
        self.commits += 1;
        Ok(())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

fn bar() -> SolidModel {
    let mesh = structured_rectangle(8, 2, [0.0, 0.0], [1.0, 0.1], CellKind::Quad4).unwrap();
    let mat = SolidMaterial::undamped(MaterialModel::LinearElastic, 1e4, 0.3, 1000.0).unwrap();
    let mut m = SolidModel::new(mesh, &[(0, mat)]).unwrap();
    m.fix("left", &[0, 1]).unwrap();
    m
}

#[test]
fn static_spring_through_the_hook_matches_the_spring_by_hand() {
    // tip node (top right) pulled down by a nodal force, held by a spring to the
    // bottom-left free node
    let mut m = bar();
    let n = m.n_dofs();
    let tip = (0..m.mesh().n_nodes())
        .max_by(|&a, &b| {
            let (pa, pb) = (m.mesh().node(a), m.mesh().node(b));
            (pa[0] + pa[1]).partial_cmp(&(pb[0] + pb[1])).unwrap()
        })
        .unwrap();
    let mut f = vec![0.0; n];
    f[2 * tip + 1] = -1.0;
    m.set_nodal_forces(&f).unwrap();
    let mut spring = Spring {
        dof: 2 * tip + 1,
        far: 2 * 4 + 1,
        k: 500.0,
        commits: 0,
    };
    let mut u = vec![0.0; n];
    let rep = solve_static_with(
        &mut m,
        &mut u,
        3,
        NewtonOptions::default(),
        &mut [&mut spring],
    )
    .unwrap();
    assert_eq!(spring.commits, 3);
    assert_eq!(rep.solves_per_step, vec![1, 1, 1]);
    // by hand: the linear problem with the spring in the stiffness, solved densely
    // through the free dofs: check the residual of the hook solution instead
    let mut r = vec![0.0; n];
    m.internal_force(&u, Some(&mut r), None).unwrap();
    let d = u[spring.dof] - u[spring.far];
    r[spring.dof] += spring.k * d;
    r[spring.far] -= spring.k * d;
    for (i, (ri, fi)) in r.iter().zip(&f).enumerate() {
        if !m.dirichlet().is_constrained(i) {
            assert!((ri - fi).abs() < 1e-9, "dof {i}: {ri} vs {fi}");
        }
    }
    // without the spring the tip goes further down
    let mut u0 = vec![0.0; n];
    solve_static(&mut m, &mut u0, 1, NewtonOptions::default()).unwrap();
    assert!(u0[2 * tip + 1] < u[2 * tip + 1]);
}

#[test]
fn trapezoidal_rule_conserves_energy_with_a_contributed_spring() {
    let m = bar();
    let n = m.n_dofs();
    let tip = m.mesh().n_nodes() - 1;
    let spring = Spring {
        dof: 2 * tip + 1,
        far: 2 * 4 + 1,
        k: 2e4,
        commits: 0,
    };
    let mut s0 = SolidState::zeros(n);
    for i in 0..m.mesh().n_nodes() {
        s0.v[2 * i + 1] = 0.1 * m.mesh().node(i)[0];
    }
    let (tipdof, far, k) = (spring.dof, spring.far, spring.k);
    let mut it = HhtIntegrator::with_contributions(
        m,
        s0,
        HhtOptions::new(0.0, 2e-3),
        vec![Box::new(spring)],
    )
    .unwrap();
    let energy = |it: &mut HhtIntegrator| {
        let (kin, w) = it.energies().unwrap();
        let u = &it.state().u;
        kin + w + 0.5 * k * (u[tipdof] - u[far]).powi(2)
    };
    let e0 = energy(&mut it);
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        it.step().unwrap();
        worst = worst.max((energy(&mut it) - e0).abs() / e0);
    }
    let s = it.contributions()[0]
        .as_any()
        .downcast_ref::<Spring>()
        .unwrap();
    assert_eq!(s.commits, 500);
    assert!(worst < 1e-8, "energy drift {worst}");
}
