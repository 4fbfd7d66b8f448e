//! Case files: the shipped ones load and build; every malformed field is reported
//! with its dotted name, the value found and what is allowed.

// Indexed loops over modes read like the mathematics here.
#![allow(clippy::needless_range_loop)]

use voxrs_phonation::case::Case;
use voxrs_phonation::model::PhonationModel;

const CASES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases");

fn shipped(name: &str) -> String {
    std::fs::read_to_string(format!("{CASES}/{name}.toml")).unwrap()
}

/// The message of parsing `text`, which must fail.
fn error_of(text: &str) -> String {
    match Case::parse(text, "test.toml", CASES) {
        Ok(_) => panic!("case unexpectedly valid"),
        Err(e) => e.to_string(),
    }
}

fn replace(key_line: &str, new_line: &str) -> String {
    let src = shipped("vowel_i");
    let line = src
        .lines()
        .find(|l| l.starts_with(key_line))
        .unwrap_or_else(|| panic!("no line {key_line}"));
    src.replacen(line, new_line, 1)
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

#[test]
fn shipped_cases_load_and_build() {
    for name in ["vowel_i", "vowel_a", "vowel_u"] {
        let case = Case::load(&format!("{CASES}/{name}.toml")).unwrap();
        let model = PhonationModel::build(&case).unwrap();
        let (fold, tract) = model.modal(&case).unwrap();
        println!(
            "{name}: {} fold cells ({} per fold), {} air cells; fold {:.2?} Hz; tract {:.1?} Hz",
            model.folds.n_cells(),
            model.left_fold.mesh.n_cells(),
            model.air.mesh.n_cells(),
            fold,
            tract
        );
        assert!(fold.windows(2).all(|w| w[0] <= w[1]) && tract.windows(2).all(|w| w[0] <= w[1]));
        // The case round-trips through TOML.
        let again = Case::parse(&case.to_toml().unwrap(), "roundtrip", CASES).unwrap();
        assert_eq!(again.geometry, case.geometry);
    }
}

#[test]
fn missing_keys_are_named() {
    let msg = error_of(&replace("lung_pressure_pa", ""));
    assert_names(&msg, &["boundary.lung_pressure_pa", "missing"]);
    let msg = error_of(&replace("[time]", "[timing]"));
    assert_names(&msg, &["timing", "unknown"]);
}

#[test]
fn wrong_types_are_named() {
    let msg = error_of(&replace("slp_mm", "slp_mm = \"thick\""));
    assert_names(&msg, &["geometry.fold.slp_mm", "\"thick\"", "a number"]);
    let msg = error_of(&replace("glottis_cells", "glottis_cells = 12.5"));
    assert_names(&msg, &["geometry.airway.glottis_cells", "12.5", "integer"]);
    let msg = error_of(&replace("air_cells", "air_cells = \"many\""));
    assert_names(&msg, &["geometry.airway.air_cells", "\"many\"", "integer"]);
    let msg = error_of(&replace("energy_equation", "energy_equation = 1"));
    assert_names(&msg, &["flow.energy_equation", "1"]);
}

#[test]
fn unknown_keys_are_rejected_with_the_allowed_ones() {
    let msg = error_of(&replace(
        "lung_pressure_pa",
        "lung_pressure_pa = 270.0\nlung_presure = 3",
    ));
    assert_names(
        &msg,
        &["boundary.lung_presure", "unknown", "lung_pressure_pa"],
    );
    let msg = error_of(&replace(
        "youngs_modulus_pa = 2000.0",
        "youngs_modulus_pa = 2000.0\nshear_modulus_pa = 1.0",
    ));
    assert_names(
        &msg,
        &["materials.slp.shear_modulus_pa", "unknown", "poisson_ratio"],
    );
}

#[test]
fn out_of_range_values_are_named_with_the_range() {
    let cases = [
        (
            "glottal_gap_mm",
            "glottal_gap_mm = -0.2",
            "geometry.fold.glottal_gap_mm",
            "-0.2",
        ),
        (
            "ligament_mm",
            "ligament_mm = 0.0",
            "geometry.fold.ligament_mm",
            "0",
        ),
        (
            "mesh_density",
            "mesh_density = 100.0",
            "geometry.fold.mesh_density",
            "100",
        ),
        (
            "glottis_cells",
            "glottis_cells = 7",
            "geometry.airway.glottis_cells",
            "7",
        ),
        (
            "air_cells",
            "air_cells = -5",
            "geometry.airway.air_cells",
            "-5",
        ),
        (
            "air_cells",
            "air_cells = 500000",
            "geometry.airway.air_cells",
            "500000",
        ),
        (
            "width_exponent",
            "width_exponent = 0.0",
            "geometry.tract.width_exponent",
            "0",
        ),
        ("step_s", "step_s = -1e-4", "time.step_s", "-0.0001"),
        (
            "duration_s",
            "duration_s = 1e-5",
            "time.duration_s",
            "0.00001",
        ),
        (
            "sound_speed_m_s",
            "sound_speed_m_s = 0.0",
            "air.sound_speed_m_s",
            "0",
        ),
        (
            "model = \"compressible\"",
            "model = \"supersonic\"",
            "flow.model",
            "supersonic",
        ),
        (
            "model = \"svk\"",
            "model = \"rubber\"",
            "materials.model",
            "rubber",
        ),
        ("probes", "probes = [\"s\", \"x\"]", "output.probes", "'x'"),
        ("psd_window", "psd_window = 2", "output.psd_window", "2"),
    ];
    for (key, line, field, value) in cases {
        let msg = error_of(&replace(key, line));
        println!("{msg}");
        assert_names(&msg, &[field, value]);
        assert!(msg.contains("allowed"), "{msg}");
    }
    // A Poisson ratio of 0.5 in one layer.
    let src = shipped("vowel_i").replacen("poisson_ratio = 0.40", "poisson_ratio = 0.5", 1);
    assert_names(
        &error_of(&src),
        &["materials.muscle.poisson_ratio", "0.5", "0.4999"],
    );
}

#[test]
fn inconsistent_geometry_and_missing_tables_are_reported() {
    // Layers deeper than the fold allows.
    let msg = error_of(&replace("ligament_mm", "ligament_mm = 2.9"));
    assert_names(&msg, &["geometry.fold", "inconsistent"]);
    let msg = error_of(&replace("area_function", "area_function = \"story2008_o\""));
    assert_names(
        &msg,
        &["geometry.tract.area_function", "story2008_o", "story2008_i"],
    );
    let msg = error_of(&replace(
        "area_function",
        "area_function = \"no/such/table.txt\"",
    ));
    assert_names(
        &msg,
        &[
            "geometry.tract.area_function",
            "no/such/table.txt",
            "readable file",
        ],
    );
    assert!(Case::parse("not toml = = 3", "bad.toml", CASES).is_err());
}

#[test]
fn a_table_file_can_replace_the_shipped_area_function() {
    let dir = std::env::temp_dir().join("voxrs_case_test");
    std::fs::create_dir_all(&dir).unwrap();
    let table = dir.join("duct.txt");
    std::fs::write(&table, "# uniform duct\n8.0 3.0\n8.0 3.0\n").unwrap();
    let src = replace(
        "area_function",
        &format!("area_function = \"{}\"", table.display()),
    )
    .replace("length_mm = 175.61", "length_mm = 160.0");
    let case = Case::parse(&src, "test.toml", CASES).unwrap();
    let a = case.area_function().unwrap();
    assert!((a.length() - 0.16).abs() < 1e-12);
    assert!(a.areas_m2.iter().all(|v| (v - 3e-4).abs() < 1e-15));
}

/// The built-in geometry builds for parameter values around the paper's.
#[test]
fn model_builds_over_a_range_of_parameters() {
    let variations: [(&str, &str); 15] = [
        ("glottal_angle_deg", "glottal_angle_deg = -10.0"),
        ("glottal_angle_deg", "glottal_angle_deg = 10.0"),
        ("glottal_gap_mm", "glottal_gap_mm = 0.05"),
        ("glottal_gap_mm", "glottal_gap_mm = 1.0"),
        ("mesh_density", "mesh_density = 0.5"),
        ("mesh_density", "mesh_density = 2.0"),
        ("column_doublings", "column_doublings = 2"),
        ("junction_flat_mm", "junction_flat_mm = 2.0"),
        ("junction_flat_mm", "junction_flat_mm = 0.5"),
        ("junction_transition_mm", "junction_transition_mm = 6.0"),
        ("junction_transition_mm", "junction_transition_mm = 10.0"),
        ("width_exponent", "width_exponent = 1.0"),
        ("glottis_cells", "glottis_cells = 8"),
        ("ligament_mm", "ligament_mm = 0.3"),
        ("air_cells", "air_cells = 30000"),
    ];
    for (key, line) in variations {
        let case = Case::parse(&replace(key, line), "variation", CASES).unwrap();
        match PhonationModel::build(&case) {
            Ok(m) => {
                let air = &m.air.mesh;
                let amin = (0..air.n_cells())
                    .map(|c| air.cell_quality(c).1)
                    .fold(180.0f64, f64::min);
                println!(
                    "{line}: {} air cells, minimum angle {amin:.1} deg",
                    air.n_cells()
                );
                // Column doublings run 1:2 transitions through the narrow tract
                // (documented); every other variation keeps the shipped shape bound.
                if key != "column_doublings" {
                    assert!(amin >= 20.0, "{line}: minimum angle {amin}");
                }
            }
            Err(e) => panic!("{line}: {e}"),
        }
    }
}

#[test]
fn unknown_shipped_name_is_reported_as_a_name_with_the_known_ones() {
    // Not as "cannot read the table (No such file ...)", which suggests a path problem.
    let msg = error_of(&replace("area_function", "area_function = \"story2008_x\""));
    assert_names(
        &msg,
        &[
            "geometry.tract.area_function",
            "'story2008_x'",
            "not a shipped area function",
            "story2008_i, story2008_a, story2008_u",
        ],
    );
    assert!(!msg.contains("No such file"), "{msg}");
}

#[test]
fn huge_and_tiny_values_are_printed_in_exponent_form() {
    let msg = error_of(&replace("glottal_gap_mm", "glottal_gap_mm = 1e300"));
    assert_names(&msg, &["geometry.fold.glottal_gap_mm", "got 1e300;"]);
    assert!(msg.len() < 300, "{msg}");
    let msg = error_of(&replace("glottal_gap_mm", "glottal_gap_mm = -1e-30"));
    assert_names(&msg, &["got -1e-30;"]);
    assert_eq!(voxrs_phonation::case::fmt_number(0.2), "0.2");
    assert_eq!(voxrs_phonation::case::fmt_number(0.0), "0");
    assert_eq!(voxrs_phonation::case::fmt_number(1.5e20), "1.5e20");
}

#[test]
fn plane_stress_gives_the_plane_stress_lame_constant() {
    let strain = Case::parse(&shipped("vowel_i"), "a.toml", CASES).unwrap();
    let text = replace(
        "model = \"svk\"",
        "model = \"svk\"\nplane = \"plane_stress\"",
    );
    let stress = Case::parse(&text, "b.toml", CASES).unwrap();
    let lame = |e: f64, nu: f64| {
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    };
    for (a, b) in strain
        .layer_materials()
        .iter()
        .zip(stress.layer_materials().iter())
    {
        let (la, mua) = lame(a.youngs_modulus_pa, a.poisson_ratio);
        let (lb, mub) = lame(b.youngs_modulus_pa, b.poisson_ratio);
        // Same shear modulus; lambda* = 2 lambda mu / (lambda + 2 mu).
        assert!((mub - mua).abs() <= 1e-12 * mua, "{mua} {mub}");
        let want = 2.0 * la * mua / (la + 2.0 * mua);
        assert!((lb - want).abs() <= 1e-12 * want, "{lb} vs {want}");
        assert_eq!(a.density_kg_m3, b.density_kg_m3);
    }
    let bad = replace("model = \"svk\"", "model = \"svk\"\nplane = \"stress\"");
    assert_names(
        &error_of(&bad),
        &["materials.plane", "stress", "plane_stress"],
    );
}
