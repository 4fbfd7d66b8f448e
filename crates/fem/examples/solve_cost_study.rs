//! Study: what one back-substitution with `f32` LU factors costs on the 33 813-unknown
//! flow-like benchmark system, and what it is bound by. Prints the numeric
//! factorization time, then the best of 15 solves with 1, 2 and 4 right-hand sides
//! (sequential and with 2 threads), two independent 1-rhs solves run at once on two
//! threads, and the serial product `A x`.
//!
//! `cargo run --release -p voxrs-fem --example solve_cost_study`; `SIMPLICIAL=1`
//! forces faer's simplicial factorization, `RELAX="4:1.0,16:0.8,48:0.1,1000000000:0.05"`
//! sets the supernode amalgamation thresholds (faer's default shown). Measured
//! figures and what they mean: `docs/flow.md` (benchmark section).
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
    let symbolic = factorize_symbolic_lu(sym, params).unwrap();
    let vals: Vec<f32> = a.values.iter().map(|&v| v as f32).collect();
    let mut fm =
        MemBuffer::new(symbolic.factorize_numeric_lu_scratch::<f32>(par, Default::default()));
    let mut num = NumericLu::<usize, f32>::new();
    let mat = SparseColMatRef::new(sym, &vals);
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
    println!("numeric f32 LU: {:.3} s", t.elapsed().as_secs_f64());
    let lu = LuRef::new_unchecked(&symbolic, &num);
    for k in [1usize, 2, 4] {
        for (name, sp) in [("seq", Par::Seq), ("2 threads", par)] {
            let mut sm = MemBuffer::new(symbolic.solve_in_place_scratch::<f32>(k, sp));
            let mut best = f64::INFINITY;
            for _ in 0..15 {
                let mut x: Vec<f32> = (0..k).flat_map(|_| b.iter().map(|&v| v as f32)).collect();
                let t = Instant::now();
                lu.solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut x, n, k),
                    sp,
                    MemStack::new(&mut sm),
                );
                best = best.min(t.elapsed().as_secs_f64());
            }
            println!(
                "solve, {k} rhs, {name}: {:.2} ms ({:.2} ms per rhs)",
                1e3 * best,
                1e3 * best / k as f64
            );
        }
    }
    let mut sm1 = MemBuffer::new(symbolic.solve_in_place_scratch::<f32>(1, Par::Seq));
    let mut sm2 = MemBuffer::new(symbolic.solve_in_place_scratch::<f32>(1, Par::Seq));
    let mut best = f64::INFINITY;
    for _ in 0..15 {
        let mut x1: Vec<f32> = b.iter().map(|&v| v as f32).collect();
        let mut x2 = x1.clone();
        let t = Instant::now();
        rayon::join(
            || {
                let b = MatMut::from_column_major_slice_mut(&mut x1, n, 1);
                lu.solve_in_place_with_conj(Conj::No, b, Par::Seq, MemStack::new(&mut sm1))
            },
            || {
                let b = MatMut::from_column_major_slice_mut(&mut x2, n, 1);
                lu.solve_in_place_with_conj(Conj::No, b, Par::Seq, MemStack::new(&mut sm2))
            },
        );
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "two 1-rhs solves at once on two threads: {:.2} ms",
        1e3 * best
    );
    let mut y = vec![0.0; n];
    let mut best_mv = f64::INFINITY;
    for _ in 0..20 {
        let t = Instant::now();
        voxrs_fem::sparse::mul_vec(&p, &a.values, &b, &mut y);
        best_mv = best_mv.min(t.elapsed().as_secs_f64());
    }
    println!("A x (serial, {} entries): {:.2} ms", p.nnz(), 1e3 * best_mv);
}
