//! Natural frequencies of the paper's fold: close to 70.65 / 142.54 Hz and
//! independent of the mesh.

// Indexed loops over modes read like the mathematics here.
#![allow(clippy::needless_range_loop)]

use voxrs_phonation::fold_mesh::{fold_mesh, FoldCounts, LayerThickness};
use voxrs_phonation::m5::{M5Outline, M5Params};
use voxrs_phonation::modal::{fold_frequencies, PAPER_MATERIALS};

fn freqs(density: f64) -> Vec<f64> {
    let outline = M5Outline::new(M5Params::default()).unwrap();
    let fold = fold_mesh(
        &outline,
        &LayerThickness::default(),
        FoldCounts::at_density(density),
        "",
    )
    .unwrap();
    let f = fold_frequencies(&fold, &PAPER_MATERIALS, 2).unwrap();
    println!(
        "density {density}: {} cells, f1 {:.2} Hz, f2 {:.2} Hz",
        fold.mesh.n_cells(),
        f[0],
        f[1]
    );
    f
}

#[test]
fn shipped_fold_frequencies_match_the_paper() {
    let f = freqs(1.0);
    assert!((f[0] - 70.65).abs() / 70.65 < 0.03, "f1 {}", f[0]);
    assert!((f[1] - 142.54).abs() / 142.54 < 0.05, "f2 {}", f[1]);
}

/// Two refinements of the default mesh (density 1 -> 2 -> 4, cells x4 each time).
#[test]
fn fold_frequencies_are_mesh_independent() {
    let f: Vec<Vec<f64>> = [1.0, 2.0, 4.0].iter().map(|&d| freqs(d)).collect();
    for k in 0..2 {
        for r in 0..2 {
            let d = (f[r + 1][k] - f[r][k]).abs() / f[r + 1][k];
            println!(
                "mode {}: change {:.3}% at refinement {}",
                k + 1,
                100.0 * d,
                r + 1
            );
            assert!(d < 0.01, "mode {} changes by {d}", k + 1);
        }
        // Against the finest mesh too.
        assert!((f[0][k] - f[2][k]).abs() / f[2][k] < 0.01);
    }
}

/// Table 1's fold height (11.00 mm) against the M5 construction's 11.25 mm at
/// theta = 40 deg (docs/phonation-geometry.md, "Height"). The height is
/// `T + R_L cos(theta) + (D_VF - R_L (1 - sin theta)) tan(theta)`; theta = 38.986 deg
/// gives 11.00 mm at D_VF = 9 mm. This measures what that choice does to f1/f2.
#[test]
fn the_theta_that_gives_table_1_height_keeps_the_frequencies_in_band() {
    let height = |theta_deg: f64| {
        M5Outline::new(M5Params {
            inferior_angle_rad: theta_deg.to_radians(),
            ..M5Params::default()
        })
        .unwrap()
        .height()
    };
    // Bisection for the theta of an 11.00 mm fold.
    let (mut lo, mut hi) = (35.0, 40.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if height(mid) < 11.0e-3 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta = 0.5 * (lo + hi);
    let t = 3e-3;
    let r_l = 1.5e-3;
    let th = theta.to_radians();
    let formula = t + r_l * th.cos() + (9e-3 - r_l * (1.0 - th.sin())) * th.tan();
    println!(
        "theta {theta:.3} deg: height {:.4} mm (formula {:.4} mm); 40 deg: {:.4} mm",
        height(theta) * 1e3,
        formula * 1e3,
        height(40.0) * 1e3
    );
    assert!((height(40.0) - 11.2514e-3).abs() < 1e-7);
    assert!((formula - 11.0e-3).abs() < 1e-9);
    assert!((theta - 38.986).abs() < 0.01, "{theta}");
    let outline = M5Outline::new(M5Params {
        inferior_angle_rad: th,
        ..M5Params::default()
    })
    .unwrap();
    let fold = fold_mesh(
        &outline,
        &LayerThickness::default(),
        FoldCounts::at_density(1.0),
        "",
    )
    .unwrap();
    let f = fold_frequencies(&fold, &PAPER_MATERIALS, 2).unwrap();
    println!(
        "theta {theta:.3} deg: f1 {:.2} Hz ({:+.2} %), f2 {:.2} Hz ({:+.2} %)",
        f[0],
        100.0 * (f[0] / 70.65 - 1.0),
        f[1],
        100.0 * (f[1] / 142.54 - 1.0)
    );
    assert!((f[0] - 70.65).abs() / 70.65 < 0.03, "f1 {}", f[0]);
    assert!((f[1] - 142.54).abs() / 142.54 < 0.05, "f2 {}", f[1]);
}
