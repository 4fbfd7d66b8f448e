//! Formants of the 2D tract (Helmholtz, closed glottis, p = 0 at the lips) against
//! the paper, the Czech [i:] ranges and an independent 1D chain-matrix computation.

// Indexed loops over modes read like the mathematics here.
#![allow(clippy::needless_range_loop)]

use voxrs_phonation::airway_mesh::{airway_mesh, tract_channel_mesh, AirwayParams};
use voxrs_phonation::area_function::{AreaFunction, WidthProfile};
use voxrs_phonation::fold_mesh::{fold_mesh, FoldCounts, LayerThickness};
use voxrs_phonation::m5::{M5Outline, M5Params};
use voxrs_phonation::modal::tract_formants;
use voxrs_phonation::tube1d::resonances;

fn profile(name: &str, length: Option<f64>, gamma: f64) -> WidthProfile {
    let mut a = AreaFunction::shipped(name).unwrap();
    if let Some(l) = length {
        a = a.scaled_to(l);
    }
    let w = a.widths(a.default_max_width(), gamma);
    WidthProfile::from_sections(&a.lengths_m, &w)
}

fn full_model(tract: WidthProfile, flat: f64, transition: f64) -> AirwayParams {
    AirwayParams {
        trachea_length_m: 74e-3,
        tract,
        junction_flat_length_m: flat,
        junction_transition_length_m: transition,
        glottis_cells: 12,
        end_cell_size_m: 5e-3,
        smoothing_sweeps: 200,
        column_doublings: 0,
        target_cells: 11_000,
    }
}

fn fold() -> voxrs_phonation::fold_mesh::FoldMesh {
    let outline = M5Outline::new(M5Params::default()).unwrap();
    fold_mesh(
        &outline,
        &LayerThickness::default(),
        FoldCounts::at_density(1.0),
        "left_",
    )
    .unwrap()
}

/// 1D resonances of a width function on [0, L] sampled in fine sections.
fn one_d(width: impl Fn(f64) -> f64, length: f64, c: f64) -> Vec<f64> {
    let n = 4000;
    let dl = length / n as f64;
    let w: Vec<f64> = (0..n).map(|i| width((i as f64 + 0.5) * dl)).collect();
    resonances(&vec![dl; n], &w, c, 4000.0)
}

#[test]
fn chain_matrix_reproduces_the_published_1d_resonances() {
    // docs/references.md R3 (Story 2008 tables, lossless, c = 350 m/s, native length).
    let cases = [
        ("story2008_i", [266.0, 2152.0, 3057.0]),
        ("story2008_a", [686.0, 1058.0, 3068.0]),
        ("story2008_u", [254.0, 725.0, 2303.0]),
    ];
    for (name, want) in cases {
        let a = AreaFunction::shipped(name).unwrap();
        let f = resonances(&a.lengths_m, &a.areas_m2, 350.0, 3500.0);
        println!("{name}: stepped 1D {:.1} {:.1} {:.1} Hz", f[0], f[1], f[2]);
        for k in 0..3 {
            assert!(
                (f[k] - want[k]).abs() / want[k] < 0.005,
                "{name} R{}: {}",
                k + 1,
                f[k]
            );
        }
    }
}

#[test]
fn gamma_one_tracts_match_their_1d_resonances() {
    let c = 350.0;
    for name in ["story2008_i", "story2008_a", "story2008_u"] {
        let p = profile(name, None, 1.0);
        let mesh = tract_channel_mesh(&p, 8, 1e-3).unwrap();
        let f2d = voxrs_flow::acoustic::helmholtz_modes(&mesh, c, &["outlet"], 3)
            .unwrap()
            .frequencies_hz;
        let f1d = one_d(|y| p.width(y), p.length(), c);
        println!(
            "{name} gamma 1: 2D {:.1} {:.1} {:.1} Hz, 1D (smooth walls) {:.1} {:.1} {:.1} Hz",
            f2d[0], f2d[1], f2d[2], f1d[0], f1d[1], f1d[2]
        );
        for k in 0..2 {
            assert!((f2d[k] - f1d[k]).abs() / f1d[k] < 0.02, "{name} F{}", k + 1);
        }
    }
}

#[test]
fn uniform_duct_from_the_tract_generator_is_a_quarter_wave_resonator() {
    let f = fold();
    let width = -2.0 * f.outline.x_lateral;
    let (length, c) = (175.61e-3, 353.0);
    let area = AreaFunction::uniform(length, 1e-4, 44);
    let w = area.widths(width, 1.0);
    let params = full_model(WidthProfile::from_sections(&area.lengths_m, &w), 0.0, 0.0);
    let air = airway_mesh(&f, &params).unwrap();
    let fr = tract_formants(&air, c, 3).unwrap();
    for (n, fi) in fr.iter().enumerate() {
        let exact = (2 * n + 1) as f64 * c / (4.0 * length);
        println!(
            "uniform duct mode {}: {fi:.2} Hz, exact {exact:.2} Hz",
            n + 1
        );
        assert!((fi - exact).abs() / exact < 0.005);
    }
}

#[test]
fn shipped_i_tract_gives_the_papers_formants() {
    // The shipped case: gamma 0.764, w_max 22.09 mm, 175.61 mm, junction 0 + 2 mm.
    let air = airway_mesh(
        &fold(),
        &full_model(profile("story2008_i", Some(175.61e-3), 0.764), 0.0, 2e-3),
    )
    .unwrap();
    let f = tract_formants(&air, 353.0, 3).unwrap();
    println!(
        "[i:] gamma 0.764 full model: F1 {:.1} F2 {:.1} F3 {:.1} Hz ({} air cells)",
        f[0],
        f[1],
        f[2],
        air.mesh.n_cells()
    );
    assert!((f[0] - 318.0).abs() / 318.0 < 0.03, "F1 {}", f[0]);
    assert!((f[1] - 1957.0).abs() / 1957.0 < 0.03, "F2 {}", f[1]);
}

#[test]
fn gamma_one_i_lies_in_the_czech_ranges_and_matches_1d() {
    let params = full_model(profile("story2008_i", Some(175.61e-3), 1.0), 0.0, 2e-3);
    let f = fold();
    let width = -2.0 * f.outline.x_lateral;
    let air = airway_mesh(&f, &params).unwrap();
    let f2d = tract_formants(&air, 353.0, 3).unwrap();
    let f1d = one_d(
        |y| 2.0 * params.half_width_above(y, width),
        params.tract.length(),
        353.0,
    );
    println!(
        "[i:] gamma 1 full model: 2D {:.1} {:.1} Hz, 1D of the same walls {:.1} {:.1} Hz",
        f2d[0], f2d[1], f1d[0], f1d[1]
    );
    assert!((215.0..=348.0).contains(&f2d[0]), "F1 {}", f2d[0]);
    assert!((1952.0..=2558.0).contains(&f2d[1]), "F2 {}", f2d[1]);
    for k in 0..2 {
        assert!((f2d[k] - f1d[k]).abs() / f1d[k] < 0.02, "F{}", k + 1);
    }
}

#[test]
#[ignore] // exploration of the junction's effect on the formants (prints a table)
fn scan_junction() {
    for gamma in [0.764, 1.0] {
        for (flat, tr) in [(0.0, 2e-3), (0.0, 2.5e-3)] {
            let air = airway_mesh(
                &fold(),
                &full_model(profile("story2008_i", Some(175.61e-3), gamma), flat, tr),
            )
            .unwrap();
            let f = tract_formants(&air, 353.0, 2).unwrap();
            println!(
                "gamma {gamma} flat {:.1} transition {:.1} mm: F1 {:.1} F2 {:.1}",
                flat * 1e3,
                tr * 1e3,
                f[0],
                f[1]
            );
        }
    }
}
