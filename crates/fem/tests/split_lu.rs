//! The two-subdomain LU: the same solutions as one factorization, refactorization,
//! the fallback of `AnyLu`, and its errors.
use std::sync::Arc;
use voxrs_fem::mesh::structured_rectangle;
use voxrs_fem::split_lu::{AnyLu, SplitLu, MIN_SPLIT_UNKNOWNS};
use voxrs_fem::{CellKind, CscMatrix, FactorPrecision, FemError, SparseLu, SparsityPattern};

/// The stabilized-flow-like benchmark operator on an nx x ny channel and the key
/// (x of the node) of each unknown.
fn system(nx: usize, ny: usize) -> (CscMatrix, Vec<f64>, Vec<f64>) {
    let (_, a, b) = voxrs_fem::bench::fluid_like_system(nx, ny, 1).unwrap();
    let mesh = structured_rectangle(nx, ny, [0.0, 0.0], [0.2, 0.018], CellKind::Quad4).unwrap();
    let key = (0..a.n()).map(|d| mesh.nodes()[d / 3][0]).collect();
    (a, b, key)
}

#[test]
fn split_solution_equals_the_whole_factorization() {
    let (a, b, key) = system(60, 12);
    let mut split = SplitLu::new(a.pattern.clone(), &key, FactorPrecision::Double).unwrap();
    let [n0, n1, ns] = split.sizes();
    assert_eq!(n0 + n1 + ns, a.n());
    // One column of 13 nodes (3 unknowns each) on the cut.
    assert_eq!(ns, 3 * 13, "interface {ns}");
    assert!(n0.abs_diff(n1) <= 2 * ns, "unbalanced {n0} / {n1}");
    split.factorize(&a.values).unwrap();
    let mut x = b.clone();
    split.solve_in_place(&mut x).unwrap();
    let mut whole = SparseLu::new(a.pattern.clone()).unwrap();
    whole.factorize(&a.values).unwrap();
    let mut y = b.clone();
    whole.solve_in_place(&mut y).unwrap();
    let r = a.relative_residual(&x, &b);
    assert!(r < 1e-13, "split residual {r:e}");
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = x
        .iter()
        .zip(&y)
        .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    assert!(
        diff < 1e-10 * scale,
        "split vs whole {diff:e} (scale {scale:e})"
    );

    // Refactorization with other values on the same pattern.
    let a2 = CscMatrix {
        pattern: a.pattern.clone(),
        values: a
            .values
            .iter()
            .enumerate()
            .map(|(k, v)| v * (1.0 + 0.1 * ((k % 7) as f64 - 3.0) / 3.0))
            .collect(),
    };
    split.factorize(&a2.values).unwrap();
    let mut x2 = b.clone();
    split.solve_in_place(&mut x2).unwrap();
    let r2 = a2.relative_residual(&x2, &b);
    assert!(r2 < 1e-13, "refactored residual {r2:e}");
    assert!(
        a.relative_residual(&x2, &b) > 1e-6,
        "the new values were not used"
    );
}

#[test]
fn single_precision_split_solves_to_the_f32_level() {
    let (a, b, key) = system(60, 12);
    let mut split = SplitLu::new(a.pattern.clone(), &key, FactorPrecision::Single).unwrap();
    split.factorize(&a.values).unwrap();
    let mut x = b.clone();
    split.solve_in_place(&mut x).unwrap();
    let r = a.relative_residual(&x, &b);
    assert!(
        r < 1e-5 && r > 1e-12,
        "single-precision split residual {r:e}"
    );
}

/// Tridiagonal pattern, identity values except a 2 x 2 swap block [[0, 1], [1, 0]]
/// on the unknowns (m, m + 1): nonsingular, but with the key = index the cut puts m
/// in subdomain 0 and m + 1 on the interface, which leaves row m of the subdomain
/// block empty.
fn swap_system(n: usize, m: usize) -> CscMatrix {
    let lists: Vec<Vec<usize>> = (0..n - 1).map(|i| vec![i, i + 1]).collect();
    let p = Arc::new(
        SparsityPattern::from_element_dofs(n, lists.iter().map(|l| l.as_slice())).unwrap(),
    );
    let mut values = vec![0.0; p.nnz()];
    for i in 0..n {
        if i != m && i != m + 1 {
            values[p.find(i, i).unwrap()] = 1.0;
        }
    }
    values[p.find(m, m + 1).unwrap()] = 1.0;
    values[p.find(m + 1, m).unwrap()] = 1.0;
    CscMatrix { pattern: p, values }
}

#[test]
fn singular_subdomain_is_reported_and_any_lu_falls_back() {
    let n = MIN_SPLIT_UNKNOWNS + 2;
    let m = n / 2 - 2;
    let a = swap_system(n, m);
    let key: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut split = SplitLu::new(a.pattern.clone(), &key, FactorPrecision::Double).unwrap();
    assert_eq!(split.sizes()[2], 1);
    let err = split.factorize(&a.values).unwrap_err();
    assert!(matches!(err, FemError::LinearSolver(_)), "{err}");
    let b: Vec<f64> = (0..n).map(|i| (i % 11) as f64 - 5.0).collect();
    let mut lu = AnyLu::new(a.pattern.clone(), FactorPrecision::Double, Some(&key)).unwrap();
    if rayon::current_num_threads() > 1 {
        assert!(lu.is_split());
    }
    lu.factorize(&a.values).unwrap();
    assert!(
        !lu.is_split(),
        "a singular subdomain must switch to one factorization"
    );
    let mut x = b.clone();
    lu.solve_in_place(&mut x).unwrap();
    assert!(a.relative_residual(&x, &b) < 1e-14);
}

#[test]
fn bad_keys_and_unsplittable_patterns_are_errors() {
    let (a, _, key) = system(20, 4);
    let e = SplitLu::new(a.pattern.clone(), &key[1..], FactorPrecision::Double)
        .err()
        .unwrap();
    assert!(e.to_string().contains("keys"), "{e}");
    let mut bad = key.clone();
    bad[5] = f64::NAN;
    let e = SplitLu::new(a.pattern.clone(), &bad, FactorPrecision::Double)
        .err()
        .unwrap();
    assert!(e.to_string().contains("unknown 5"), "{e}");
    // A dense pattern: every unknown of the first half couples to the second.
    let n = 8;
    let all: Vec<usize> = (0..n).collect();
    let p = Arc::new(SparsityPattern::from_element_dofs(n, [all.as_slice()]).unwrap());
    let k: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let e = SplitLu::new(p.clone(), &k, FactorPrecision::Double)
        .err()
        .unwrap();
    assert!(e.to_string().contains("does not split"), "{e}");
    // AnyLu takes one factorization for it (and for small systems).
    let lu = AnyLu::new(p, FactorPrecision::Double, Some(&k)).unwrap();
    assert!(!lu.is_split());
}
