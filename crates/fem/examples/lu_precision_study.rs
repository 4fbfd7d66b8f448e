//! Study: numeric LU and triangular solves on the 33 813-unknown flow-like benchmark
//! system, in f64 and f32, and what a back-substitution is bound by. For each
//! precision: the numeric factorization (best of 3), the solve with 1, 2 and 4
//! right-hand sides, sequential and with 2 threads (best of 15; relative residual of
//! the 1-rhs solution), and two independent 1-rhs solves run at once on two threads;
//! then the serial product `A x`.
//!
//! `cargo run --release -p voxrs-fem --example lu_precision_study`; `SIMPLICIAL=1`
//! forces faer's simplicial factorization, `RELAX="4:1.0,16:0.8,48:0.1,1000000000:0.05"`
//! sets the supernode amalgamation thresholds (faer's default shown). Measured
//! figures: `docs/fem-core.md` and `docs/flow.md` (benchmark section).
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu};
use faer::sparse::linalg::{SupernodalThreshold, SymbolicSupernodalParams};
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
    let relax: Option<&'static [(usize, f64)]> = std::env::var("RELAX").ok().map(|r| {
        let v: Vec<(usize, f64)> = r
            .split(',')
            .map(|t| {
                let (k, z) = t.split_once(':').expect("RELAX entries are n:z");
                (k.parse().expect("n"), z.parse().expect("z"))
            })
            .collect();
        &*Box::leak(v.into_boxed_slice())
    });
    let mut params = LuSymbolicParams::default();
    if std::env::var("SIMPLICIAL").is_ok() {
        params.supernodal_flop_ratio_threshold = SupernodalThreshold::FORCE_SIMPLICIAL;
    }
    if relax.is_some() {
        params.supernodal_params = SymbolicSupernodalParams { relax };
    }
    let t = Instant::now();
    let symbolic = factorize_symbolic_lu(sym, params).unwrap();
    println!("symbolic {:.3} s", t.elapsed().as_secs_f64());
    macro_rules! run {
        ($T:ty, $name:expr) => {{
            let vals: Vec<$T> = a.values.iter().map(|&v| v as $T).collect();
            let mut fm = MemBuffer::new(
                symbolic.factorize_numeric_lu_scratch::<$T>(par, Default::default()),
            );
            let mut num = NumericLu::<usize, $T>::new();
            let mat = SparseColMatRef::new(sym, &vals);
            let f = voxrs_fem::bench::best_of(3, || {
                symbolic
                    .factorize_numeric_lu(
                        &mut num,
                        mat,
                        par,
                        MemStack::new(&mut fm),
                        Default::default(),
                    )
                    .unwrap();
            });
            println!("{}: numeric factorization {:.3} s", $name, f);
            let lu = LuRef::new_unchecked(&symbolic, &num);
            let rhs =
                |k: usize| -> Vec<$T> { (0..k).flat_map(|_| b.iter().map(|&v| v as $T)).collect() };
            for k in [1usize, 2, 4] {
                for (label, sp) in [("seq", Par::Seq), ("2 threads", par)] {
                    let mut sm = MemBuffer::new(symbolic.solve_in_place_scratch::<$T>(k, sp));
                    let mut x = rhs(k);
                    let s = voxrs_fem::bench::best_of(15, || {
                        x = rhs(k);
                        let m = MatMut::from_column_major_slice_mut(&mut x, n, k);
                        lu.solve_in_place_with_conj(Conj::No, m, sp, MemStack::new(&mut sm));
                    });
                    let mut extra = String::new();
                    if k == 1 {
                        let xf: Vec<f64> = x.iter().map(|&v| v as f64).collect();
                        let r = a.relative_residual(&xf, &b);
                        extra = format!(", relative residual {r:.2e}");
                    }
                    println!(
                        "{}: solve, {k} rhs, {label}: {:.2} ms ({:.2} ms per rhs){extra}",
                        $name,
                        1e3 * s,
                        1e3 * s / k as f64
                    );
                }
            }
            let mut sm1 = MemBuffer::new(symbolic.solve_in_place_scratch::<$T>(1, Par::Seq));
            let mut sm2 = MemBuffer::new(symbolic.solve_in_place_scratch::<$T>(1, Par::Seq));
            let (mut x1, mut x2) = (rhs(1), rhs(1));
            let s = voxrs_fem::bench::best_of(15, || {
                x1 = rhs(1);
                x2 = rhs(1);
                rayon::join(
                    || {
                        let m = MatMut::from_column_major_slice_mut(&mut x1, n, 1);
                        lu.solve_in_place_with_conj(Conj::No, m, Par::Seq, MemStack::new(&mut sm1))
                    },
                    || {
                        let m = MatMut::from_column_major_slice_mut(&mut x2, n, 1);
                        lu.solve_in_place_with_conj(Conj::No, m, Par::Seq, MemStack::new(&mut sm2))
                    },
                );
            });
            println!(
                "{}: two 1-rhs solves at once on two threads: {:.2} ms",
                $name,
                1e3 * s
            );
        }};
    }
    run!(f64, "f64");
    run!(f32, "f32");
    let mut y = vec![0.0; n];
    let s = voxrs_fem::bench::best_of(20, || voxrs_fem::sparse::mul_vec(&p, &a.values, &b, &mut y));
    println!("A x (serial, {} entries): {:.2} ms", p.nnz(), 1e3 * s);
}
