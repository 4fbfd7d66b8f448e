//! The default air mesh of every shipped case: 10 000-12 000 cells, 12 across the
//! glottis, and bounded cell shape (worst aspect ratio away from the glottis,
//! minimum angle everywhere).

use voxrs_phonation::airway_mesh::GLOTTIS;
use voxrs_phonation::case::Case;
use voxrs_phonation::model::PhonationModel;

/// Worst aspect ratio of the cells in the trachea and the tract away from the folds and
/// the supraglottal junction (centroid at y < -12 mm or y > 5 mm), worst overall, and
/// the minimum angle over all cells (deg), with the centroid of the sharpest cell.
fn quality(m: &voxrs_fem::mesh::Mesh) -> (f64, f64, f64, [f64; 2]) {
    let (mut ar_far, mut ar, mut amin, mut at) = (0.0f64, 0.0f64, 180.0f64, [0.0; 2]);
    for c in 0..m.n_cells() {
        let (a, b) = m.cell_quality(c);
        let conn = m.cell(c);
        let mut ctr = [0.0; 2];
        for &n in conn {
            ctr[0] += m.node(n)[0] / conn.len() as f64;
            ctr[1] += m.node(n)[1] / conn.len() as f64;
        }
        ar = ar.max(a);
        if (ctr[1] < -12e-3 || ctr[1] > 5e-3) && a > ar_far {
            ar_far = a;
            if std::env::var("VOXRS_DEBUG").is_ok() {
                println!(
                    "  aspect {a:.1} at ({:.2}, {:.2}) mm",
                    ctr[0] * 1e3,
                    ctr[1] * 1e3
                );
            }
        }
        if b < amin {
            amin = b;
            at = ctr;
        }
    }
    (ar_far, ar, amin, at)
}

#[test]
fn shipped_air_meshes_have_the_requested_size_and_shape() {
    for name in ["vowel_i", "vowel_a", "vowel_u"] {
        let path = format!("{}/../../cases/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let case = Case::load(&path).unwrap();
        let model = PhonationModel::build(&case).unwrap();
        let m = &model.air.mesh;
        let (ar_far, ar, amin, at) = quality(m);
        // Cells across the glottis at the middle of the medial wall.
        let y = -2e-3;
        let across = (0..m.n_cells())
            .filter(|&c| {
                let ys: Vec<f64> = m.cell(c).iter().map(|&n| m.node(n)[1]).collect();
                m.region(c) == GLOTTIS
                    && ys.iter().cloned().fold(f64::MAX, f64::min) < y
                    && ys.iter().cloned().fold(f64::MIN, f64::max) > y
            })
            .count();
        // Row lengths at both ends: the wall edges at the trachea inlet and the lips.
        let (mut inlet, mut lips) = ((f64::MAX, 0.0), (f64::MIN, 0.0));
        for e in m.edges_with_tag("walls").unwrap() {
            let (a, b) = (m.node(e.nodes[0]), m.node(e.nodes[1]));
            let (ym, l) = (0.5 * (a[1] + b[1]), (a[0] - b[0]).hypot(a[1] - b[1]));
            if ym < inlet.0 {
                inlet = (ym, l);
            }
            if ym > lips.0 {
                lips = (ym, l);
            }
        }
        println!(
            "{name}: rows {:.2} mm at the trachea inlet, {:.2} mm at the lips",
            inlet.1 * 1e3,
            lips.1 * 1e3
        );
        // The uniform trachea's rows grow to end_cell_size (5 mm).
        assert!((4.5e-3..=5.2e-3).contains(&inlet.1), "{name}: {}", inlet.1);
        println!(
            "{name}: {} air cells, {across} across the glottis, worst aspect ratio {ar_far:.1} \
             in trachea and tract ({ar:.1} overall), minimum angle {amin:.1} deg at \
             ({:.2}, {:.2}) mm",
            m.n_cells(),
            at[0] * 1e3,
            at[1] * 1e3
        );
        assert!(
            (10_000..=12_000).contains(&m.n_cells()),
            "{name}: {}",
            m.n_cells()
        );
        assert_eq!(across, 12, "{name}");
        if std::env::var("VOXRS_DEBUG").is_ok() {
            continue;
        }
        assert!(ar_far <= 5.0, "{name}: aspect ratio {ar_far}");
        assert!(ar <= 10.0, "{name}: aspect ratio {ar}");
        // The junction chamber (docs/phonation-geometry.md) keeps every angle above 25 deg.
        assert!(amin >= 25.0, "{name}: minimum angle {amin}");
    }
}
