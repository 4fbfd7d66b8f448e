//! Study: numeric LU and triangular solves in f64 vs f32 on the flow-like benchmark system.
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};
use std::time::Instant;

fn main() {
    let (_, a, b) = voxrs_fem::bench::fluid_like_system(220, 50, 1).unwrap();
    let p = a.pattern.clone();
    let n = p.n();
    let sym =
        unsafe { SymbolicSparseColMatRef::new_unchecked(n, n, p.col_ptr(), None, p.row_idx()) };
    let par = Par::rayon(2);
    // SEQ=1: sequential triangular solves.
    let solve_par = if std::env::var("SEQ").is_ok() {
        Par::Seq
    } else {
        par
    };
    let t = Instant::now();
    let symbolic = factorize_symbolic_lu(sym, LuSymbolicParams::default()).unwrap();
    println!("symbolic {:.3}s", t.elapsed().as_secs_f64());
    macro_rules! run {
        ($T:ty, $name:expr) => {{
            let vals: Vec<$T> = a.values.iter().map(|&v| v as $T).collect();
            let mut fm = MemBuffer::new(
                symbolic.factorize_numeric_lu_scratch::<$T>(par, Default::default()),
            );
            let mut sm = MemBuffer::new(symbolic.solve_in_place_scratch::<$T>(1, par));
            let mut num = NumericLu::<usize, $T>::new();
            let mat = SparseColMatRef::new(sym, &vals);
            let mut best_f = f64::INFINITY;
            for _ in 0..3 {
                let t = Instant::now();
                symbolic
                    .factorize_numeric_lu(
                        &mut num,
                        mat,
                        par,
                        MemStack::new(&mut fm),
                        Default::default(),
                    )
                    .unwrap();
                best_f = best_f.min(t.elapsed().as_secs_f64());
            }
            let lu = LuRef::new_unchecked(&symbolic, &num);
            let mut best_s = f64::INFINITY;
            let mut x: Vec<$T> = vec![];
            for _ in 0..10 {
                x = b.iter().map(|&v| v as $T).collect();
                let t = Instant::now();
                lu.solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut x, n, 1),
                    solve_par,
                    MemStack::new(&mut sm),
                );
                best_s = best_s.min(t.elapsed().as_secs_f64());
            }
            let xf: Vec<f64> = x.iter().map(|&v| v as f64).collect();
            let mut ax = vec![0.0; n];
            voxrs_fem::sparse::mul_vec(&p, &a.values, &xf, &mut ax);
            let r: f64 = ax
                .iter()
                .zip(&b)
                .map(|(u, v)| (u - v).powi(2))
                .sum::<f64>()
                .sqrt()
                / b.iter().map(|v| v * v).sum::<f64>().sqrt();
            println!(
                "{}: factor {:.4}s solve {:.4}s rel residual {:.2e}",
                $name, best_f, best_s, r
            );
        }};
    }
    let mut y = vec![0.0; n];
    let mut best_mv = f64::INFINITY;
    for _ in 0..20 {
        let t = Instant::now();
        voxrs_fem::sparse::mul_vec(&p, &a.values, &b, &mut y);
        best_mv = best_mv.min(t.elapsed().as_secs_f64());
    }
    println!("mul_vec (nnz {}): {:.4}s", p.nnz(), best_mv);
    run!(f64, "f64");
    run!(f32, "f32");
}
