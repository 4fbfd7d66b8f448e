//! The case file: one TOML document describing a whole run.
//!
//! Tables: `[case]`, `[geometry.fold]`, `[geometry.airway]`, `[geometry.tract]`,
//! optional `[geometry.mesh_files]` (Gmsh meshes in place of the built-in geometry),
//! `[materials.epithelium|slp|ligament|muscle]` and `[materials]` model, `[air]`,
//! `[boundary]`, `[adduction]`, `[time]`, `[flow]`, `[output]`. Every table rejects
//! unknown keys (`deny_unknown_fields`). Parsing is done by serde; its errors are
//! mapped back to the dotted field path (from the error's position in the text),
//! the value written there and what is allowed. A parsed case is then validated
//! field by field against physical ranges, each error naming field, value and
//! allowed range. Units are in the key names (`_mm`, `_pa`, `_s`, ...); the
//! accessors convert to SI. The format is documented in `docs/case-format.md`.

use crate::airway_mesh::AirwayParams;
use crate::area_function::{AreaFunction, WidthProfile};
use crate::error::{PhonationError, Result};
use crate::fold_mesh::{FoldCounts, LayerThickness};
use crate::m5::M5Params;
use crate::modal::LayerMaterial;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub case: CaseInfo,
    pub geometry: Geometry,
    pub materials: Materials,
    pub air: Air,
    pub boundary: Boundary,
    pub adduction: Adduction,
    pub time: Time,
    pub flow: Flow,
    pub output: Output,
    /// Directory of the case file (for relative paths); not part of the file.
    #[serde(skip)]
    pub base_dir: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseInfo {
    pub name: String,
    #[serde(default)]
    pub description: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    pub fold: FoldGeometry,
    pub airway: AirwayGeometry,
    pub tract: TractGeometry,
    #[serde(default)]
    pub mesh_files: Option<MeshFiles>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FoldGeometry {
    pub medial_thickness_mm: f64,
    pub exit_radius_mm: f64,
    pub glottal_angle_deg: f64,
    pub inferior_angle_deg: f64,
    pub depth_mm: f64,
    pub glottal_gap_mm: f64,
    pub epithelium_mm: f64,
    pub slp_mm: f64,
    pub ligament_mm: f64,
    #[serde(default = "one")]
    pub mesh_density: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirwayGeometry {
    pub trachea_length_mm: f64,
    pub junction_flat_mm: f64,
    pub junction_transition_mm: f64,
    pub glottis_cells: i64,
    pub end_cell_size_mm: f64,
    pub column_doublings: i64,
    /// Air cells wanted before column doublings (rows follow the channel width).
    #[serde(default = "default_air_cells")]
    pub air_cells: i64,
}

fn default_air_cells() -> i64 {
    11_000
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractGeometry {
    /// A shipped table (`story2008_i`, ...) or a path to a table file.
    pub area_function: String,
    /// Length the table is stretched to; native length if absent.
    #[serde(default)]
    pub length_mm: Option<f64>,
    /// `gamma` of `w = w_max (A / A_max)^gamma`.
    pub width_exponent: f64,
    /// `w_max`; `d_max (pi/2) / 1.84` if absent.
    #[serde(default)]
    pub max_width_mm: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshFiles {
    /// Gmsh file of both folds (physical surfaces = layers, physical curves = tags).
    pub folds: String,
    /// Gmsh file of the air.
    pub air: String,
}

fn default_plane() -> String {
    "plane_strain".into()
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Materials {
    /// Solid model: `linear`, `svk` or `neo_hookean`.
    pub model: String,
    /// The 2D idealization of the folds: `plane_strain` (the default) or
    /// `plane_stress` (what ANSYS's 2D structural elements assume unless told
    /// otherwise). See [`Case::layer_materials`].
    #[serde(default = "default_plane")]
    pub plane: String,
    pub epithelium: Material,
    pub slp: Material,
    pub ligament: Material,
    pub muscle: Material,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
    pub rayleigh_alpha_per_s: f64,
    pub rayleigh_beta_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Air {
    pub sound_speed_m_s: f64,
    pub density_kg_m3: f64,
    pub dynamic_viscosity_pa_s: f64,
    pub heat_capacity_ratio: f64,
    pub gas_constant_j_kg_k: f64,
    pub specific_heat_j_kg_k: f64,
    pub thermal_conductivity_w_m_k: f64,
    pub stagnation_temperature_k: f64,
    pub atmospheric_pressure_pa: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Boundary {
    pub lung_pressure_pa: f64,
    pub lips_pressure_pa: f64,
    pub closure_gap_mm: f64,
    pub contact_friction: f64,
    /// How the glottal rows below the closure gap stop the flow: `downstream` (the
    /// default), `whole` or `valve` (docs/coupling.md).
    #[serde(default = "default_seal")]
    pub closure_seal: String,
}

fn default_seal() -> String {
    "downstream".into()
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adduction {
    /// Prescribed medial displacement of each fold's lateral end (static step), mm.
    pub lateral_displacement_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    pub step_s: f64,
    pub duration_s: f64,
    /// The coupling of air and folds each step: `explicit` (the paper's staggered
    /// scheme, the default) or `implicit` (sub-iterations to an interface tolerance).
    #[serde(default = "default_coupling")]
    pub coupling: String,
    /// Where the air's mesh is put for the new time level before the structure has
    /// moved: `previous` (the structure's last position, the paper; the default) or
    /// `linear` (`u + dt v`: no one-step lag, docs/coupling.md).
    #[serde(default = "default_predictor")]
    pub predictor: String,
    /// How the implicit coupling's sub-iterations are accelerated: `aitken` (the
    /// default) or `iqn-ils` (interface quasi-Newton, docs/coupling.md).
    #[serde(default = "default_acceleration")]
    pub acceleration: String,
}

fn default_coupling() -> String {
    "explicit".into()
}

fn default_predictor() -> String {
    "previous".into()
}

fn default_acceleration() -> String {
    "aitken".into()
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Flow {
    /// `compressible` or `incompressible`.
    pub model: String,
    pub incompressible_bulk_modulus_pa: f64,
    pub energy_equation: bool,
    /// How the air mesh follows the folds: `reference` (one pseudo-elastic operator
    /// on the reference mesh) or `incremental` (the operator re-assembled on the
    /// current mesh whenever a cell has lost `mesh_rebase_quality` of its shape;
    /// docs/coupling.md).
    #[serde(default = "default_mesh_motion")]
    pub mesh_motion: String,
    /// Stiffening exponent chi of the mesh motion (cell stiffness `(A_mean/A)^chi`).
    #[serde(default = "default_mesh_stiffening")]
    pub mesh_stiffening: f64,
    /// Relative cell quality below which the incremental motion is rebased.
    #[serde(default = "default_mesh_rebase_quality")]
    pub mesh_rebase_quality: f64,
}

fn default_mesh_motion() -> String {
    "reference".into()
}

fn default_mesh_stiffening() -> f64 {
    0.0
}

fn default_mesh_rebase_quality() -> f64 {
    0.7
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    pub directory: String,
    pub probes: Vec<String>,
    pub snapshot_every: i64,
    pub psd_window: i64,
    pub fold_modes: i64,
    pub formants: i64,
}

/// The name of a table header line `[a.b]   # comment`.
fn header_name(line: &str) -> String {
    let t = line.trim().trim_start_matches('[');
    t.split(']').next().unwrap_or("").trim().to_string()
}

/// The text at `span`, the dotted path of the table and key around it.
fn locate(src: &str, span: std::ops::Range<usize>) -> (String, String) {
    let start = span.start.min(src.len());
    let end = span.end.min(src.len()).max(start);
    let value = src[start..end].trim().to_string();
    let mut table = String::new();
    let mut key = String::new();
    let mut pos = 0;
    for line in src.split_inclusive('\n') {
        let t = line.trim();
        if pos > start {
            break;
        }
        if t.starts_with('[') {
            table = header_name(t);
            key.clear();
        }
        if pos + line.len() > start {
            if let Some((k, _)) = line.split_once('=') {
                key = k.trim().to_string();
            }
        }
        pos += line.len();
    }
    let path = match (table.is_empty(), key.is_empty()) {
        (true, _) => key,
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    };
    (path, value)
}

fn parse_error(src: &str, origin: &str, e: toml::de::Error) -> PhonationError {
    let msg = e.message().to_string();
    let (path, value) = e
        .span()
        .map(|s| locate(src, s))
        .unwrap_or_else(|| (String::new(), String::new()));
    let quoted = |m: &str| -> Option<String> {
        let a = m.find('`')?;
        let b = m[a + 1..].find('`')? + a + 1;
        Some(m[a + 1..b].to_string())
    };
    if msg.starts_with("unknown field") {
        let name = quoted(&msg).unwrap_or_default();
        let allowed = msg
            .split_once("expected ")
            .map(|(_, r)| r.replace('`', "'"))
            .unwrap_or_else(|| "the documented keys".into());
        let table = path.rsplit_once('.').map(|(t, _)| t.to_string());
        let field = match (table, path.contains('.')) {
            (Some(_), true) if !path.ends_with(&name) => format!("{path}.{name}"),
            (Some(t), true) => format!("{t}.{name}"),
            _ if path.is_empty() => name.clone(),
            _ => {
                if path == name {
                    name.clone()
                } else {
                    format!("{path}.{name}")
                }
            }
        };
        return PhonationError::field(field, "unknown key", format!("'{name}'"), allowed);
    }
    if msg.starts_with("missing field") {
        let name = quoted(&msg).unwrap_or_default();
        // The span of a missing-field error covers the table that lacks it.
        let table = src[e.span().map(|s| s.start).unwrap_or(0).min(src.len())..]
            .lines()
            .next()
            .filter(|l| l.trim().starts_with('['))
            .map(header_name)
            .unwrap_or_else(|| path.split('.').next().unwrap_or("").to_string());
        let field = if table.is_empty() {
            name.clone()
        } else {
            format!("{table}.{name}")
        };
        return PhonationError::field(
            field,
            "required key is missing",
            "nothing",
            "see docs/case-format.md for its unit and range",
        );
    }
    if msg.starts_with("invalid type") {
        let allowed = msg
            .split_once("expected ")
            .map(|(_, r)| match r.trim() {
                "f64" => "a number".to_string(),
                "i64" => "an integer".to_string(),
                "a boolean" => "true or false".to_string(),
                other => other.to_string(),
            })
            .unwrap_or_else(|| "the documented type".into());
        return PhonationError::field(path, "wrong type", value, allowed);
    }
    PhonationError::Parse {
        path: origin.into(),
        message: e.to_string(),
    }
}

/// The allowed numbers of fold modes and formants (`output.fold_modes`,
/// `output.formants`; the CLI's `--fold-modes` and `--formants` use the same range).
pub const MODAL_COUNT_RANGE: (i64, i64) = (1, 50);

/// A number as a reader writes it: `1e300` and `1e-12` in exponent form, not as the
/// 301 digits or the zeros that `f64`'s `Display` gives.
pub fn fmt_number(v: f64) -> String {
    let a = v.abs();
    if v != 0.0 && a.is_finite() && !(1e-4..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

struct Check<'a> {
    errors: Vec<PhonationError>,
    _p: std::marker::PhantomData<&'a ()>,
}

impl Check<'_> {
    fn range(&mut self, field: &str, v: f64, lo: f64, hi: f64, lo_open: bool, unit: &str) {
        let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
        if !ok {
            let allowed = format!(
                "{} {} and <= {}{}",
                if lo_open { ">" } else { ">=" },
                fmt_number(lo),
                fmt_number(hi),
                if unit.is_empty() {
                    String::new()
                } else {
                    format!(" {unit}")
                }
            );
            self.errors.push(PhonationError::field(
                field,
                "out of range",
                fmt_number(v),
                allowed,
            ));
        }
    }
    fn int(&mut self, field: &str, v: i64, lo: i64, hi: i64) {
        if v < lo || v > hi {
            self.errors.push(PhonationError::field(
                field,
                "out of range",
                v,
                format!("an integer from {lo} to {hi}"),
            ));
        }
    }
    fn one_of(&mut self, field: &str, v: &str, allowed: &[&str]) {
        if !allowed.contains(&v) {
            self.errors.push(PhonationError::field(
                field,
                "not an allowed choice",
                format!("'{v}'"),
                allowed.join(", "),
            ));
        }
    }
}

impl Case {
    /// Reads and validates a case file.
    pub fn load(path: &str) -> Result<Case> {
        let text = std::fs::read_to_string(path).map_err(|e| PhonationError::Io {
            path: path.into(),
            message: e.to_string(),
        })?;
        let base = Path::new(path)
            .parent()
            .map(|p| p.to_string_lossy().to_string())
            .unwrap_or_default();
        Self::parse(&text, path, &base)
    }

    /// Parses and validates the text of a case; `origin` names it in messages and
    /// `base_dir` resolves relative paths.
    pub fn parse(text: &str, origin: &str, base_dir: &str) -> Result<Case> {
        let mut case: Case = toml::from_str(text).map_err(|e| parse_error(text, origin, e))?;
        case.base_dir = base_dir.to_string();
        case.validate()?;
        Ok(case)
    }

    /// Checks every field against its allowed range; the first error is returned.
    pub fn validate(&self) -> Result<()> {
        let mut c = Check {
            errors: Vec::new(),
            _p: std::marker::PhantomData,
        };
        let f = &self.geometry.fold;
        let g = "geometry.fold";
        c.range(
            &format!("{g}.medial_thickness_mm"),
            f.medial_thickness_mm,
            0.5,
            10.0,
            false,
            "mm",
        );
        c.range(
            &format!("{g}.exit_radius_mm"),
            f.exit_radius_mm,
            0.1,
            3.0,
            false,
            "mm",
        );
        c.range(
            &format!("{g}.glottal_angle_deg"),
            f.glottal_angle_deg,
            -30.0,
            30.0,
            false,
            "deg",
        );
        c.range(
            &format!("{g}.inferior_angle_deg"),
            f.inferior_angle_deg,
            10.0,
            80.0,
            false,
            "deg",
        );
        c.range(&format!("{g}.depth_mm"), f.depth_mm, 4.0, 20.0, false, "mm");
        c.range(
            &format!("{g}.glottal_gap_mm"),
            f.glottal_gap_mm,
            0.0,
            3.0,
            true,
            "mm",
        );
        c.range(
            &format!("{g}.epithelium_mm"),
            f.epithelium_mm,
            0.0,
            0.5,
            true,
            "mm",
        );
        c.range(&format!("{g}.slp_mm"), f.slp_mm, 0.0, 3.0, true, "mm");
        c.range(
            &format!("{g}.ligament_mm"),
            f.ligament_mm,
            0.0,
            3.0,
            true,
            "mm",
        );
        c.range(
            &format!("{g}.mesh_density"),
            f.mesh_density,
            0.25,
            8.0,
            false,
            "",
        );
        let a = &self.geometry.airway;
        let g = "geometry.airway";
        c.range(
            &format!("{g}.trachea_length_mm"),
            a.trachea_length_mm,
            10.0,
            300.0,
            false,
            "mm",
        );
        c.range(
            &format!("{g}.junction_flat_mm"),
            a.junction_flat_mm,
            0.0,
            30.0,
            false,
            "mm",
        );
        c.range(
            &format!("{g}.junction_transition_mm"),
            a.junction_transition_mm,
            1.0,
            50.0,
            false,
            "mm",
        );
        c.int(&format!("{g}.glottis_cells"), a.glottis_cells, 2, 64);
        if a.glottis_cells & 1 == 1 {
            c.errors.push(PhonationError::field(
                format!("{g}.glottis_cells"),
                "must be even (the air mesh is mirrored about the axis)",
                a.glottis_cells,
                "an even integer from 2 to 64",
            ));
        }
        c.range(
            &format!("{g}.end_cell_size_mm"),
            a.end_cell_size_mm,
            0.1,
            20.0,
            false,
            "mm",
        );
        c.int(&format!("{g}.air_cells"), a.air_cells, 0, 200_000);
        let t = &self.geometry.tract;
        let g = "geometry.tract";
        if let Some(l) = t.length_mm {
            c.range(&format!("{g}.length_mm"), l, 50.0, 300.0, false, "mm");
        }
        c.range(
            &format!("{g}.width_exponent"),
            t.width_exponent,
            0.1,
            2.0,
            false,
            "",
        );
        if let Some(w) = t.max_width_mm {
            c.range(&format!("{g}.max_width_mm"), w, 1.0, 60.0, false, "mm");
        }
        c.one_of(
            "materials.model",
            &self.materials.model,
            &["linear", "svk", "neo_hookean"],
        );
        c.one_of(
            "time.coupling",
            &self.time.coupling,
            &["explicit", "implicit"],
        );
        c.one_of(
            "time.predictor",
            &self.time.predictor,
            &["previous", "linear"],
        );
        c.one_of(
            "time.acceleration",
            &self.time.acceleration,
            &["aitken", "iqn-ils"],
        );
        c.one_of(
            "flow.mesh_motion",
            &self.flow.mesh_motion,
            &["reference", "incremental"],
        );
        c.range(
            "flow.mesh_stiffening",
            self.flow.mesh_stiffening,
            0.0,
            3.0,
            false,
            "",
        );
        c.range(
            "flow.mesh_rebase_quality",
            self.flow.mesh_rebase_quality,
            0.0,
            0.999,
            true,
            "",
        );
        c.one_of(
            "boundary.closure_seal",
            &self.boundary.closure_seal,
            &["downstream", "whole", "valve"],
        );
        c.one_of(
            "materials.plane",
            &self.materials.plane,
            &["plane_strain", "plane_stress"],
        );
        for (name, m) in self.layer_pairs() {
            let g = format!("materials.{name}");
            c.range(
                &format!("{g}.youngs_modulus_pa"),
                m.youngs_modulus_pa,
                0.0,
                1e9,
                true,
                "Pa",
            );
            c.range(
                &format!("{g}.poisson_ratio"),
                m.poisson_ratio,
                -0.99,
                0.4999,
                false,
                "",
            );
            c.range(
                &format!("{g}.density_kg_m3"),
                m.density_kg_m3,
                0.0,
                1e5,
                true,
                "kg/m^3",
            );
            c.range(
                &format!("{g}.rayleigh_alpha_per_s"),
                m.rayleigh_alpha_per_s,
                0.0,
                1e5,
                false,
                "1/s",
            );
            c.range(
                &format!("{g}.rayleigh_beta_s"),
                m.rayleigh_beta_s,
                0.0,
                1.0,
                false,
                "s",
            );
        }
        let air = &self.air;
        c.range(
            "air.sound_speed_m_s",
            air.sound_speed_m_s,
            10.0,
            3000.0,
            false,
            "m/s",
        );
        c.range(
            "air.density_kg_m3",
            air.density_kg_m3,
            0.0,
            100.0,
            true,
            "kg/m^3",
        );
        c.range(
            "air.dynamic_viscosity_pa_s",
            air.dynamic_viscosity_pa_s,
            0.0,
            1.0,
            true,
            "Pa s",
        );
        c.range(
            "air.heat_capacity_ratio",
            air.heat_capacity_ratio,
            1.0,
            2.0,
            true,
            "",
        );
        c.range(
            "air.gas_constant_j_kg_k",
            air.gas_constant_j_kg_k,
            0.0,
            1e4,
            true,
            "J/(kg K)",
        );
        c.range(
            "air.specific_heat_j_kg_k",
            air.specific_heat_j_kg_k,
            0.0,
            1e5,
            true,
            "J/(kg K)",
        );
        c.range(
            "air.thermal_conductivity_w_m_k",
            air.thermal_conductivity_w_m_k,
            0.0,
            10.0,
            false,
            "W/(m K)",
        );
        c.range(
            "air.stagnation_temperature_k",
            air.stagnation_temperature_k,
            0.0,
            2000.0,
            true,
            "K",
        );
        c.range(
            "air.atmospheric_pressure_pa",
            air.atmospheric_pressure_pa,
            0.0,
            1e7,
            true,
            "Pa",
        );
        let b = &self.boundary;
        c.range(
            "boundary.lung_pressure_pa",
            b.lung_pressure_pa,
            -1e4,
            2e4,
            false,
            "Pa",
        );
        c.range(
            "boundary.lips_pressure_pa",
            b.lips_pressure_pa,
            -1e4,
            1e4,
            false,
            "Pa",
        );
        c.range(
            "boundary.closure_gap_mm",
            b.closure_gap_mm,
            0.0,
            2.0,
            false,
            "mm",
        );
        c.range(
            "boundary.contact_friction",
            b.contact_friction,
            0.0,
            10.0,
            false,
            "",
        );
        c.range(
            "adduction.lateral_displacement_mm",
            self.adduction.lateral_displacement_mm,
            -2.0,
            2.0,
            false,
            "mm",
        );
        c.range("time.step_s", self.time.step_s, 0.0, 1e-2, true, "s");
        c.range(
            "time.duration_s",
            self.time.duration_s,
            0.0,
            100.0,
            true,
            "s",
        );
        if self.time.duration_s.is_finite()
            && self.time.step_s > 0.0
            && self.time.duration_s < self.time.step_s
        {
            c.errors.push(PhonationError::field(
                "time.duration_s",
                "shorter than one time step",
                self.time.duration_s,
                format!(">= time.step_s = {}", self.time.step_s),
            ));
        }
        c.one_of(
            "flow.model",
            &self.flow.model,
            &["compressible", "incompressible"],
        );
        c.range(
            "flow.incompressible_bulk_modulus_pa",
            self.flow.incompressible_bulk_modulus_pa,
            1e6,
            1e30,
            false,
            "Pa",
        );
        let o = &self.output;
        if o.directory.trim().is_empty() {
            c.errors.push(PhonationError::field(
                "output.directory",
                "empty",
                "''",
                "a directory path",
            ));
        }
        for p in &o.probes {
            c.one_of("output.probes", p, &["s", "g", "e", "m"]);
        }
        c.int("output.snapshot_every", o.snapshot_every, 0, i64::MAX);
        c.int("output.psd_window", o.psd_window, 16, 1 << 20);
        let (lo, hi) = MODAL_COUNT_RANGE;
        c.int("output.fold_modes", o.fold_modes, lo, hi);
        c.int("output.formants", o.formants, lo, hi);
        if self.case.name.trim().is_empty() {
            c.errors.push(PhonationError::field(
                "case.name",
                "empty",
                "''",
                "a non-empty name",
            ));
        }
        if let Some(e) = c.errors.into_iter().next() {
            return Err(e);
        }
        // Geometry that passes the ranges can still be inconsistent (arcs past the
        // lateral end, layers deeper than the fold): build the outline to find out.
        crate::m5::M5Outline::new(self.m5_params())
            .and_then(|o| {
                o.offset(
                    self.layers().epithelium_m + self.layers().slp_m + self.layers().ligament_m,
                )
            })
            .map_err(|e| {
                PhonationError::field(
                    "geometry.fold",
                    format!("inconsistent fold geometry: {e}"),
                    "the [geometry.fold] values",
                    "a fold whose layers fit inside its outline",
                )
            })?;
        self.area_function()?;
        Ok(())
    }

    fn layer_pairs(&self) -> [(&'static str, &Material); 4] {
        let m = &self.materials;
        [
            ("epithelium", &m.epithelium),
            ("slp", &m.slp),
            ("ligament", &m.ligament),
            ("muscle", &m.muscle),
        ]
    }

    /// The M5 parameters in SI.
    pub fn m5_params(&self) -> M5Params {
        let f = &self.geometry.fold;
        M5Params {
            medial_thickness_m: f.medial_thickness_mm * 1e-3,
            exit_radius_m: f.exit_radius_mm * 1e-3,
            glottal_angle_rad: f.glottal_angle_deg.to_radians(),
            inferior_angle_rad: f.inferior_angle_deg.to_radians(),
            depth_m: f.depth_mm * 1e-3,
            half_gap_m: 0.5 * f.glottal_gap_mm * 1e-3,
        }
    }

    /// Layer thicknesses in SI.
    pub fn layers(&self) -> LayerThickness {
        let f = &self.geometry.fold;
        LayerThickness {
            epithelium_m: f.epithelium_mm * 1e-3,
            slp_m: f.slp_mm * 1e-3,
            ligament_m: f.ligament_mm * 1e-3,
        }
    }

    /// Fold mesh counts.
    pub fn fold_counts(&self) -> FoldCounts {
        FoldCounts::at_density(self.geometry.fold.mesh_density)
    }

    /// Layer materials in the order epithelium, SLP, ligament, muscle, as the
    /// plane-strain solver takes them.
    ///
    /// With `materials.plane = "plane_stress"` each layer's `(E, nu)` is replaced by
    /// `E' = E (1 + 2 nu) / (1 + nu)^2`, `nu' = nu / (1 + nu)`: the plane-strain
    /// Lamé constants of these are `mu` and `lambda* = 2 lambda mu / (lambda + 2 mu)`,
    /// which is plane stress exactly for the linear and the St Venant–Kirchhoff
    /// models (`S_33 = 0` eliminated from `S = lambda tr(E) I + 2 mu E`), and its
    /// small-strain limit for neo-Hookean.
    pub fn layer_materials(&self) -> [LayerMaterial; 4] {
        let stress = self.materials.plane == "plane_stress";
        self.layer_pairs().map(|(_, m)| {
            let nu = m.poisson_ratio;
            let (e, nu) = if stress {
                (
                    m.youngs_modulus_pa * (1.0 + 2.0 * nu) / ((1.0 + nu) * (1.0 + nu)),
                    nu / (1.0 + nu),
                )
            } else {
                (m.youngs_modulus_pa, nu)
            };
            LayerMaterial {
                youngs_modulus_pa: e,
                poisson_ratio: nu,
                density_kg_m3: m.density_kg_m3,
                rayleigh_alpha_per_s: m.rayleigh_alpha_per_s,
                rayleigh_beta_s: m.rayleigh_beta_s,
            }
        })
    }

    /// The area function, stretched to `length_mm` if given.
    pub fn area_function(&self) -> Result<AreaFunction> {
        let t = &self.geometry.tract;
        let a = if crate::area_function::SHIPPED.contains(&t.area_function.as_str()) {
            AreaFunction::shipped(&t.area_function)?
        } else {
            let p = Path::new(&t.area_function);
            // A bare word (no directory, no extension) that names no file is meant as a
            // shipped table's name: say which names exist rather than "no such file".
            let bare = p.components().count() == 1 && p.extension().is_none();
            let full = if p.is_absolute() || self.base_dir.is_empty() {
                p.to_path_buf()
            } else {
                Path::new(&self.base_dir).join(p)
            };
            if bare && !full.exists() {
                return Err(PhonationError::field(
                    "geometry.tract.area_function",
                    "not a shipped area function (and no file of that name)",
                    format!("'{}'", t.area_function),
                    format!(
                        "one of {}, or a path to a file of 'length_cm area_cm2' lines",
                        crate::area_function::SHIPPED.join(", ")
                    ),
                ));
            }
            AreaFunction::from_file(&full.to_string_lossy()).map_err(|e| match e {
                PhonationError::Io { message, .. } => PhonationError::field(
                    "geometry.tract.area_function",
                    format!("cannot read the table ({message})"),
                    format!("'{}'", t.area_function),
                    format!(
                        "{} or a readable file of 'length_cm area_cm2' lines",
                        crate::area_function::SHIPPED.join(", ")
                    ),
                ),
                other => other,
            })?
        };
        Ok(match t.length_mm {
            Some(l) => a.scaled_to(l * 1e-3),
            None => a,
        })
    }

    /// The air-mesh parameters in SI.
    pub fn airway_params(&self) -> Result<AirwayParams> {
        let a = self.area_function()?;
        let t = &self.geometry.tract;
        let w_max = t
            .max_width_mm
            .map(|w| w * 1e-3)
            .unwrap_or_else(|| a.default_max_width());
        let w = a.widths(w_max, t.width_exponent);
        let g = &self.geometry.airway;
        Ok(AirwayParams {
            trachea_length_m: g.trachea_length_mm * 1e-3,
            tract: WidthProfile::from_sections(&a.lengths_m, &w),
            junction_flat_length_m: g.junction_flat_mm * 1e-3,
            junction_transition_length_m: g.junction_transition_mm * 1e-3,
            glottis_cells: g.glottis_cells as usize,
            end_cell_size_m: g.end_cell_size_mm * 1e-3,
            smoothing_sweeps: 200,
            column_doublings: g.column_doublings as usize,
            target_cells: g.air_cells as usize,
        })
    }

    /// Path of a Gmsh file named in the case, resolved against the case's directory.
    pub fn resolve(&self, path: &str) -> String {
        let p = Path::new(path);
        if p.is_absolute() || self.base_dir.is_empty() {
            path.to_string()
        } else {
            Path::new(&self.base_dir)
                .join(p)
                .to_string_lossy()
                .to_string()
        }
    }

    /// The case as TOML (what a run embeds in its results).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| PhonationError::Geometry(e.to_string()))
    }

    /// Every field of the case as `(dotted key, value as TOML)`, sorted by key
    /// (e.g. `("boundary.lung_pressure_pa", "270.0")`); absent optional fields are
    /// left out. Numbers are written so that they read back to the same value, so two
    /// cases have the same fields exactly when they are equal (the directory of the
    /// file aside): what a checkpoint compares to name the fields that differ.
    pub fn flat_fields(&self) -> Result<Vec<(String, String)>> {
        fn walk(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
            match v {
                toml::Value::Table(t) => {
                    for (k, v) in t {
                        let key = if prefix.is_empty() {
                            k.clone()
                        } else {
                            format!("{prefix}.{k}")
                        };
                        walk(&key, v, out);
                    }
                }
                other => out.push((prefix.to_string(), other.to_string())),
            }
        }
        let v = toml::Value::try_from(self).map_err(|e| PhonationError::Geometry(e.to_string()))?;
        let mut out = Vec::new();
        walk("", &v, &mut out);
        out.sort();
        Ok(out)
    }
}
