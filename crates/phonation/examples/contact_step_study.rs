//! Study of the Newton iterations of a fold HHT step with contact (issue 10,
//! benchmarks/contact_step_study.md): logs, at every evaluation of the contact pair
//! inside Newton, how many nodes are closed and how many changed status since the
//! previous evaluation.
//!
//!     cargo run --release -p voxrs-phonation --example contact_step_study [steps [mu]] [evaluated] [timing]

use std::any::Any;
use voxrs_contact::{ContactPair, ContactStatus};
use voxrs_fem::solid::{HhtIntegrator, HhtOptions, SolidContribution, SolidModel, SolidState};

struct Logged {
    pair: ContactPair,
    last: Vec<Vec<ContactStatus>>,
    log: Vec<(usize, usize, usize, bool)>,
}

impl Logged {
    fn record(&mut self, with_t: bool) {
        let r = self.pair.results();
        let st: Vec<Vec<ContactStatus>> = r.surfaces.iter().map(|s| s.status.clone()).collect();
        let closed = st.iter().flatten().filter(|s| s.is_closed()).count();
        let changed = if self.last.is_empty() {
            0
        } else {
            st.iter()
                .flatten()
                .zip(self.last.iter().flatten())
                .filter(|(a, b)| a.is_closed() != b.is_closed())
                .count()
        };
        let stick_slip = if self.last.is_empty() {
            0
        } else {
            st.iter()
                .flatten()
                .zip(self.last.iter().flatten())
                .filter(|(a, b)| a.is_closed() && b.is_closed() && a != b)
                .count()
        };
        self.log.push((closed, changed, stick_slip, with_t));
        self.last = st;
    }
}

impl SolidContribution for Logged {
    fn couplings(&self, m: &SolidModel) -> voxrs_fem::Result<Vec<Vec<usize>>> {
        self.pair.couplings(m)
    }
    fn add_force(
        &mut self,
        m: &SolidModel,
        u: &[f64],
        f: &mut [f64],
        t: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        let with_t = t.is_some();
        self.pair.add_force(m, u, f, t)?;
        self.record(with_t);
        Ok(())
    }
    fn add_force_predicted(
        &mut self,
        m: &SolidModel,
        u_committed: &[f64],
        u: &[f64],
        f: &mut [f64],
        t: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        let with_t = t.is_some();
        self.pair.add_force_predicted(m, u_committed, u, f, t)?;
        self.record(with_t);
        Ok(())
    }
    fn augment(&mut self, m: &SolidModel, u: &[f64], dt: f64) -> voxrs_fem::Result<bool> {
        self.pair.augment(m, u, dt)
    }
    fn commit(&mut self, m: &SolidModel, u: &[f64], dt: f64) -> voxrs_fem::Result<()> {
        self.pair.commit(m, u, dt)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

/// Reserves the pair's couplings in the pattern and adds nothing: the cost of the
/// larger pattern alone.
struct CouplingsOnly(ContactPair);

impl SolidContribution for CouplingsOnly {
    fn couplings(&self, m: &SolidModel) -> voxrs_fem::Result<Vec<Vec<usize>>> {
        self.0.couplings(m)
    }
    fn add_force(
        &mut self,
        _: &SolidModel,
        _: &[f64],
        _: &mut [f64],
        _: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        Ok(())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

/// Mean step time [s] and Newton iterations of `steps` steps after a first one (which
/// pays the symbolic factorization), for no contribution, the couplings alone, and
/// the contact pair.
fn timing(
    model: &SolidModel,
    state: &SolidState,
    pair: &ContactPair,
    opts: HhtOptions,
    steps: usize,
) {
    let variants: [(&str, Vec<Box<dyn SolidContribution>>); 3] = [
        ("no contact", vec![]),
        (
            "couplings only",
            vec![Box::new(CouplingsOnly(pair.clone()))],
        ),
        ("contact pair", vec![Box::new(pair.clone())]),
    ];
    for (label, c) in variants {
        let mut hht =
            HhtIntegrator::with_contributions(model.clone(), state.clone(), opts, c).unwrap();
        hht.step().unwrap();
        let (mut its, t0) = (0, std::time::Instant::now());
        for _ in 0..steps {
            its += hht.step().unwrap().newton_iterations;
        }
        let t = t0.elapsed().as_secs_f64();
        println!(
            "{label}: {:.1} ms a step, {:.2} iterations a step, {:.1} ms an iteration",
            1e3 * t / steps as f64,
            its as f64 / steps as f64,
            1e3 * t / its as f64
        );
    }
}

fn main() {
    let steps: usize = std::env::args().nth(1).map_or(20, |s| s.parse().unwrap());
    // friction coefficient (default: the case's); "evaluated": the contact at the
    // predictor itself, not linearized about u_n
    let mu: Option<f64> = std::env::args().nth(2).and_then(|s| s.parse().ok());
    let evaluated = std::env::args().any(|a| a == "evaluated");
    let case = voxrs_phonation::case::Case::load("cases/vowel_i.toml").unwrap();
    let pre = voxrs_phonation::preadduction::preadduction(&case, 4).unwrap();
    let mut model = pre.model.clone();
    model
        .add_pressure("fold_surface", case.boundary.lung_pressure_pa)
        .unwrap();
    let n = model.n_dofs();
    let state = SolidState {
        u: pre.displacement_m.clone(),
        v: vec![0.0; n],
        a: vec![0.0; n],
        t_s: 0.0,
    };
    let mut pair = pre.pair.clone();
    if let Some(mu) = mu {
        pair.set_friction(mu).unwrap();
    }
    let mut opts = HhtOptions::new(-0.05, case.time.step_s);
    opts.contribution_predictor = !evaluated;
    if std::env::args().any(|a| a == "timing") {
        timing(&model, &state, &pair, opts, steps);
        return;
    }
    let logged = Logged {
        pair,
        last: Vec::new(),
        log: Vec::new(),
    };
    let mut hht =
        HhtIntegrator::with_contributions(model, state, opts, vec![Box::new(logged)]).unwrap();
    let mut total = 0;
    for k in 0..steps {
        let rep = hht.step().unwrap();
        total += rep.newton_iterations;
        let l = hht.contributions_mut()[0]
            .as_any_mut()
            .downcast_mut::<Logged>()
            .unwrap();
        let log: Vec<String> = l
            .log
            .iter()
            .map(|(c, ch, ss, t)| format!("{c}/{ch}/{ss}{}", if *t { "J" } else { "" }))
            .collect();
        l.log.clear();
        let res: Vec<String> = rep
            .residual_history
            .iter()
            .map(|r| format!("{r:.1e}"))
            .collect();
        println!(
            "step {k}: {} its, residuals {}\n   evals (closed/opened or closed/stick-slip changes, J = with tangent): {}",
            rep.newton_iterations,
            res.join(" "),
            log.join(" ")
        );
    }
    println!("mean iterations {:.2}", total as f64 / steps as f64);
}
