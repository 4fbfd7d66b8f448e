//! Study: the two-subdomain LU (`voxrs_fem::split_lu::SplitLu`) against one
//! factorization (`SparseLu`) on the 33 813-unknown flow-like benchmark system
//! (220 x 50 quads, 3 unknowns per node), cut at the middle of the channel: numeric
//! factorization times (best of 3) and back-substitution times (medians of 31, the two
//! alternating) and the relative
//! residual of each solution, in double and single precision.
//!
//! `cargo run --release -p voxrs-fem --example split_lu_study`
use std::time::Instant;
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::split_lu::SplitLu;
use voxrs_fem::{CellKind, FactorPrecision, SparseLu};

fn main() {
    let (_, a, b) = voxrs_fem::bench::fluid_like_system(220, 50, 1).unwrap();
    // The same mesh as the benchmark system: the key of each unknown is the x of its node.
    let mesh = structured_rectangle(220, 50, [0.0, 0.0], [0.2, 0.018], CellKind::Quad4).unwrap();
    let key: Vec<f64> = (0..a.n()).map(|d| mesh.nodes()[d / 3][0]).collect();
    let residual = |x: &[f64]| a.relative_residual(x, &b);
    for precision in [FactorPrecision::Double, FactorPrecision::Single] {
        let mut whole = SparseLu::with_precision(a.pattern.clone(), precision).unwrap();
        let f_whole = voxrs_fem::bench::best_of(3, || whole.factorize(&a.values).unwrap());
        let t = Instant::now();
        let mut split = SplitLu::new(a.pattern.clone(), &key, precision).unwrap();
        let setup = t.elapsed().as_secs_f64();
        let f_split = voxrs_fem::bench::best_of(3, || split.factorize(&a.values).unwrap());
        // Solves alternate between the two (the host's speed drifts): medians of 31.
        let (mut x, mut y) = (b.clone(), b.clone());
        let (mut tw, mut ts) = (Vec::new(), Vec::new());
        for _ in 0..31 {
            x.copy_from_slice(&b);
            let t = Instant::now();
            whole.solve_in_place(&mut x).unwrap();
            tw.push(t.elapsed().as_secs_f64());
            y.copy_from_slice(&b);
            let t = Instant::now();
            split.solve_in_place(&mut y).unwrap();
            ts.push(t.elapsed().as_secs_f64());
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (s_whole, s_split) = (median(&mut tw), median(&mut ts));
        let (r_whole, r_split) = (residual(&x), residual(&y));
        println!(
            "{precision:?}: one LU: factor {:.3} s, solve {:.2} ms, residual {:.1e} | split {:?} \
             (setup {:.3} s): factor {:.3} s, solve {:.2} ms, residual {:.1e}",
            f_whole,
            1e3 * s_whole,
            r_whole,
            split.sizes(),
            setup,
            f_split,
            1e3 * s_split,
            r_split
        );
    }
}
