//! Runs the shipped [i:] case for a number of steps and prints the signals:
//! `cargo run --release -p voxrs-coupling --example phonate -- cases/vowel_i.toml compressible 50`
use voxrs_coupling::{Phonation, PhonationOptions};
use voxrs_flow::state::FlowModel;
use voxrs_phonation::case::Case;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = Case::load(
        args.get(1)
            .map(|s| s.as_str())
            .unwrap_or("cases/vowel_i.toml"),
    )
    .unwrap();
    let mut opts = PhonationOptions::from_case(&case).unwrap();
    if let Some(m) = args.get(2) {
        opts.flow_model = FlowModel::parse(m).unwrap();
    }
    if let Ok(ls) = std::env::var("VOXRS_LS") {
        opts.flow_linear_solver = voxrs_flow::solver::LinearSolverMode::parse(&ls).unwrap();
    }
    if let Ok(fp) = std::env::var("VOXRS_FP") {
        opts.flow_factor_precision = voxrs_flow::solver::parse_factor_precision(&fp).unwrap();
    }
    if let Ok(seal) = std::env::var("VOXRS_SEAL") {
        opts.seal = voxrs_coupling::Seal::parse(&seal).unwrap();
    }
    if let Ok(v) = std::env::var("VOXRS_VALVE_FLOOR") {
        opts.valve_floor = v.parse().unwrap();
    }
    if let Ok(n) = std::env::var("VOXRS_LOAD_STEPS") {
        opts.preadduction_load_steps = n.parse().unwrap();
    }
    if std::env::var_os("VOXRS_FULL_NEWTON").is_some() {
        opts.solid_modified_newton = false;
    }
    let every: usize = std::env::var("VOXRS_EVERY")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let steps: usize = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(20);
    let t0 = std::time::Instant::now();
    let mut ph = Phonation::new(&case, opts).unwrap();
    println!(
        "setup {:.2} s, pre-adduction {:?}",
        t0.elapsed().as_secs_f64(),
        ph.preadduction()
    );
    for k in 0..steps {
        match ph.step() {
            Ok(r) => {
                if k % 100 == 99 {
                    write_csv(&ph);
                }
                let h = ph.history();
                let i = h.t_s.len() - 1;
                if k % every == 0 || k + 1 == steps {
                    println!(
                        "t={:.2} ms wg={:.4} mm ps={:.1} pg={:.1} pe={:.1} pm={:.2} Ug={:.3e} vmax={:.1} contact={} closed={} q={:.3} | fl {:.0} ms ({} it) st {:.0} ms ({} it {} solves {} lu {} sub) mm {:.0} ms tot {:.0} ms",
                        h.t_s[i] * 1e3, h.glottal_width_m[i] * 1e3,
                        h.probe_pressure_pa[0][i], h.probe_pressure_pa[1][i], h.probe_pressure_pa[2][i], h.probe_pressure_pa[3][i],
                        h.glottal_flow_m2_s[i], h.max_velocity_m_s[i], h.contact_elements[i], h.closed_rows[i], h.worst_cell_quality[i],
                        r.times.fluid_s * 1e3, r.flow_iterations, r.times.structure_s * 1e3, r.solid_iterations, r.solid_solves, r.solid_factorizations, r.solid_substeps, r.times.mesh_motion_s * 1e3, r.times.total_s * 1e3
                    );
                    if std::env::var_os("VOXRS_FORCES").is_some() {
                        forces(&ph);
                    }
                }
            }
            Err(e) => {
                write_csv(&ph);
                println!("step {k} failed: {e}");
                break;
            }
        }
    }
    let h = ph.history();
    write_csv(&ph);
    let mean = |v: &[f64]| v[1..].iter().sum::<f64>() / (v.len() - 1).max(1) as f64;
    println!(
        "mean per step: fluid {:.1} ms, structure {:.1} ms ({:.2} it), step {:.1} ms",
        mean(&h.fluid_s) * 1e3,
        mean(&h.structure_s) * 1e3,
        mean(&h.solid_iterations),
        mean(&h.step_s) * 1e3
    );
}

fn write_csv(ph: &Phonation) {
    let h = ph.history();
    if let Ok(path) = std::env::var("VOXRS_CSV") {
        // Every step's signals, for plotting and the metrics.
        let mut out = String::from(
            "t_s,wg_m,ps,pg,pe,pm,ug,vg,contact,closed,left_x,right_x,ux1,ux2,work,damping\n",
        );
        for i in 0..h.t_s.len() {
            out += &format!(
                "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:e}\n",
                h.t_s[i],
                h.glottal_width_m[i],
                h.probe_pressure_pa[0][i],
                h.probe_pressure_pa[1][i],
                h.probe_pressure_pa[2][i],
                h.probe_pressure_pa[3][i],
                h.glottal_flow_m2_s[i],
                h.probe_velocity_m_s[1][i],
                h.contact_elements[i],
                h.closed_rows[i],
                h.left_edge_x_m[i],
                h.right_edge_x_m[i],
                h.right_inferior_ux_m[i],
                h.right_superior_ux_m[i],
                h.interface_work_j_per_m[i],
                h.damping_work_j_per_m[i]
            );
        }
        std::fs::write(&path, out).unwrap();
    }
}

fn forces(ph: &Phonation) {
    let sim = ph.simulation();
    let f = sim.interface_forces();
    let mesh = sim.solid().model().mesh();
    for tag in ["left_fold_surface", "right_fold_surface"] {
        let nodes = mesh.tag_nodes(tag).unwrap();
        let (mut fx, mut fy) = (0.0, 0.0);
        for &n in &nodes {
            fx += f[2 * n];
            fy += f[2 * n + 1];
        }
        let fmax = nodes
            .iter()
            .map(|&n| f[2 * n].hypot(f[2 * n + 1]))
            .fold(0.0f64, f64::max);
        println!("  {tag}: F = ({fx:.4}, {fy:.4}) N/m, largest nodal {fmax:.3e} N/m");
    }
}
