//! The paper's model from a case file: both folds free (no symmetry), the
//! pre-adduction static step, contact with friction, the [i:] airway with its probes,
//! glottal closure, and the signals the paper reports, recorded at every step.

use crate::closure::{ClosureOptions, GlottalClosure, Seal};
use crate::error::{CouplingError, Result};
use crate::interface::InterfaceMap;
use crate::simulation::{
    Acceleration, CoupledReport, CouplingOptions, InterfacePredictor, Scheme, Simulation,
};
use std::sync::Arc;
use voxrs_contact::ContactPair;
use voxrs_fem::newton::NewtonOptions;
use voxrs_fem::solid::{HhtIntegrator, HhtOptions, SolidContribution, SolidState};
use voxrs_fem::stateio::{StateReader, StateWriter};
use voxrs_fem::FactorPrecision;
use voxrs_flow::air::Air;
use voxrs_flow::bc::BoundaryCondition;
use voxrs_flow::mesh_motion::{MeshMotion, MeshMotionOptions};
use voxrs_flow::outputs::PointProbe;
use voxrs_flow::solver::{FlowOptions, FlowSolver, LinearSolverMode};
use voxrs_flow::state::{FlowModel, ThermalModel};
use voxrs_phonation::airway_mesh::GLOTTIS;
use voxrs_phonation::case::Case;
use voxrs_phonation::model::PhonationModel;
use voxrs_phonation::preadduction::{preadduction, Preadduction};

/// Options of a phonation run beyond the case file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhonationOptions {
    /// The air model (the case's `[flow] model` unless overridden).
    pub flow_model: FlowModel,
    pub coupling: CouplingOptions,
    /// HHT-alpha of the structure, in [-1/3, 0].
    pub hht_alpha: f64,
    /// Load steps of the pre-adduction.
    pub preadduction_load_steps: usize,
    /// Flow: generalized-alpha spectral radius at infinity.
    pub rho_inf: f64,
    /// Time step [s] (the case's `[time] step_s` unless overridden).
    pub dt_s: f64,
    /// Structural Newton relative tolerance (of the force scale). 1e-6: with the
    /// folds in frictional contact the residual stagnates between 1e-6 and 1e-5 of
    /// its start when nodes flip between stick and slip (measured: the first step at
    /// p_L = 400 Pa, compressible, stalled at 3e-6..1e-5 from 4.5 for 22 iterations
    /// under 1e-8).
    pub solid_rtol: f64,
    /// Which closed glottal rows stop the flow.
    pub seal: Seal,
    /// The valve seal's smallest gap, as a fraction of the closure gap.
    pub valve_floor: f64,
    /// Modified Newton for the structure (LU factors kept across iterations and
    /// steps while the residual contracts well; see `NewtonOptions`).
    pub solid_modified_newton: bool,
    /// Linear solver of the flow's Newton iterations and the precision of its LU.
    pub flow_linear_solver: LinearSolverMode,
    pub flow_factor_precision: FactorPrecision,
}

impl PhonationOptions {
    /// The options the case asks for.
    pub fn from_case(case: &Case) -> Result<Self> {
        Ok(PhonationOptions {
            flow_model: FlowModel::parse(&case.flow.model)?,
            coupling: CouplingOptions {
                scheme: Scheme::parse(&case.time.coupling)?,
                predictor: InterfacePredictor::parse(&case.time.predictor)?,
                acceleration: Acceleration::parse(&case.time.acceleration)?,
                ..CouplingOptions::default()
            },
            hht_alpha: -0.05,
            preadduction_load_steps: 4,
            rho_inf: 0.8,
            dt_s: case.time.step_s,
            solid_rtol: 1e-6,
            seal: Seal::parse(&case.boundary.closure_seal)?,
            valve_floor: ClosureOptions::default().valve_floor,
            solid_modified_newton: false,
            flow_linear_solver: LinearSolverMode::GmresStaleLu,
            flow_factor_precision: FactorPrecision::Single,
        })
    }
}

/// Whether the case asks for the incremental air mesh motion (rebased, with straight
/// glottal rows).
fn incremental_mesh_motion(case: &Case) -> bool {
    case.flow.mesh_motion == "incremental"
}

/// The air mesh motion the case asks for (`[flow] mesh_motion`, `mesh_stiffening`,
/// `mesh_rebase_quality`; docs/coupling.md).
pub fn mesh_motion_options(case: &Case) -> MeshMotionOptions {
    let incremental = incremental_mesh_motion(case);
    MeshMotionOptions {
        stiffening_exponent: case.flow.mesh_stiffening,
        rebase_quality: if incremental {
            case.flow.mesh_rebase_quality
        } else {
            0.0
        },
        ..MeshMotionOptions::default()
    }
}

/// The signals of a phonation run, one entry per recorded time level (the initial
/// state first). Units in the names.
#[derive(Debug, Clone, Default)]
pub struct History {
    pub t_s: Vec<f64>,
    /// Smallest distance in x between the two folds (their most medial points) [m], >= 0.
    pub glottal_width_m: Vec<f64>,
    /// Width between the folds at the lowest and the highest glottal row [m].
    pub width_inferior_m: Vec<f64>,
    pub width_superior_m: Vec<f64>,
    /// x of the most medial point of the left and the right fold [m] (VF_min^L, VF_min^R).
    pub left_edge_x_m: Vec<f64>,
    pub right_edge_x_m: Vec<f64>,
    /// x displacement of the right fold at the lowest and highest glottal row [m]
    /// (the paper's VF_R^1 and VF_R^2).
    pub right_inferior_ux_m: Vec<f64>,
    pub right_superior_ux_m: Vec<f64>,
    /// Pressure [Pa] and velocity along the flow (y) [m/s] at the probes, in
    /// the order of `probe_names`.
    pub probe_pressure_pa: Vec<Vec<f64>>,
    pub probe_velocity_m_s: Vec<Vec<f64>>,
    /// Glottal flow rate through the glottal row at probe g [m^2/s] (per unit depth).
    pub glottal_flow_m2_s: Vec<f64>,
    /// Flow rate into the domain at the trachea inlet [m^2/s].
    pub inlet_flow_m2_s: Vec<f64>,
    /// Largest flow speed over the mesh [m/s].
    pub max_velocity_m_s: Vec<f64>,
    /// Medial contact elements in contact (the paper's count, of 24) and the contact
    /// length along the folds [m] (the EGG signal).
    pub contact_elements: Vec<f64>,
    pub contact_length_m: Vec<f64>,
    /// Closed glottal rows of the fluid mesh.
    pub closed_rows: Vec<f64>,
    /// Work of the fluid on the folds since the start [J/m].
    pub interface_work_j_per_m: Vec<f64>,
    /// Energy dissipated by the Rayleigh damping since the start [J/m].
    pub damping_work_j_per_m: Vec<f64>,
    /// Energy dissipated by friction since the start [J/m].
    pub friction_work_j_per_m: Vec<f64>,
    /// Kinetic and strain energy of the folds [J/m].
    pub kinetic_energy_j_per_m: Vec<f64>,
    pub strain_energy_j_per_m: Vec<f64>,
    /// Worst fluid cell quality (1 = as built, <= 0 inverted).
    pub worst_cell_quality: Vec<f64>,
    /// Per step: iterations and wall time by phase [s].
    pub flow_iterations: Vec<f64>,
    pub solid_iterations: Vec<f64>,
    pub subiterations: Vec<f64>,
    pub fluid_s: Vec<f64>,
    pub structure_s: Vec<f64>,
    pub mesh_motion_s: Vec<f64>,
    pub transfer_s: Vec<f64>,
    pub closure_s: Vec<f64>,
    pub observe_s: Vec<f64>,
    pub step_s: Vec<f64>,
}

/// The phonation model of a case, coupled and stepping.
pub struct Phonation {
    sim: Simulation,
    options: PhonationOptions,
    probe_names: Vec<String>,
    probes: Vec<PointProbe>,
    /// Solid nodes of the left and right fold surfaces.
    left_surface: Vec<usize>,
    right_surface: Vec<usize>,
    /// Medial segments of the left fold (the paper's count).
    left_medial: Vec<[usize; 2]>,
    /// The glottal row of probe g, and the lowest / highest glottal rows.
    g_row: usize,
    history: History,
    damping_work: f64,
    preadduction: PreadductionSummary,
    sound_speed_m_s: f64,
    solid_ref: Vec<[f64; 2]>,
    fluid_ref: Vec<[f64; 2]>,
    /// What a checkpoint of this run must match: the case, the options and the model
    /// built from them (see [`crate::checkpoint`]).
    fingerprint: Vec<(String, String)>,
}

/// What the pre-adduction reported.
#[derive(Debug, Clone, Copy, Default)]
pub struct PreadductionSummary {
    pub contact_elements: usize,
    pub medial_elements: usize,
    pub contact_length_m: f64,
    pub max_contact_pressure_pa: f64,
}

fn flow_air(case: &Case) -> Air {
    let a = &case.air;
    Air {
        sound_speed_m_s: a.sound_speed_m_s,
        viscosity_pa_s: a.dynamic_viscosity_pa_s,
        density_kg_m3: a.density_kg_m3,
        heat_capacity_ratio: a.heat_capacity_ratio,
        gas_constant_j_kg_k: a.gas_constant_j_kg_k,
        cp_j_kg_k: a.specific_heat_j_kg_k,
        conductivity_w_m_k: a.thermal_conductivity_w_m_k,
        stagnation_temperature_k: a.stagnation_temperature_k,
        atmospheric_pressure_pa: a.atmospheric_pressure_pa,
    }
}

impl Phonation {
    /// Builds the model of `case`, runs the pre-adduction and puts the air, at rest
    /// with the lung pressure at the inlet, around the pre-adducted folds.
    pub fn new(case: &Case, options: PhonationOptions) -> Result<Self> {
        case.validate()?;
        if !(options.dt_s.is_finite() && options.dt_s > 0.0) {
            return Err(CouplingError::input(
                "dt",
                options.dt_s,
                "a finite time step > 0 [s]",
            ));
        }
        let pre: Preadduction = preadduction(case, options.preadduction_load_steps)?;
        let air = PhonationModel::build(case)?.air;
        let mesh = Arc::new(air.mesh.clone());
        // The fluid.
        let model = options.flow_model;
        let thermal = if case.flow.energy_equation && model == FlowModel::Compressible {
            ThermalModel::StagnationTemperature
        } else {
            ThermalModel::Barotropic
        };
        let fopts = FlowOptions {
            model,
            thermal,
            air: flow_air(case),
            dt: options.dt_s,
            rho_inf: options.rho_inf,
            linear_solver: options.flow_linear_solver,
            factor_precision: options.flow_factor_precision,
            gmres_guess_steps: 2,
            ..Default::default()
        };
        let bcs = vec![
            BoundaryCondition::pressure("inlet", case.boundary.lung_pressure_pa),
            BoundaryCondition::pressure("outlet", case.boundary.lips_pressure_pa),
            BoundaryCondition::no_slip("walls"),
            BoundaryCondition::MovingWall {
                tag: "fold_interface".into(),
            },
        ];
        let flow = FlowSolver::new(mesh.clone(), fopts, bcs)?;
        // The structure: the pre-adducted folds, at rest, with their contact pair.
        let Preadduction {
            model: solid_model,
            pair,
            displacement_m,
            contact_elements,
            medial_elements,
            contact_length_m,
            max_contact_pressure_pa,
            ..
        } = pre;
        let solid_mesh = solid_model.mesh().clone();
        let interface =
            InterfaceMap::new(&mesh, "fold_interface", &solid_mesh, "fold_surface", 1e-9)?;
        let n = solid_model.n_dofs();
        let initial = SolidState {
            u: displacement_m,
            v: vec![0.0; n],
            a: vec![0.0; n],
            t_s: 0.0,
        };
        let mut hht = HhtOptions::new(options.hht_alpha, options.dt_s);
        hht.newton = NewtonOptions {
            rtol: options.solid_rtol,
            reuse_factorization: options.solid_modified_newton,
            ..hht.newton
        };
        let contributions: Vec<Box<dyn SolidContribution>> = vec![Box::new(pair)];
        let solid = HhtIntegrator::with_contributions(solid_model, initial, hht, contributions)?;
        let closure = GlottalClosure::new(
            &mesh,
            GLOTTIS,
            "left_fold_interface",
            "right_fold_interface",
            ClosureOptions {
                min_gap_m: case.boundary.closure_gap_mm * 1e-3,
                min_rows: 2,
                seal: options.seal,
                viscosity_pa_s: case.air.dynamic_viscosity_pa_s,
                valve_floor: options.valve_floor,
                straight_rows: incremental_mesh_motion(case),
            },
        )?;
        // The air mesh motion; with straight glottal rows the nodes the closure
        // interpolates between row ends are prescribed too.
        let interpolated = closure.interpolated_nodes();
        let constrained = (!interpolated.is_empty()).then(|| {
            let mut nodes = mesh.exterior_nodes();
            nodes.extend(interpolated);
            nodes
        });
        let motion = MeshMotion::new(
            mesh.clone(),
            mesh_motion_options(case),
            constrained.as_deref(),
        )?;
        let probes_wanted = &case.output.probes;
        let mut probe_names = Vec::new();
        let mut probes = Vec::new();
        for name in probes_wanted {
            let p = air.probes.iter().find(|p| &p.name == name).ok_or_else(|| {
                CouplingError::input(
                    "output.probes",
                    format!("'{name}'"),
                    &format!(
                        "one of {}",
                        air.probes
                            .iter()
                            .map(|p| format!("'{}'", p.name))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
            probe_names.push(p.name.clone());
            probes.push(PointProbe::new(p.point));
        }
        // The glottal row nearest probe g (or the middle row).
        let g_y = air
            .probes
            .iter()
            .find(|p| p.name == "g")
            .map(|p| p.point[1]);
        let rows = closure.n_rows();
        let g_row = match g_y {
            Some(y) => (0..rows)
                .min_by(|&a, &b| {
                    let ya = mesh.node(closure.row_ends(a).0)[1];
                    let yb = mesh.node(closure.row_ends(b).0)[1];
                    (ya - y).abs().partial_cmp(&(yb - y).abs()).unwrap()
                })
                .unwrap_or(rows / 2),
            None => rows / 2,
        };
        let left_surface = solid_mesh.tag_nodes("left_fold_surface")?;
        let right_surface = solid_mesh.tag_nodes("right_fold_surface")?;
        let left_medial = solid_mesh
            .edges_with_tag("left_contact")?
            .iter()
            .map(|e| e.nodes)
            .collect();
        let sim = Simulation::new(
            flow,
            solid,
            motion,
            interface,
            "fold_interface",
            Some(closure),
            options.coupling,
        )?;
        let solid_ref = (0..solid_mesh.n_nodes())
            .map(|i| solid_mesh.node(i))
            .collect();
        let fluid_ref = (0..mesh.n_nodes()).map(|i| mesh.node(i)).collect();
        let mut fingerprint = crate::checkpoint::case_fields(case, &options)?;
        fingerprint.extend(crate::checkpoint::model_fields(
            &mesh,
            &solid_mesh,
            &probe_names,
        ));
        let mut ph = Phonation {
            sim,
            options,
            history: History {
                probe_pressure_pa: vec![Vec::new(); probes.len()],
                probe_velocity_m_s: vec![Vec::new(); probes.len()],
                ..Default::default()
            },
            probe_names,
            probes,
            left_surface,
            right_surface,
            left_medial,
            g_row,
            damping_work: 0.0,
            preadduction: PreadductionSummary {
                contact_elements,
                medial_elements,
                contact_length_m,
                max_contact_pressure_pa,
            },
            sound_speed_m_s: case.air.sound_speed_m_s,
            solid_ref,
            fluid_ref,
            fingerprint,
        };
        ph.observe(&CoupledReport::default(), 0.0)?;
        Ok(ph)
    }

    /// One coupled step, then the signals are recorded. On failure nothing changes.
    pub fn step(&mut self) -> Result<CoupledReport> {
        let v_n = self.sim.solid().state().v.clone();
        let rep = self.sim.step()?;
        // Rayleigh damping work over the step: dt v_mid^T C v_mid.
        let s = self.sim.solid().state();
        let vm: Vec<f64> = v_n.iter().zip(&s.v).map(|(a, b)| 0.5 * (a + b)).collect();
        let mut cv = vec![0.0; vm.len()];
        let model = self.sim.solid().model();
        if model.is_damped() {
            model.damping_matrix().mul_vec(&vm, &mut cv);
            let free = model.dirichlet();
            let p: f64 = (0..vm.len())
                .filter(|&i| !free.is_constrained(i))
                .map(|i| vm[i] * cv[i])
                .sum();
            self.damping_work += p * self.sim.dt();
        }
        let t = std::time::Instant::now();
        self.observe(&rep, 0.0)?;
        let obs = t.elapsed().as_secs_f64();
        if let Some(o) = self.history.observe_s.last_mut() {
            *o = obs;
        }
        Ok(rep)
    }

    fn observe(&mut self, rep: &CoupledReport, observe_s: f64) -> Result<()> {
        // What can fail first, so that a failure records nothing (every signal keeps
        // one entry per recorded time level).
        let flow = self.sim.flow();
        let samples: Vec<[f64; 3]> = self
            .probes
            .iter_mut()
            .map(|p| {
                p.sample(flow)
                    .unwrap_or_else(|_| nearest_node_value(flow, p.point))
            })
            .collect();
        let inlet = -voxrs_flow::outputs::flow_rate_tag(flow, "inlet")?;
        let strain = self
            .sim
            .solid()
            .model()
            .strain_energy(&self.sim.solid().state().u)?;
        let h = &mut self.history;
        let sim = &self.sim;
        let u = &sim.solid().state().u;
        let xs = |n: usize| self.solid_ref[n][0] + u[2 * n];
        let left_edge = self
            .left_surface
            .iter()
            .map(|&n| xs(n))
            .fold(f64::NEG_INFINITY, f64::max);
        let right_edge = self
            .right_surface
            .iter()
            .map(|&n| xs(n))
            .fold(f64::INFINITY, f64::min);
        h.t_s.push(sim.time());
        h.glottal_width_m.push((right_edge - left_edge).max(0.0));
        h.left_edge_x_m.push(left_edge);
        h.right_edge_x_m.push(right_edge);
        let closure = sim.closure().expect("the phonation model has a closure");
        // Row widths from the solid (not the clamped fluid mesh).
        let row_width = |k: usize| -> (f64, f64) {
            let (l, r) = closure.row_ends(k);
            let follow = |f: usize| -> (f64, f64) {
                let i = sim
                    .interface()
                    .index_of(f)
                    .expect("row ends are on the interface");
                let (s, w) = sim.interface().stencil(i);
                let ux = w[0] * u[2 * s[0]] + w[1] * u[2 * s[1]];
                (self.fluid_ref[f][0] + ux, ux)
            };
            let ((xl, _), (xr, uxr)) = (follow(l), follow(r));
            ((xr - xl).max(0.0), uxr)
        };
        let last = closure.n_rows() - 1;
        let (wi, uxi) = row_width(0);
        let (ws, uxs) = row_width(last);
        h.width_inferior_m.push(wi);
        h.width_superior_m.push(ws);
        h.right_inferior_ux_m.push(uxi);
        h.right_superior_ux_m.push(uxs);
        for (k, v) in samples.iter().enumerate() {
            h.probe_pressure_pa[k].push(v[2]);
            h.probe_velocity_m_s[k].push(v[1]);
        }
        // Glottal flow through the row of probe g (nodal values, exact along its edges).
        let x = flow.coordinates();
        let y = flow.state();
        let nodes = closure.row_nodes(self.g_row);
        let mut q = 0.0;
        for w in nodes.windows(2) {
            let (a, b) = (w[0], w[1]);
            let t = [x[b][0] - x[a][0], x[b][1] - x[a][1]];
            // normal (-t_y, t_x): +y for a row ordered in +x
            let nrm = [-t[1], t[0]];
            let va = y[3 * a] * nrm[0] + y[3 * a + 1] * nrm[1];
            let vb = y[3 * b] * nrm[0] + y[3 * b + 1] * nrm[1];
            q += 0.5 * (va + vb);
        }
        h.glottal_flow_m2_s.push(q);
        h.inlet_flow_m2_s.push(inlet);
        let vmax = (0..flow.mesh().n_nodes())
            .map(|n| y[3 * n].hypot(y[3 * n + 1]))
            .fold(0.0f64, f64::max);
        h.max_velocity_m_s.push(vmax);
        // Contact.
        let pair = sim.solid().contributions()[0]
            .as_any()
            .downcast_ref::<ContactPair>()
            .expect("the folds' contact pair");
        let res = pair.results();
        let mut medial = 0usize;
        let mut length = 0.0;
        for s in &res.surfaces {
            length += 0.5 * s.contact_length_m;
        }
        let l = &res.surfaces[0];
        for (k, seg) in l.segments.iter().enumerate() {
            let m = self
                .left_medial
                .iter()
                .any(|e| *e == *seg || *e == [seg[1], seg[0]]);
            if m && l.segment_status[k].is_closed() {
                medial += 1;
            }
        }
        h.contact_elements.push(medial as f64);
        h.contact_length_m.push(length);
        h.friction_work_j_per_m.push(res.frictional_work_j_per_m);
        h.closed_rows
            .push(sim.closure_state().closed_rows.len() as f64);
        h.interface_work_j_per_m.push(sim.interface_work_j_per_m());
        h.damping_work_j_per_m.push(self.damping_work);
        let model = sim.solid().model();
        let mut work = vec![0.0; u.len()];
        let ke = model.kinetic_energy(&sim.solid().state().v, &mut work);
        h.kinetic_energy_j_per_m.push(ke);
        h.strain_energy_j_per_m.push(strain);
        h.worst_cell_quality.push(sim.worst_fluid_cell().1);
        h.flow_iterations.push(rep.flow_iterations as f64);
        h.solid_iterations.push(rep.solid_iterations as f64);
        h.subiterations.push(rep.subiterations as f64);
        h.fluid_s.push(rep.times.fluid_s);
        h.structure_s.push(rep.times.structure_s);
        h.mesh_motion_s.push(rep.times.mesh_motion_s);
        h.transfer_s.push(rep.times.transfer_s);
        h.closure_s.push(rep.times.closure_s);
        h.observe_s.push(observe_s);
        h.step_s.push(rep.times.total_s);
        Ok(())
    }

    /// The coupled simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }
    /// The coupled simulation (mutable).
    pub fn simulation_mut(&mut self) -> &mut Simulation {
        &mut self.sim
    }
    /// The recorded signals.
    pub fn history(&self) -> &History {
        &self.history
    }
    /// Names of the probes, in the order of the history's probe signals.
    pub fn probe_names(&self) -> &[String] {
        &self.probe_names
    }
    /// Options.
    pub fn options(&self) -> &PhonationOptions {
        &self.options
    }
    /// What the pre-adduction gave.
    pub fn preadduction(&self) -> &PreadductionSummary {
        &self.preadduction
    }
    /// Speed of sound of the air [m/s].
    pub fn sound_speed_m_s(&self) -> f64 {
        self.sound_speed_m_s
    }
    /// Time [s].
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// What a checkpoint of this run must match, as `(key, value)` lines: the case's
    /// fields (`case.*`), the options (`options.*`) and the model built from them
    /// (`model.*`: sizes and hashes of the meshes, the probes).
    pub fn fingerprint(&self) -> &[(String, String)] {
        &self.fingerprint
    }

    /// Writes everything the run's future depends on: the coupled simulation
    /// ([`Simulation::save_state`]), the recorded history, the damping work and the
    /// probes' cells.
    pub(crate) fn save_state(&self, w: &mut StateWriter) -> Result<()> {
        w.section("phonation");
        self.sim.save_state(w)?;
        w.f64(self.damping_work);
        w.usize(self.probes.len());
        for p in &self.probes {
            w.opt_usize(p.cell());
        }
        let signals = history_signals(&self.history);
        w.usize(signals.len());
        for (name, v) in signals {
            w.str(name);
            w.f64s(v);
        }
        w.usize(self.history.probe_pressure_pa.len());
        for v in self
            .history
            .probe_pressure_pa
            .iter()
            .chain(&self.history.probe_velocity_m_s)
        {
            w.f64s(v);
        }
        Ok(())
    }

    /// Reads what [`Phonation::save_state`] wrote, into a model freshly built from
    /// the same case and options (on error, discard it: it is partly restored).
    pub(crate) fn load_state(&mut self, r: &mut StateReader) -> Result<()> {
        r.section("phonation")?;
        self.sim.load_state(r)?;
        self.damping_work = r.f64("phonation.damping_work")?;
        let n_probes = r.usize("phonation.probes")?;
        if n_probes != self.probes.len() {
            return Err(CouplingError::Fem(voxrs_fem::FemError::Checkpoint(
                format!(
                    "{n_probes} probes in the checkpoint where this model has {}",
                    self.probes.len()
                ),
            )));
        }
        let n_cells = self.sim.flow().mesh().n_cells();
        for p in self.probes.iter_mut() {
            let c = r.opt_usize("phonation.probe_cell")?;
            if c.is_some_and(|c| c >= n_cells) {
                return Err(CouplingError::Fem(voxrs_fem::FemError::Checkpoint(
                    "a probe's cell is out of range for this mesh".into(),
                )));
            }
            p.set_cell(c);
        }
        let mut h = History::default();
        let n_signals = r.usize("phonation.history")?;
        let names: Vec<&str> = history_signals(&h).iter().map(|(n, _)| *n).collect();
        if n_signals != names.len() {
            return Err(CouplingError::Fem(voxrs_fem::FemError::Checkpoint(
                format!(
                    "{n_signals} history signals in the checkpoint where this version records {}",
                    names.len()
                ),
            )));
        }
        let mut values = Vec::with_capacity(n_signals);
        for want in &names {
            let name = r.str("phonation.history name")?;
            if name != *want {
                return Err(CouplingError::Fem(voxrs_fem::FemError::Checkpoint(
                    format!("history signal '{name}' where this version has '{want}'"),
                )));
            }
            values.push(r.f64s(&format!("history.{name}"))?);
        }
        let levels = values[0].len();
        for (v, s) in history_signals_mut(&mut h).into_iter().zip(values) {
            *v.1 = s;
        }
        let k = r.usize("phonation.history probes")?;
        if k != self.probes.len() {
            return Err(CouplingError::Fem(voxrs_fem::FemError::Checkpoint(
                format!(
                    "history of {k} probes where this model has {}",
                    self.probes.len()
                ),
            )));
        }
        for _ in 0..k {
            h.probe_pressure_pa.push(r.f64s("history.probe_pressure")?);
        }
        for _ in 0..k {
            h.probe_velocity_m_s.push(r.f64s("history.probe_velocity")?);
        }
        let lengths_agree = history_signals(&h).iter().all(|(_, v)| v.len() == levels)
            && h.probe_pressure_pa
                .iter()
                .chain(&h.probe_velocity_m_s)
                .all(|v| v.len() == levels);
        if !lengths_agree || levels == 0 {
            return Err(CouplingError::Fem(voxrs_fem::FemError::Checkpoint(
                "the history's signals have different lengths".into(),
            )));
        }
        self.history = h;
        Ok(())
    }
}

/// Calls macro `$m` with the names of the history's signals (all but the probes'),
/// in the order of the checkpoint files.
macro_rules! history_signal_fields {
    ($m:ident) => {
        $m!(
            t_s,
            glottal_width_m,
            width_inferior_m,
            width_superior_m,
            left_edge_x_m,
            right_edge_x_m,
            right_inferior_ux_m,
            right_superior_ux_m,
            glottal_flow_m2_s,
            inlet_flow_m2_s,
            max_velocity_m_s,
            contact_elements,
            contact_length_m,
            closed_rows,
            interface_work_j_per_m,
            damping_work_j_per_m,
            friction_work_j_per_m,
            kinetic_energy_j_per_m,
            strain_energy_j_per_m,
            worst_cell_quality,
            flow_iterations,
            solid_iterations,
            subiterations,
            fluid_s,
            structure_s,
            mesh_motion_s,
            transfer_s,
            closure_s,
            observe_s,
            step_s
        )
    };
}

/// The history's signals (all but the probes'), by name. The pattern names every
/// field of [`History`]: one added there and not to the list does not compile.
fn history_signals(h: &History) -> Vec<(&'static str, &Vec<f64>)> {
    macro_rules! list {
        ($($f:ident),*) => {{
            let History { probe_pressure_pa: _, probe_velocity_m_s: _, $($f),* } = h;
            vec![$((stringify!($f), $f)),*]
        }};
    }
    history_signal_fields!(list)
}

/// [`history_signals`], mutable, in the same order.
fn history_signals_mut(h: &mut History) -> Vec<(&'static str, &mut Vec<f64>)> {
    macro_rules! list {
        ($($f:ident),*) => {{
            let History { probe_pressure_pa: _, probe_velocity_m_s: _, $($f),* } = h;
            vec![$((stringify!($f), $f)),*]
        }};
    }
    history_signal_fields!(list)
}

/// The flow state (vx, vy, p) at the fluid node nearest to `point`: a probe whose point
/// has left the air (the glottal probe when the closed glottis, clamped about the
/// folds' midpoint, has moved off the axis) reads the air next to it.
fn nearest_node_value(flow: &voxrs_flow::solver::FlowSolver, point: [f64; 2]) -> [f64; 3] {
    let x = flow.coordinates();
    let y = flow.state();
    let n = (0..x.len())
        .min_by(|&a, &b| {
            let da = (x[a][0] - point[0]).hypot(x[a][1] - point[1]);
            let db = (x[b][0] - point[0]).hypot(x[b][1] - point[1]);
            da.total_cmp(&db)
        })
        .unwrap_or(0);
    [y[3 * n], y[3 * n + 1], y[3 * n + 2]]
}
