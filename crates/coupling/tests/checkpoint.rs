//! Checkpoints of the phonation model: a run stopped, written to a file and
//! continued in a new model from the file gives the same history bit for bit as the
//! run that went straight on; checkpoints of another case or other options, and
//! damaged or truncated files, are refused with a message that names the problem.
//!
//! The model is the shipped [i:] case made coarse (folds at half density, 2 500 air
//! cells) so that a few steps take seconds.

use std::path::PathBuf;
use voxrs_coupling::{CouplingError, History, Phonation, PhonationOptions, Scheme};
use voxrs_flow::state::FlowModel;
use voxrs_phonation::case::Case;

fn case(name: &str) -> Case {
    let path = format!("{}/../../cases/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("mesh_density = 1.0", "mesh_density = 0.5")
        .replace("air_cells = 11000", "air_cells = 2500");
    Case::parse(&text, &path, "").unwrap()
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("voxrs-checkpoint-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Every signal of `a` and `b`, wall times aside, bit for bit; the first difference.
fn first_difference(a: &History, b: &History) -> Option<String> {
    let pairs: Vec<(&str, &Vec<f64>, &Vec<f64>)> = vec![
        ("t_s", &a.t_s, &b.t_s),
        ("glottal_width_m", &a.glottal_width_m, &b.glottal_width_m),
        ("width_inferior_m", &a.width_inferior_m, &b.width_inferior_m),
        ("width_superior_m", &a.width_superior_m, &b.width_superior_m),
        ("left_edge_x_m", &a.left_edge_x_m, &b.left_edge_x_m),
        ("right_edge_x_m", &a.right_edge_x_m, &b.right_edge_x_m),
        (
            "right_inferior_ux_m",
            &a.right_inferior_ux_m,
            &b.right_inferior_ux_m,
        ),
        (
            "right_superior_ux_m",
            &a.right_superior_ux_m,
            &b.right_superior_ux_m,
        ),
        (
            "glottal_flow_m2_s",
            &a.glottal_flow_m2_s,
            &b.glottal_flow_m2_s,
        ),
        ("inlet_flow_m2_s", &a.inlet_flow_m2_s, &b.inlet_flow_m2_s),
        ("max_velocity_m_s", &a.max_velocity_m_s, &b.max_velocity_m_s),
        ("contact_elements", &a.contact_elements, &b.contact_elements),
        ("contact_length_m", &a.contact_length_m, &b.contact_length_m),
        ("closed_rows", &a.closed_rows, &b.closed_rows),
        (
            "interface_work",
            &a.interface_work_j_per_m,
            &b.interface_work_j_per_m,
        ),
        (
            "damping_work",
            &a.damping_work_j_per_m,
            &b.damping_work_j_per_m,
        ),
        (
            "friction_work",
            &a.friction_work_j_per_m,
            &b.friction_work_j_per_m,
        ),
        (
            "kinetic_energy",
            &a.kinetic_energy_j_per_m,
            &b.kinetic_energy_j_per_m,
        ),
        (
            "strain_energy",
            &a.strain_energy_j_per_m,
            &b.strain_energy_j_per_m,
        ),
        (
            "worst_cell_quality",
            &a.worst_cell_quality,
            &b.worst_cell_quality,
        ),
        ("flow_iterations", &a.flow_iterations, &b.flow_iterations),
        ("solid_iterations", &a.solid_iterations, &b.solid_iterations),
        ("subiterations", &a.subiterations, &b.subiterations),
    ];
    let probes = a
        .probe_pressure_pa
        .iter()
        .zip(&b.probe_pressure_pa)
        .chain(a.probe_velocity_m_s.iter().zip(&b.probe_velocity_m_s))
        .map(|(x, y)| ("probe", x, y));
    for (name, x, y) in pairs.into_iter().chain(probes) {
        if x.len() != y.len() {
            return Some(format!("{name}: {} against {} values", x.len(), y.len()));
        }
        if let Some(k) = (0..x.len()).find(|&k| x[k].to_bits() != y[k].to_bits()) {
            return Some(format!("{name}[{k}]: {:e} against {:e}", x[k], y[k]));
        }
    }
    None
}

/// `n` steps straight against `n / 2`, a checkpoint, a new model from it and the rest.
fn restart_matches(case: &Case, opts: PhonationOptions, n: usize, file: &str) {
    let mut straight = Phonation::new(case, opts).unwrap();
    for _ in 0..n {
        straight.step().unwrap();
    }
    let mut first = Phonation::new(case, opts).unwrap();
    for _ in 0..n / 2 {
        first.step().unwrap();
    }
    let path = temp(file);
    let info = first.save_checkpoint(&path).unwrap();
    assert_eq!(info.steps, n / 2);
    assert_eq!(info.bytes, std::fs::metadata(&path).unwrap().len());
    // The first run goes on too: writing a checkpoint changes nothing.
    for _ in n / 2..n {
        first.step().unwrap();
    }
    let mut resumed = Phonation::restore(case, opts, &path).unwrap();
    assert_eq!(resumed.simulation().steps(), n / 2);
    for _ in n / 2..n {
        resumed.step().unwrap();
    }
    for (who, h) in [
        ("resumed", resumed.history()),
        ("checkpointing", first.history()),
    ] {
        if let Some(d) = first_difference(straight.history(), h) {
            panic!("the {who} run differs from the straight one at {d}");
        }
    }
    let (s, r) = (straight.simulation(), resumed.simulation());
    assert_eq!(s.flow().state(), r.flow().state());
    assert_eq!(s.flow().coordinates(), r.flow().coordinates());
    assert_eq!(s.solid().state(), r.solid().state());
    assert_eq!(s.closure_state(), r.closure_state());
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn explicit_compressible_run_continues_bit_for_bit() {
    let c = case("vowel_i.toml");
    let opts = PhonationOptions::from_case(&c).unwrap();
    assert_eq!(opts.coupling.scheme, Scheme::Explicit);
    assert_eq!(opts.flow_model, FlowModel::Compressible);
    restart_matches(&c, opts, 8, "explicit.ckpt");
}

#[test]
fn implicit_incompressible_run_with_modified_newton_continues_bit_for_bit() {
    let c = case("vowel_i_phonating.toml");
    let mut opts = PhonationOptions::from_case(&c).unwrap();
    assert_eq!(opts.coupling.scheme, Scheme::Implicit);
    opts.flow_model = FlowModel::Incompressible;
    // The structure's kept factors are part of the checkpoint too.
    opts.solid_modified_newton = true;
    restart_matches(&c, opts, 8, "implicit.ckpt");
}

#[test]
fn incremental_mesh_motion_continues_bit_for_bit_with_its_base() {
    // Rebased whenever a cell has lost 0.5% of its shape, so that the base changes
    // within the first half and again after the checkpoint; the base and the rebase
    // count are part of the checkpoint.
    let mut c = case("vowel_i_phonating.toml");
    c.flow.mesh_motion = "incremental".into();
    c.flow.mesh_rebase_quality = 0.995;
    let mut opts = PhonationOptions::from_case(&c).unwrap();
    opts.coupling.scheme = Scheme::Explicit;
    opts.flow_model = FlowModel::Incompressible;
    let mut probe = Phonation::new(&c, opts).unwrap();
    for _ in 0..8 {
        probe.step().unwrap();
    }
    let rebases = probe.simulation().mesh_motion().rebases();
    assert!(rebases >= 2, "{rebases} rebases in 8 steps");
    restart_matches(&c, opts, 8, "incremental.ckpt");
}

fn problem_of(e: CouplingError) -> String {
    match e {
        CouplingError::Checkpoint { problem, .. } => problem,
        other => panic!("not a checkpoint error: {other}"),
    }
}

#[test]
fn checkpoints_of_other_cases_options_or_damaged_files_are_refused() {
    let c = case("vowel_i.toml");
    let opts = PhonationOptions::from_case(&c).unwrap();
    let mut ph = Phonation::new(&c, opts).unwrap();
    ph.step().unwrap();
    let path = temp("refused.ckpt");
    // What a writer killed while writing leaves is removed by the next write; other
    // files are not.
    let stale = path.with_file_name(".refused.ckpt.4242.tmp");
    let other = path.with_file_name(".refused.ckpt.mine.tmp");
    std::fs::write(&stale, b"partial").unwrap();
    std::fs::write(&other, b"keep").unwrap();
    ph.save_checkpoint(&path).unwrap();
    assert!(!stale.exists() && other.exists());
    std::fs::remove_file(&other).unwrap();

    // Other options.
    let other = PhonationOptions { dt_s: 5e-5, ..opts };
    let msg = problem_of(Phonation::restore(&c, other, &path).err().unwrap());
    assert!(
        msg.contains("another case or other options")
            && msg.contains("option dt_s is 0.0001 in the checkpoint, 5e-5 here"),
        "{msg}"
    );
    // Another case: the fields that differ, with both values.
    let other_case = case("vowel_i_phonating.toml");
    let msg = problem_of(Phonation::restore(&other_case, opts, &path).err().unwrap());
    assert!(
        msg.contains("case field boundary.lung_pressure_pa is 270.0 in the checkpoint, 400.0 here")
            && msg.contains("case field materials.model is \"svk\" in the checkpoint"),
        "{msg}"
    );
    // The name and the duration are not part of the fingerprint.
    let mut renamed = c.clone();
    renamed.case.name = "longer".into();
    renamed.time.duration_s = 1.0;
    let resumed = Phonation::restore(&renamed, opts, &path).unwrap();
    assert_eq!(resumed.simulation().steps(), 1);

    let bytes = std::fs::read(&path).unwrap();
    let damaged = temp("damaged.ckpt");
    let refused = |data: &[u8]| -> String {
        std::fs::write(&damaged, data).unwrap();
        problem_of(Phonation::restore(&c, opts, &damaged).err().unwrap())
    };
    let msg = refused(&bytes[..bytes.len() / 2]);
    assert!(msg.contains("it is truncated"), "{msg}");
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 3] ^= 0x10;
    let msg = refused(&flipped);
    assert!(msg.contains("checksum does not match"), "{msg}");
    let msg = refused(b"x = 1\n");
    assert!(msg.contains("not a voxrs checkpoint"), "{msg}");
    let mut version = bytes.clone();
    version[8] = 99;
    let msg = refused(&version);
    assert!(msg.contains("format version 99"), "{msg}");
    let missing = temp("missing.ckpt");
    let msg = problem_of(Phonation::restore(&c, opts, &missing).err().unwrap());
    assert!(msg.contains("cannot be read"), "{msg}");
    // No temporary file is left beside the checkpoint.
    let left: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty());
    std::fs::remove_file(&path).unwrap();
    std::fs::remove_file(&damaged).unwrap();
}
