//! Checkpoint files of a phonation run: [`Phonation::save_checkpoint`] writes
//! everything the run's future depends on, [`Phonation::restore`] builds the model of
//! the same case and options again and continues from the file, bit for bit as the
//! run that wrote it would have continued.
//!
//! # What a checkpoint holds
//!
//! * the flow: state and rate, node positions (now, next, at the alpha level), mesh
//!   velocity, the integrator of the last step (backward-Euler start or
//!   generalized-alpha), the GMRES guess increments, the stabilization history, the
//!   zero-velocity set and cell drag of the closure, the residual floor, the last
//!   step's report (its iteration count decides the next step's first assembly), and
//!   the stale LU factors that precondition GMRES, kept as the matrix they factor
//!   (refactored on restore: the same matrix gives the same factors, so the restored
//!   run preconditions, and refactors when GMRES is slow, exactly where the
//!   uninterrupted run does);
//! * the structure: `u, v, a`, time, the HHT previous-step force, the nodal forces
//!   of the fluid, the forces of the last converged step (the next step's
//!   tolerance scale), modified Newton's kept factors (as their matrix), and the
//!   contact pair's history (multipliers, friction's stick points and tractions, the
//!   closed set, the frictional work) and last evaluation;
//! * the coupling: closure state (closed rows, row gaps, zero-velocity nodes), the
//!   interface forces, step count, interface work, phase times, the last report
//!   (the implicit coupling's Aitken factor and residuals start afresh every step,
//!   so there is nothing of them to keep);
//! * the phonation model: the whole recorded [`crate::History`], the damping work and
//!   the cells the probes were last found in.
//!
//! What is built from the case and options (meshes, matrices, boundary conditions,
//! the pre-adduction) is built again by [`Phonation::restore`], which is why the case
//! and the options must be those of the run (checked, see below). Changes made
//! between steps through [`Phonation::simulation_mut`] (a boundary condition, a
//! load) are not in a checkpoint.
//!
//! # File format (version 3: version 2 plus the IQN-ILS columns), little-endian
//!
//! ```text
//!   0   8 bytes  magic "VOXRSCKP"
//!   8   u32      format version (3)
//!  12   u32      reserved (0)
//!  16   u64      body length B
//!  24   B bytes  body, a voxrs_fem::stateio stream:
//!                  section "header": voxrs version, threads, steps, time [s],
//!                    fingerprint hash (FNV-1a 64 of its lines), fingerprint lines
//!                    (key, value): case fields, options, model sizes and hashes
//!                  section "state": Phonation → coupling → flow, hht (contact) ...
//!                  section "end"
//!  24+B u64      FNV-1a 64 checksum of bytes [0, 24 + B)
//! ```
//!
//! Values are `u64` or the IEEE bits of `f64` (so they come back bit for bit),
//! vectors and strings length-prefixed, with named section markers that a reader of
//! another layout stops at. A file that is too short, has another magic or format
//! version, is truncated or damaged (length or checksum), or was written for another
//! case, other options or another model is refused with a
//! [`CouplingError::Checkpoint`] naming the file and what is wrong (the fields that
//! differ, with both values). The file is written to a temporary file in the same
//! directory (`.<name>.<pid>.tmp`), synced, and renamed over the target: a kill
//! while writing leaves the previous checkpoint (or none), never a partial one; the
//! temporary file such a kill leaves is removed by the next checkpoint written to the
//! same path. (So two runs must not write checkpoints to the same path.)
//!
//! # What invalidates one
//!
//! Any change of a case field that the run depends on (all but `case.name`,
//! `case.description`, `time.duration_s` and `output.directory`, `snapshot_every`,
//! `psd_window`, `fold_modes`, `formants`), of an option, or of the model built from
//! them (another voxrs version that meshes differently). The bit-for-bit guarantee
//! needs the same build and the same number of threads (the parallel assembly is
//! deterministic for any thread count, but the factorizations split their work by
//! it); a checkpoint resumed with another thread count continues correctly, not bit
//! for bit (the header records the count).

use crate::error::{CouplingError, Result};
use crate::phonation::{Phonation, PhonationOptions};
use crate::simulation::CouplingOptions;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use voxrs_fem::mesh::Mesh;
use voxrs_fem::stateio::{fnv1a64, StateReader, StateWriter};
use voxrs_fem::FemError;
use voxrs_phonation::case::Case;

/// The first bytes of a checkpoint file.
pub const MAGIC: &[u8; 8] = b"VOXRSCKP";
/// The layout this version writes and reads.
pub const FORMAT_VERSION: u32 = 3;
/// Bytes of the fixed header (magic, version, reserved, body length) and the checksum.
const HEADER_BYTES: usize = 24;
const CHECKSUM_BYTES: usize = 8;

/// Case fields that do not change a run's future (names, where output goes, how it
/// is analysed, how long the run is meant to go): not in the fingerprint, so a run
/// may be continued under another name or for longer.
const NOT_IN_FINGERPRINT: [&str; 8] = [
    "case.name",
    "case.description",
    "time.duration_s",
    "output.directory",
    "output.snapshot_every",
    "output.psd_window",
    "output.fold_modes",
    "output.formants",
];

/// What a checkpoint file says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckpointInfo {
    /// Size of the file [bytes].
    pub bytes: u64,
    pub format_version: u32,
    /// The voxrs version that wrote it.
    pub voxrs_version: String,
    /// Threads of the run that wrote it (a resumed run is bit for bit the same with
    /// the same count).
    pub threads: usize,
    /// Coupled steps taken and time [s] at the checkpoint.
    pub steps: usize,
    pub time_s: f64,
    /// FNV-1a 64 of the fingerprint lines.
    pub fingerprint_hash: u64,
    /// What the run was built from: `(key, value)` with keys `case:<field>`,
    /// `option:<name>` and `model:<property>`.
    pub fingerprint: Vec<(String, String)>,
}

fn problem(path: &Path, problem: impl Into<String>) -> CouplingError {
    CouplingError::Checkpoint {
        path: path.display().to_string(),
        problem: problem.into(),
    }
}

/// The fingerprint lines of the case and the options.
pub(crate) fn case_fields(case: &Case, o: &PhonationOptions) -> Result<Vec<(String, String)>> {
    let mut out: Vec<(String, String)> = case
        .flat_fields()?
        .into_iter()
        .filter(|(k, _)| !NOT_IN_FINGERPRINT.contains(&k.as_str()))
        .map(|(k, v)| (format!("case:{k}"), v))
        .collect();
    // Every field named: an option added to the structs must be added here.
    let PhonationOptions {
        flow_model,
        coupling,
        hht_alpha,
        preadduction_load_steps,
        rho_inf,
        dt_s,
        solid_rtol,
        seal,
        valve_floor,
        solid_modified_newton,
        flow_linear_solver,
        flow_factor_precision,
    } = *o;
    let CouplingOptions {
        scheme,
        predictor,
        max_subiterations,
        tolerance,
        tolerance_m,
        initial_relaxation,
        acceleration,
        reuse_steps,
    } = coupling;
    let options: [(&str, String); 19] = [
        ("flow_model", format!("{flow_model:?}")),
        ("coupling", scheme.name().to_string()),
        ("predictor", format!("{predictor:?}")),
        ("max_subiterations", max_subiterations.to_string()),
        ("tolerance", format!("{tolerance:?}")),
        ("tolerance_m", format!("{tolerance_m:?}")),
        ("initial_relaxation", format!("{initial_relaxation:?}")),
        ("acceleration", acceleration.name().to_string()),
        ("reuse_steps", reuse_steps.to_string()),
        ("hht_alpha", format!("{hht_alpha:?}")),
        (
            "preadduction_load_steps",
            preadduction_load_steps.to_string(),
        ),
        ("rho_inf", format!("{rho_inf:?}")),
        ("dt_s", format!("{dt_s:?}")),
        ("solid_rtol", format!("{solid_rtol:?}")),
        ("seal", seal.name().to_string()),
        ("valve_floor", format!("{valve_floor:?}")),
        ("solid_modified_newton", solid_modified_newton.to_string()),
        ("flow_linear_solver", format!("{flow_linear_solver:?}")),
        (
            "flow_factor_precision",
            format!("{flow_factor_precision:?}"),
        ),
    ];
    out.extend(options.into_iter().map(|(k, v)| (format!("option:{k}"), v)));
    Ok(out)
}

/// Hash of a mesh: node coordinates (bits), cell kinds and connectivity.
fn mesh_hash(m: &Mesh) -> String {
    let mut w = StateWriter::new();
    w.points(m.nodes());
    for c in 0..m.n_cells() {
        w.str(&format!("{:?}", m.cell_kind(c)));
        w.usizes(m.cell(c));
    }
    format!("{:016x}", fnv1a64(w.bytes()))
}

/// The fingerprint lines of the model built: sizes and hashes of the meshes, the
/// probes.
pub(crate) fn model_fields(fluid: &Mesh, solid: &Mesh, probes: &[String]) -> Vec<(String, String)> {
    [
        ("fluid_nodes", fluid.n_nodes().to_string()),
        ("fluid_cells", fluid.n_cells().to_string()),
        ("fluid_mesh_hash", mesh_hash(fluid)),
        ("solid_nodes", solid.n_nodes().to_string()),
        ("solid_cells", solid.n_cells().to_string()),
        ("solid_mesh_hash", mesh_hash(solid)),
        ("probes", probes.join(",")),
    ]
    .into_iter()
    .map(|(k, v)| (format!("model:{k}"), v))
    .collect()
}

fn fingerprint_hash(lines: &[(String, String)]) -> u64 {
    let mut text = String::new();
    for (k, v) in lines {
        text.push_str(k);
        text.push('=');
        text.push_str(v);
        text.push('\n');
    }
    fnv1a64(text.as_bytes())
}

/// Checks that `saved` and `ours` agree on every key starting with one of
/// `prefixes`; the error lists what differs, with both values.
fn compare(
    path: &Path,
    saved: &[(String, String)],
    ours: &[(String, String)],
    prefixes: &[&str],
    what: &str,
) -> Result<()> {
    let pick = |v: &[(String, String)]| -> BTreeMap<String, String> {
        v.iter()
            .filter(|(k, _)| prefixes.iter().any(|p| k.starts_with(p)))
            .cloned()
            .collect()
    };
    let (a, b) = (pick(saved), pick(ours));
    let name = |k: &str| -> String {
        match k.split_once(':') {
            Some(("case", f)) => format!("case field {f}"),
            Some(("option", f)) => format!("option {f}"),
            Some(("model", f)) => format!("model {f}"),
            _ => k.to_string(),
        }
    };
    let mut diffs = Vec::new();
    for k in a.keys().chain(b.keys().filter(|k| !a.contains_key(*k))) {
        match (a.get(k), b.get(k)) {
            (Some(x), Some(y)) if x != y => {
                diffs.push(format!("{} is {x} in the checkpoint, {y} here", name(k)))
            }
            (Some(x), None) => diffs.push(format!("{} = {x} only in the checkpoint", name(k))),
            (None, Some(y)) => diffs.push(format!("{} = {y} only here", name(k))),
            _ => {}
        }
    }
    if diffs.is_empty() {
        return Ok(());
    }
    const SHOWN: usize = 6;
    let more = if diffs.len() > SHOWN {
        format!(" (and {} more)", diffs.len() - SHOWN)
    } else {
        String::new()
    };
    diffs.truncate(SHOWN);
    Err(problem(
        path,
        format!("it was written for {what}: {}{more}", diffs.join("; ")),
    ))
}

/// Checks the frame of a checkpoint file and reads its header; returns the info
/// and a reader positioned at the state.
fn open<'a>(path: &Path, bytes: &'a [u8]) -> Result<(CheckpointInfo, StateReader<'a>)> {
    let n = bytes.len();
    if n < HEADER_BYTES + CHECKSUM_BYTES || &bytes[..8] != MAGIC {
        if n >= 8 && &bytes[..8] == MAGIC {
            return Err(problem(
                path,
                format!("it is truncated: {n} bytes, shorter than a checkpoint's header"),
            ));
        }
        return Err(problem(
            path,
            format!("it is not a voxrs checkpoint ({n} bytes, without the \"VOXRSCKP\" mark)"),
        ));
    }
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != FORMAT_VERSION {
        return Err(problem(
            path,
            format!(
                "it has format version {version}; this voxrs ({}) reads version {FORMAT_VERSION}",
                env!("CARGO_PKG_VERSION")
            ),
        ));
    }
    let body = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    let want = (HEADER_BYTES as u64 + CHECKSUM_BYTES as u64).saturating_add(body);
    if (n as u64) < want {
        return Err(problem(
            path,
            format!(
                "it is truncated: {n} bytes where its header says {want} (a write that did \
                 not finish, or a partial copy)"
            ),
        ));
    }
    if (n as u64) > want {
        return Err(problem(
            path,
            format!(
                "it is damaged: {} bytes after the end its header gives",
                n as u64 - want
            ),
        ));
    }
    let end = n - CHECKSUM_BYTES;
    let sum = u64::from_le_bytes(bytes[end..].try_into().expect("8 bytes"));
    if sum != fnv1a64(&bytes[..end]) {
        return Err(problem(
            path,
            "it is damaged: its checksum does not match its contents",
        ));
    }
    let mut r = StateReader::new(&bytes[HEADER_BYTES..end]);
    let read = |r: &mut StateReader<'a>| -> voxrs_fem::Result<CheckpointInfo> {
        r.section("header")?;
        let voxrs_version = r.str("voxrs version")?;
        let threads = r.usize("threads")?;
        let steps = r.usize("steps")?;
        let time_s = r.f64("time")?;
        let fingerprint_hash = r.u64("fingerprint hash")?;
        let k = r.usize("fingerprint lines")?;
        let mut fingerprint = Vec::new();
        for _ in 0..k {
            let key = r.str("fingerprint key")?;
            let value = r.str("fingerprint value")?;
            fingerprint.push((key, value));
        }
        Ok(CheckpointInfo {
            bytes: n as u64,
            format_version: version,
            voxrs_version,
            threads,
            steps,
            time_s,
            fingerprint_hash,
            fingerprint,
        })
    };
    let info = read(&mut r).map_err(|e| state_problem(path, e.into()))?;
    Ok((info, r))
}

/// A reading error as a checkpoint problem of `path`.
fn state_problem(path: &Path, e: CouplingError) -> CouplingError {
    match e {
        CouplingError::Fem(FemError::Checkpoint(m))
        | CouplingError::Flow(voxrs_flow::error::FlowError::Fem(FemError::Checkpoint(m))) => {
            problem(path, format!("its state does not fit this model: {m}"))
        }
        CouplingError::Checkpoint { .. } => e,
        other => problem(path, format!("restoring its state failed: {other}")),
    }
}

fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| problem(path, format!("cannot be read: {e}")))
}

/// Reads what a checkpoint file says about itself (checking its frame and
/// checksum), without building a model.
pub fn checkpoint_info(path: impl AsRef<Path>) -> Result<CheckpointInfo> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    Ok(open(path, &bytes)?.0)
}

/// Writes `bytes` to `path` through a temporary file in the same directory, synced
/// and then renamed over `path`: a kill at any moment leaves either the old file or
/// the new one.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file")
    })?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // The rename itself on disk (best effort: not every platform opens directories).
        if let Ok(d) = std::fs::File::open(&dir) {
            let _ = d.sync_all();
        }
        remove_stale_temporaries(&dir, &name.to_string_lossy());
        Ok(())
    };
    let out = write();
    if out.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    out
}

/// Removes `.<name>.<pid>.tmp` files beside the checkpoint `name` that a writer
/// killed while writing left (best effort; the checkpoint itself was never touched).
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{name}.");
    for e in entries.flatten() {
        let file = e.file_name();
        let file = file.to_string_lossy();
        let stale = file
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(".tmp"))
            .is_some_and(|pid| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()));
        if stale {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

impl Phonation {
    /// Writes a checkpoint of the run to `path` (atomically: a temporary file in the
    /// same directory, synced, renamed over `path`). See the [module
    /// docs](crate::checkpoint) for what it holds and its format. Returns what the
    /// file says about itself.
    pub fn save_checkpoint(&self, path: impl AsRef<Path>) -> Result<CheckpointInfo> {
        let path = path.as_ref();
        let mut w = StateWriter::new();
        let fingerprint = self.fingerprint().to_vec();
        let hash = fingerprint_hash(&fingerprint);
        let threads = rayon::current_num_threads();
        let steps = self.simulation().steps();
        let time_s = self.time();
        w.section("header");
        w.str(env!("CARGO_PKG_VERSION"));
        w.usize(threads);
        w.usize(steps);
        w.f64(time_s);
        w.u64(hash);
        w.usize(fingerprint.len());
        for (k, v) in &fingerprint {
            w.str(k);
            w.str(v);
        }
        w.section("state");
        self.save_state(&mut w)
            .map_err(|e| problem(path, format!("the state could not be written: {e}")))?;
        w.section("end");
        let body = w.into_bytes();
        let mut file = Vec::with_capacity(HEADER_BYTES + body.len() + CHECKSUM_BYTES);
        file.extend_from_slice(MAGIC);
        file.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        file.extend_from_slice(&0u32.to_le_bytes());
        file.extend_from_slice(&(body.len() as u64).to_le_bytes());
        file.extend_from_slice(&body);
        let sum = fnv1a64(&file);
        file.extend_from_slice(&sum.to_le_bytes());
        write_atomic(path, &file).map_err(|e| problem(path, format!("cannot be written: {e}")))?;
        Ok(CheckpointInfo {
            bytes: file.len() as u64,
            format_version: FORMAT_VERSION,
            voxrs_version: env!("CARGO_PKG_VERSION").into(),
            threads,
            steps,
            time_s,
            fingerprint_hash: hash,
            fingerprint,
        })
    }

    /// The run of `case` with `options` continued from the checkpoint at `path`: the
    /// model is built again (pre-adduction included) and its state replaced by the
    /// file's, so that the next steps are bit for bit those the run that wrote it
    /// would have taken (same build and thread count). The case and options must be
    /// those of that run: otherwise, and for a file that is not a checkpoint, is
    /// truncated or damaged, the error names the file and what is wrong (checked
    /// before the model is built where possible).
    pub fn restore(case: &Case, options: PhonationOptions, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = read_file(path)?;
        let (info, mut r) = open(path, &bytes)?;
        let ours = case_fields(case, &options)?;
        compare(
            path,
            &info.fingerprint,
            &ours,
            &["case:", "option:"],
            "another case or other options",
        )?;
        let mut ph = Phonation::new(case, options)?;
        compare(
            path,
            &info.fingerprint,
            ph.fingerprint(),
            &["model:"],
            "another model of the same case and options (another voxrs version?)",
        )?;
        let load = |r: &mut StateReader, ph: &mut Phonation| -> Result<()> {
            r.section("state")?;
            ph.load_state(r)?;
            r.section("end")?;
            r.finish()?;
            Ok(())
        };
        load(&mut r, &mut ph).map_err(|e| state_problem(path, e))?;
        if ph.simulation().steps() != info.steps {
            return Err(problem(
                path,
                format!(
                    "its header says {} steps, its state {}",
                    info.steps,
                    ph.simulation().steps()
                ),
            ));
        }
        Ok(ph)
    }
}
