//! Where the structural step's time goes on the pre-adducted [i:] folds:
//! `cargo run --release -p voxrs-coupling --example solid_cost`
use std::time::Instant;
use voxrs_fem::solid::SolidContribution;
use voxrs_fem::SparseLu;
use voxrs_phonation::case::Case;
use voxrs_phonation::preadduction::preadduction;

fn main() {
    let case = Case::load("cases/vowel_i.toml").unwrap();
    let mut pre = preadduction(&case, 4).unwrap();
    let u = pre.displacement_m.clone();
    let n = u.len();
    let reps = 10;
    let model = &mut pre.model;
    let t = Instant::now();
    let mut fint = vec![0.0; n];
    for _ in 0..reps {
        model.internal_force(&u, Some(&mut fint), None).unwrap();
    }
    println!(
        "internal force only: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let mut jac = vec![0.0; model.pattern().nnz()];
    let t = Instant::now();
    for _ in 0..reps {
        jac.iter_mut().for_each(|v| *v = 0.0);
        model
            .internal_force(&u, Some(&mut fint), Some(&mut jac))
            .unwrap();
    }
    println!(
        "internal force + tangent: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let t = Instant::now();
    let mut fc = vec![0.0; n];
    for _ in 0..reps {
        pre.pair
            .add_force(model, &u, &mut fc, Some(&mut jac))
            .unwrap();
    }
    println!(
        "contact force + tangent: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let mut vals = jac.clone();
    model.apply_constraints(Some(&mut vals), None);
    let mut lu = SparseLu::new(model.pattern().clone()).unwrap();
    let t = Instant::now();
    for _ in 0..reps {
        lu.factorize(&vals).unwrap();
    }
    println!(
        "LU factorization ({} dofs, nnz {}): {:.1} ms",
        n,
        model.pattern().nnz(),
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let mut lu32 =
        SparseLu::with_precision(model.pattern().clone(), voxrs_fem::FactorPrecision::Single)
            .unwrap();
    let t = Instant::now();
    for _ in 0..reps {
        lu32.factorize(&vals).unwrap();
    }
    println!(
        "LU factorization in single precision: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let mut r = fint.clone();
    let t = Instant::now();
    for _ in 0..reps {
        r.copy_from_slice(&fint);
        lu.solve_in_place(&mut r).unwrap();
    }
    println!(
        "LU solve: {:.2} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
}
