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
