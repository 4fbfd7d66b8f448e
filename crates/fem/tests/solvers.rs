//! Sparse LU and Cholesky against dense solves (nalgebra) on random well-conditioned
//! systems, against a known solution, and with the symbolic analysis reused for new
//! values on the same pattern.

use nalgebra::{DMatrix, DVector};
use std::sync::Arc;
use voxrs_fem::krylov::{Gmres, GmresOptions};
use voxrs_fem::sparse::{mul_vec, SparsityPattern};
use voxrs_fem::{FactorPrecision, SparseCholesky, SparseLu};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A random sparse pattern (banded plus random couplings) of size n.
fn random_pattern(n: usize, rng: &mut Lcg) -> Arc<SparsityPattern> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        let mut g = vec![i, (i + 1) % n];
        let j = ((rng.next() + 1.0) * 0.5 * n as f64) as usize % n;
        if j != i && j != (i + 1) % n {
            g.push(j);
        }
        groups.push(g);
    }
    Arc::new(SparsityPattern::from_element_dofs(n, groups.iter().map(|g| g.as_slice())).unwrap())
}

/// Nonsymmetric, diagonally dominant values on the pattern.
fn random_values(p: &SparsityPattern, rng: &mut Lcg, symmetric_pd: bool) -> Vec<f64> {
    let n = p.n();
    let mut v = vec![0.0; p.nnz()];
    let tp = p.transpose_positions();
    for j in 0..n {
        for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
            let i = p.row_idx()[k];
            if symmetric_pd && i > j {
                continue;
            }
            let x = rng.next();
            v[k] = x;
            if symmetric_pd {
                if let Some(t) = tp[k] {
                    v[t] = x;
                }
            }
        }
    }
    // dominance
    for j in 0..n {
        let d = p.find(j, j).unwrap();
        let s: f64 = (p.col_ptr()[j]..p.col_ptr()[j + 1])
            .map(|k| v[k].abs())
            .sum();
        v[d] = s + 1.0 + rng.next().abs();
        if symmetric_pd {
            // row sums equal column sums for a symmetric matrix: strictly dominant
        }
    }
    v
}

fn dense(p: &SparsityPattern, v: &[f64]) -> DMatrix<f64> {
    let n = p.n();
    let mut m = DMatrix::zeros(n, n);
    for j in 0..n {
        for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
            m[(p.row_idx()[k], j)] = v[k];
        }
    }
    m
}

/// Dense LU solution of `A x = b` (or `A^T x = b`) with nalgebra.
fn dense_solve(p: &SparsityPattern, v: &[f64], b: &[f64], transpose: bool) -> Vec<f64> {
    let a = dense(p, v);
    let a = if transpose { a.transpose() } else { a };
    a.lu()
        .solve(&DVector::from_vec(b.to_vec()))
        .unwrap()
        .as_slice()
        .to_vec()
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    num / den
}

/// Single-precision factors: the solve is accurate to the f32 rounding (a few 1e-7 on
/// these well-conditioned systems), also transposed; as the preconditioner of GMRES
/// the f64 solution is recovered to 1e-13 in a few iterations.
#[test]
fn single_precision_lu_solves_to_f32_accuracy_and_preconditions_gmres_to_f64() {
    let mut rng = Lcg(23);
    for &n in &[40usize, 300] {
        let p = random_pattern(n, &mut rng);
        let v = random_values(&p, &mut rng, false);
        let b: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let xd = dense_solve(&p, &v, &b, false);
        let mut lu = SparseLu::with_precision(p.clone(), FactorPrecision::Single).unwrap();
        assert_eq!(lu.precision(), FactorPrecision::Single);
        lu.factorize(&v).unwrap();
        let mut x = b.clone();
        lu.solve_in_place(&mut x).unwrap();
        let e = rel_err(&x, &xd);
        println!("n = {n}: single-precision LU vs dense rel. error {e:.2e}");
        assert!(e < 1e-5 && e > 1e-12, "n={n}: rel. error {e:e}");
        let mut xt = b.clone();
        lu.solve_transpose_in_place(&mut xt).unwrap();
        assert!(rel_err(&xt, &dense_solve(&p, &v, &b, true)) < 1e-5);
        let mut g = Gmres::new(
            n,
            GmresOptions {
                restart: 20,
                max_iterations: 20,
                rtol: 1e-14,
                atol: 0.0,
            },
        )
        .unwrap();
        let mut xg = vec![0.0; n];
        let rep = g
            .solve(
                |x, y| {
                    mul_vec(&p, &v, x, y);
                    Ok(())
                },
                |r| lu.solve_in_place(r),
                &b,
                &mut xg,
            )
            .unwrap();
        let eg = rel_err(&xg, &xd);
        println!(
            "  GMRES with the f32 factors: {} iterations, error {eg:.2e}",
            rep.iterations
        );
        assert!(
            eg < 1e-12 && rep.iterations <= 4,
            "{} iterations, {eg:e}",
            rep.iterations
        );
    }
    // An entry beyond the f32 range is an error naming it, not an infinite factor.
    let p = random_pattern(10, &mut rng);
    let mut v = random_values(&p, &mut rng, false);
    v[3] = 1e300;
    let mut lu = SparseLu::with_precision(p, FactorPrecision::Single).unwrap();
    let err = lu.factorize(&v).unwrap_err().to_string();
    assert!(
        err.contains("entry 3") && err.contains("single-precision"),
        "{err}"
    );
}

#[test]
fn lu_matches_dense_solve_on_random_systems() {
    let mut rng = Lcg(11);
    for &n in &[5usize, 40, 300] {
        let p = random_pattern(n, &mut rng);
        let v = random_values(&p, &mut rng, false);
        let b: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let xd = dense_solve(&p, &v, &b, false);
        let mut x = b.clone();
        let mut lu = SparseLu::new(p.clone()).unwrap();
        lu.factorize(&v).unwrap();
        lu.solve_in_place(&mut x).unwrap();
        let e = rel_err(&x, &xd);
        assert!(e < 1e-12, "n={n}: LU vs dense rel. error {e:e}");
        // transpose solve
        let mut xt = b.clone();
        lu.solve_transpose_in_place(&mut xt).unwrap();
        assert!(rel_err(&xt, &dense_solve(&p, &v, &b, true)) < 1e-12);
    }
}

#[test]
fn cholesky_matches_dense_solve_and_known_solution() {
    let mut rng = Lcg(5);
    for &n in &[6usize, 50, 400] {
        let p = random_pattern(n, &mut rng);
        let v = random_values(&p, &mut rng, true);
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin() + 2.0).collect();
        let mut b = vec![0.0; n];
        mul_vec(&p, &v, &x_true, &mut b);
        let mut ch = SparseCholesky::new(p.clone()).unwrap();
        ch.factorize(&v).unwrap();
        let mut x = b.clone();
        ch.solve_in_place(&mut x).unwrap();
        assert!(
            rel_err(&x, &x_true) < 1e-12,
            "n={n}: Cholesky vs known solution"
        );
        let xd = dense(&p, &v)
            .cholesky()
            .unwrap()
            .solve(&DVector::from_vec(b));
        assert!(rel_err(&x, xd.as_slice()) < 1e-12);
    }
}

#[test]
fn symbolic_factorization_is_reused_for_new_values() {
    let mut rng = Lcg(99);
    let n = 500;
    let p = random_pattern(n, &mut rng);
    let mut lu = SparseLu::new(p.clone()).unwrap();
    let mut ch = SparseCholesky::new(p.clone()).unwrap();
    for round in 0..4 {
        let v = random_values(&p, &mut rng, round % 2 == 1);
        let x_true: Vec<f64> = (0..n).map(|i| ((i + round) as f64).cos()).collect();
        let mut b = vec![0.0; n];
        mul_vec(&p, &v, &x_true, &mut b);
        lu.factorize(&v).unwrap();
        let mut x = b.clone();
        lu.solve_in_place(&mut x).unwrap();
        assert!(rel_err(&x, &x_true) < 1e-12, "LU round {round}");
        if round % 2 == 1 {
            ch.factorize(&v).unwrap();
            let mut x = b.clone();
            ch.solve_in_place(&mut x).unwrap();
            assert!(rel_err(&x, &x_true) < 1e-12, "Cholesky round {round}");
        }
    }
}

#[test]
fn singular_and_indefinite_matrices_are_errors_not_panics() {
    let p = Arc::new(SparsityPattern::from_element_dofs(3, [&[0usize, 1, 2][..]]).unwrap());
    // rank-1 matrix: all ones
    let v = vec![1.0; p.nnz()];
    let mut lu = SparseLu::new(p.clone()).unwrap();
    let r = lu.factorize(&v).and_then(|_| {
        let mut b = vec![1.0, 2.0, 3.0];
        lu.solve_in_place(&mut b)
    });
    assert!(r.is_err(), "a singular matrix must be reported");
    let mut ch = SparseCholesky::new(p.clone()).unwrap();
    let mut ind = vec![0.0; p.nnz()];
    for (k, d) in [(0usize, 1.0), (1, -2.0), (2, 1.0)] {
        ind[p.find(k, k).unwrap()] = d;
    }
    let e = ch.factorize(&ind).unwrap_err().to_string();
    assert!(e.contains("positive definite"), "{e}");
    let mut bad = vec![1.0; p.nnz()];
    bad[2] = f64::NAN;
    assert!(lu
        .factorize(&bad)
        .unwrap_err()
        .to_string()
        .contains("not finite"));
    assert!(lu.factorize(&[1.0]).is_err(), "wrong value count");
}
