//! Envelope (profile) LU without pivoting, for the preconditioner of long, thin
//! domains.
//!
//! A flow domain about a dozen cells across and hundreds long (the airway) has, in a
//! reverse Cuthill–McKee ordering, a bandwidth of one or two cross-sections of
//! unknowns. The LU factors of a matrix stay inside its envelope (the profile of
//! its lower and upper parts: row `j` of `L` and column `j` of `U` start at the first
//! index coupled to `j`) when no rows are swapped, so the factorization is a
//! sequence of dense dot products over contiguous segments, with no symbolic
//! analysis beyond the ordering and no indirect addressing (Crout's algorithm;
//! George & Liu, *Computer Solution of Large Sparse Positive Definite Systems*,
//! 1981, ch. 4, for the envelope method and the RCM ordering).
//!
//! Without pivoting it is meant for matrices whose leading blocks are not singular
//! in that order, such as the stabilized flow Jacobians, where it preconditions
//! an iterative solve that corrects what the factors miss. A pivot that is zero, not
//! finite or small against its row is reported as [`FemError::LinearSolver`], so
//! that a caller can fall back to a pivoting factorization.
//!
//! The factors are kept in `f32` or `f64` ([`FactorPrecision`]); with `f32` the
//! right-hand side is rounded and the triangular solves run in `f32`, as for
//! [`crate::SparseLu`] in single precision.

use crate::error::{FemError, Result};
use crate::linsolve::FactorPrecision;
use crate::sparse::SparsityPattern;
use std::collections::VecDeque;
use std::sync::Arc;

/// A pivot smaller than this fraction of the largest entry of its row in the
/// matrix is taken as a breakdown.
const PIVOT_RTOL: f64 = 1e-10;

/// The arithmetic of the factors (`f32` or `f64`).
trait Real:
    Copy
    + Default
    + PartialOrd
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + Send
    + Sync
{
    fn from_f64(v: f64) -> Self;
    fn to_f64(self) -> f64;
}

impl Real for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl Real for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// Partial sums of [`dot`]: two AVX registers of `f32`, four of `f64`.
const LANES: usize = 16;

/// `sum a[k] b[k]` with [`LANES`] partial sums, so that the loop vectorizes; the
/// order of the operations is fixed, so every build gives the same bits.
#[inline(always)]
fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [T::default(); LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..LANES {
            acc[i] = acc[i] + x[i] * y[i];
        }
    }
    let mut width = LANES;
    while width > 1 {
        width /= 2;
        for i in 0..width {
            acc[i] = acc[i] + acc[i + width];
        }
    }
    let mut s = acc[0];
    for (x, y) in ra.iter().zip(rb) {
        s = s + *x * *y;
    }
    s
}

/// Factors in one precision: `lower` holds row `j` of the unit lower factor `L`
/// (columns `first[j]..j`), `upper` column `j` of `U` (rows `first[j]..=j`).
struct Factors<T> {
    lower: Vec<T>,
    upper: Vec<T>,
    work: Vec<T>,
}

impl<T: Real> Factors<T> {
    fn new(env: &Envelope) -> Self {
        Factors {
            lower: vec![T::default(); env.lower_len()],
            upper: vec![T::default(); env.upper_len()],
            work: vec![T::default(); env.n()],
        }
    }

    /// [`Factors::factorize_impl`], built for AVX2 where the processor has it (the
    /// same operations in the same order: the same bits).
    fn factorize(
        &mut self,
        env: &Envelope,
        pattern: &SparsityPattern,
        values: &[f64],
    ) -> Result<()> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked above).
            return unsafe { self.factorize_avx2(env, pattern, values) };
        }
        self.factorize_impl(env, pattern, values)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn factorize_avx2(
        &mut self,
        env: &Envelope,
        pattern: &SparsityPattern,
        values: &[f64],
    ) -> Result<()> {
        self.factorize_impl(env, pattern, values)
    }

    #[inline(always)]
    fn factorize_impl(
        &mut self,
        env: &Envelope,
        pattern: &SparsityPattern,
        values: &[f64],
    ) -> Result<()> {
        self.lower.iter_mut().for_each(|v| *v = T::default());
        self.upper.iter_mut().for_each(|v| *v = T::default());
        let mut row_max = vec![0.0f64; env.n()];
        for (col, range) in pattern.col_ptr().windows(2).enumerate() {
            for pos in range[0]..range[1] {
                let row = pattern.row_idx()[pos];
                let (i, j) = (env.inv[row], env.inv[col]);
                let v = values[pos];
                row_max[i] = row_max[i].max(v.abs());
                if i > j {
                    self.lower[env.lower_at(i, j)] = T::from_f64(v);
                } else {
                    self.upper[env.upper_at(i, j)] = T::from_f64(v);
                }
            }
        }
        let n = env.n();
        for j in 0..n {
            let fj = env.first[j];
            let (lo_j, up_j) = (env.lower_off[j], env.upper_off[j]);
            // Column j of U, rows fj..j, and row j of L, columns fj..j.
            for i in fj..j {
                let fi = env.first[i];
                let k0 = fi.max(fj);
                let li = &self.lower[env.lower_off[i] + (k0 - fi)..env.lower_off[i] + (i - fi)];
                let uj = &self.upper[up_j + (k0 - fj)..up_j + (i - fj)];
                let s = dot(li, uj);
                let idx = up_j + (i - fj);
                self.upper[idx] = self.upper[idx] - s;
                let lj = &self.lower[lo_j + (k0 - fj)..lo_j + (i - fj)];
                let ui = &self.upper[env.upper_off[i] + (k0 - fi)..env.upper_off[i] + (i - fi)];
                let s = dot(lj, ui);
                let pivot = self.upper[env.upper_off[i] + (i - fi)];
                let idx = lo_j + (i - fj);
                self.lower[idx] = (self.lower[idx] - s) / pivot;
            }
            let lj = &self.lower[lo_j..lo_j + (j - fj)];
            let uj = &self.upper[up_j..up_j + (j - fj)];
            let s = dot(lj, uj);
            let d = up_j + (j - fj);
            self.upper[d] = self.upper[d] - s;
            let pivot = self.upper[d].to_f64();
            if !pivot.is_finite() || pivot.abs() <= PIVOT_RTOL * row_max[j] || pivot == 0.0 {
                return Err(FemError::LinearSolver(format!(
                    "envelope LU: pivot {pivot:e} at unknown {} (row scale {:e}); a \
                     pivoting factorization is needed",
                    env.perm[j], row_max[j]
                )));
            }
        }
        Ok(())
    }

    /// Solves with the factors for one right-hand side, in place (original order);
    /// built for AVX2 where the processor has it, as [`Factors::factorize`].
    fn solve(&mut self, env: &Envelope, rhs: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked above).
            unsafe { self.solve_avx2(env, rhs) };
            return;
        }
        self.solve_impl(env, rhs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_avx2(&mut self, env: &Envelope, rhs: &mut [f64]) {
        self.solve_impl(env, rhs)
    }

    #[inline(always)]
    fn solve_impl(&mut self, env: &Envelope, rhs: &mut [f64]) {
        let n = env.n();
        let y = &mut self.work;
        for (k, &old) in env.perm.iter().enumerate() {
            y[k] = T::from_f64(rhs[old]);
        }
        for j in 0..n {
            let fj = env.first[j];
            let s = dot(
                &self.lower[env.lower_off[j]..env.lower_off[j] + (j - fj)],
                &y[fj..j],
            );
            y[j] = y[j] - s;
        }
        for j in (0..n).rev() {
            let fj = env.first[j];
            let col = &self.upper[env.upper_off[j]..env.upper_off[j] + (j - fj) + 1];
            let xj = y[j] / col[j - fj];
            y[j] = xj;
            for (yk, &u) in y[fj..j].iter_mut().zip(&col[..j - fj]) {
                *yk = *yk - u * xj;
            }
        }
        for (k, &old) in env.perm.iter().enumerate() {
            rhs[old] = y[k].to_f64();
        }
    }
}

/// The ordering and the envelope's layout.
struct Envelope {
    /// `perm[new] = old`, `inv[old] = new`.
    perm: Vec<usize>,
    inv: Vec<usize>,
    /// The first index (new order) coupled to `j` in row or column `j`, `<= j`.
    first: Vec<usize>,
    /// Start of row `j` of `L` (length `j - first[j]`) and of column `j` of `U`
    /// (length `j - first[j] + 1`).
    lower_off: Vec<usize>,
    upper_off: Vec<usize>,
}

impl Envelope {
    fn n(&self) -> usize {
        self.perm.len()
    }
    fn lower_len(&self) -> usize {
        let n = self.n();
        if n == 0 {
            0
        } else {
            self.lower_off[n - 1] + (n - 1 - self.first[n - 1])
        }
    }
    fn upper_len(&self) -> usize {
        let n = self.n();
        if n == 0 {
            0
        } else {
            self.upper_off[n - 1] + (n - self.first[n - 1])
        }
    }
    /// Storage index of `L[i][j]`, `i > j >= first[i]`.
    fn lower_at(&self, i: usize, j: usize) -> usize {
        self.lower_off[i] + (j - self.first[i])
    }
    /// Storage index of `U[i][j]`, `first[j] <= i <= j`.
    fn upper_at(&self, i: usize, j: usize) -> usize {
        self.upper_off[j] + (i - self.first[j])
    }

    fn new(pattern: &SparsityPattern) -> Self {
        let n = pattern.n();
        let adjacency = symmetric_adjacency(pattern);
        let perm = reverse_cuthill_mckee(&adjacency);
        let mut inv = vec![0; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old] = new;
        }
        let mut first: Vec<usize> = (0..n).collect();
        for old in 0..n {
            let j = inv[old];
            for &o in &adjacency[old] {
                first[j] = first[j].min(inv[o]);
            }
        }
        let (mut lower_off, mut upper_off) = (vec![0; n], vec![0; n]);
        let (mut lo, mut up) = (0, 0);
        for j in 0..n {
            lower_off[j] = lo;
            upper_off[j] = up;
            lo += j - first[j];
            up += j - first[j] + 1;
        }
        Envelope {
            perm,
            inv,
            first,
            lower_off,
            upper_off,
        }
    }
}

/// The neighbours of every unknown in the pattern of `A + A^T` (no self loops),
/// sorted.
fn symmetric_adjacency(pattern: &SparsityPattern) -> Vec<Vec<usize>> {
    let n = pattern.n();
    let mut adj = vec![Vec::new(); n];
    for (col, range) in pattern.col_ptr().windows(2).enumerate() {
        for &row in &pattern.row_idx()[range[0]..range[1]] {
            if row != col {
                adj[row].push(col);
                adj[col].push(row);
            }
        }
    }
    for a in adj.iter_mut() {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// Breadth-first levels from `start` within the unvisited part (`mark`); returns
/// the visit order and leaves `mark` as it found it.
fn bfs_order(adj: &[Vec<usize>], start: usize, mark: &mut [bool], by_degree: bool) -> Vec<usize> {
    let mut order = vec![start];
    mark[start] = true;
    let mut queue = VecDeque::from([start]);
    let mut next = Vec::new();
    while let Some(v) = queue.pop_front() {
        next.clear();
        next.extend(adj[v].iter().copied().filter(|&w| !mark[w]));
        if by_degree {
            next.sort_by_key(|&w| (adj[w].len(), w));
        }
        for &w in &next {
            mark[w] = true;
            order.push(w);
            queue.push_back(w);
        }
    }
    for &v in &order {
        mark[v] = false;
    }
    order
}

/// The eccentricity (number of BFS levels) from `start` and the nodes of its last
/// level.
fn last_level(adj: &[Vec<usize>], start: usize, mark: &mut [bool]) -> (usize, Vec<usize>) {
    let mut level = vec![start];
    let mut visited = vec![start];
    mark[start] = true;
    let mut depth = 0;
    loop {
        let mut next = Vec::new();
        for &v in &level {
            for &w in &adj[v] {
                if !mark[w] {
                    mark[w] = true;
                    next.push(w);
                    visited.push(w);
                }
            }
        }
        if next.is_empty() {
            break;
        }
        depth += 1;
        level = next;
    }
    for &v in &visited {
        mark[v] = false;
    }
    (depth, level)
}

/// Reverse Cuthill–McKee order (`perm[new] = old`) of every connected component,
/// each started at a pseudo-peripheral node (George & Liu's iteration from a node
/// of least degree).
fn reverse_cuthill_mckee(adj: &[Vec<usize>]) -> Vec<usize> {
    let n = adj.len();
    let mut mark = vec![false; n];
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut by_degree: Vec<usize> = (0..n).collect();
    by_degree.sort_by_key(|&v| (adj[v].len(), v));
    for &seed in &by_degree {
        if done[seed] {
            continue;
        }
        // `done` nodes are marked so that the searches stay in this component.
        let mut start = seed;
        let (mut depth, mut last) = last_level(adj, start, &mut done);
        loop {
            let candidate = *last.iter().min_by_key(|&&v| (adj[v].len(), v)).unwrap();
            let (d, l) = last_level(adj, candidate, &mut done);
            if d <= depth {
                break;
            }
            (start, depth, last) = (candidate, d, l);
        }
        let component = bfs_order(adj, start, &mut mark, true);
        for &v in &component {
            done[v] = true;
        }
        order.extend(component.into_iter().rev());
    }
    // Components were each reversed in place; a later component never couples to
    // an earlier one, so their order does not matter.
    order
}

enum Storage {
    Double(Factors<f64>),
    Single(Factors<f32>),
}

/// Envelope LU without pivoting, in a reverse Cuthill–McKee order of the pattern of
/// `A + A^T` (see the module documentation).
pub struct EnvelopeLu {
    pattern: Arc<SparsityPattern>,
    envelope: Envelope,
    storage: Option<Storage>,
    precision: FactorPrecision,
    factorized: bool,
}

impl EnvelopeLu {
    /// Orders `pattern` and lays out its envelope (no numeric work; the factors'
    /// storage is taken at the first factorization).
    pub fn new(pattern: Arc<SparsityPattern>, precision: FactorPrecision) -> Result<Self> {
        let envelope = Envelope::new(&pattern);
        Ok(EnvelopeLu {
            pattern,
            envelope,
            storage: None,
            precision,
            factorized: false,
        })
    }

    /// The root mean square over the unknowns of the distance from the diagonal
    /// to the first entry of each row of the envelope, in unknowns: the work of
    /// the factorization is about `2 n rms^2` multiply-adds.
    pub fn rms_bandwidth(&self) -> f64 {
        let n = self.envelope.n();
        if n == 0 {
            return 0.0;
        }
        let sum: f64 = (0..n)
            .map(|j| {
                let b = (j - self.envelope.first[j]) as f64;
                b * b
            })
            .sum();
        (sum / n as f64).sqrt()
    }

    /// Entries held by the factors (`L` and `U` together).
    pub fn envelope_entries(&self) -> usize {
        self.envelope.lower_len() + self.envelope.upper_len()
    }
    /// The largest distance of an entry from the diagonal in the chosen order.
    pub fn bandwidth(&self) -> usize {
        (0..self.envelope.n())
            .map(|j| j - self.envelope.first[j])
            .max()
            .unwrap_or(0)
    }
    /// The sparsity pattern the factorization was laid out for.
    pub fn pattern(&self) -> &Arc<SparsityPattern> {
        &self.pattern
    }
    /// Precision of the stored factors.
    pub fn precision(&self) -> FactorPrecision {
        self.precision
    }

    /// Numeric factorization of the matrix with `values` in the pattern's order. A
    /// pivot that breaks down (zero, not finite, or below `1e-10` of its row's
    /// largest entry) is an error; the factors are then unusable.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.pattern.nnz() {
            return Err(FemError::InvalidInput(format!(
                "envelope LU: {} values for a pattern of {} entries",
                values.len(),
                self.pattern.nnz()
            )));
        }
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(FemError::LinearSolver(format!(
                "envelope LU: matrix entry {k} is not finite ({})",
                values[k]
            )));
        }
        self.factorized = false;
        let env = &self.envelope;
        let storage = self.storage.get_or_insert_with(|| match self.precision {
            FactorPrecision::Double => Storage::Double(Factors::new(env)),
            FactorPrecision::Single => Storage::Single(Factors::new(env)),
        });
        match storage {
            Storage::Double(f) => f.factorize(env, &self.pattern, values)?,
            Storage::Single(f) => f.factorize(env, &self.pattern, values)?,
        }
        self.factorized = true;
        Ok(())
    }

    /// Solves `A x = b` in place with the current factors.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        self.solve_columns_in_place(rhs, 1)
    }

    /// Solves for `ncols` right-hand sides stored one after the other (column-major,
    /// `n x ncols`), in place.
    pub fn solve_columns_in_place(&mut self, rhs: &mut [f64], ncols: usize) -> Result<()> {
        let n = self.envelope.n();
        if !self.factorized {
            return Err(FemError::LinearSolver(
                "envelope LU: solve before a successful factorization".into(),
            ));
        }
        if rhs.len() != n * ncols {
            return Err(FemError::InvalidInput(format!(
                "envelope LU: right-hand side of {} values for {ncols} columns of {n}",
                rhs.len()
            )));
        }
        let Some(storage) = self.storage.as_mut() else {
            return Err(FemError::LinearSolver("envelope LU: no factors".into()));
        };
        for col in rhs.chunks_exact_mut(n.max(1)).take(ncols) {
            match storage {
                Storage::Double(f) => f.solve(&self.envelope, col),
                Storage::Single(f) => f.solve(&self.envelope, col),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::CscMatrix;

    /// A 2D grid Laplacian-like unsymmetric matrix (`nx x ny` nodes, `d` unknowns
    /// per node, 9-point coupling), diagonally dominant, nodes numbered at random.
    fn grid_matrix(nx: usize, ny: usize, d: usize) -> (Arc<SparsityPattern>, Vec<f64>) {
        let n_nodes = nx * ny;
        let mut shuffle: Vec<usize> = (0..n_nodes).collect();
        let mut s = 12345u64;
        for i in (1..n_nodes).rev() {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            shuffle.swap(i, (s >> 33) as usize % (i + 1));
        }
        let id = |i: usize, j: usize| shuffle[j * nx + i];
        let mut lists = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let nodes = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
                let dofs: Vec<usize> = nodes
                    .iter()
                    .flat_map(|&v| (0..d).map(move |c| v * d + c))
                    .collect();
                lists.push(dofs);
            }
        }
        let n = n_nodes * d;
        let pattern = Arc::new(
            SparsityPattern::from_element_dofs(n, lists.iter().map(|l| l.as_slice())).unwrap(),
        );
        let mut values = vec![0.0; pattern.nnz()];
        for (col, range) in pattern.col_ptr().windows(2).enumerate() {
            for pos in range[0]..range[1] {
                let row = pattern.row_idx()[pos];
                values[pos] = if row == col {
                    12.0 + (row % 5) as f64
                } else {
                    let h = (row * 31 + col * 17) % 11;
                    -0.5 + 0.1 * h as f64 - if row < col { 0.2 } else { 0.0 }
                };
            }
        }
        (pattern, values)
    }

    #[test]
    fn solves_like_the_matrix_in_both_precisions() {
        let (pattern, values) = grid_matrix(40, 7, 3);
        let a = CscMatrix {
            pattern: pattern.clone(),
            values: values.clone(),
        };
        let n = pattern.n();
        let x_true: Vec<f64> = (0..n)
            .map(|i| ((i * 37 % 101) as f64 - 50.0) / 7.0)
            .collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x_true, &mut b);
        for (precision, tol) in [
            (FactorPrecision::Double, 1e-12),
            (FactorPrecision::Single, 1e-5),
        ] {
            let mut lu = EnvelopeLu::new(pattern.clone(), precision).unwrap();
            // A grid 7 nodes across: RCM finds a band of about two cross-sections.
            assert!(lu.bandwidth() <= 3 * 3 * 7, "bandwidth {}", lu.bandwidth());
            lu.factorize(&values).unwrap();
            let mut x = b.clone();
            lu.solve_in_place(&mut x).unwrap();
            let err = x
                .iter()
                .zip(&x_true)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let scale = x_true.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!(err <= tol * scale, "{precision:?}: error {err:e}");
            // Two right-hand sides at once give the same as one at a time.
            let mut two = [b.clone(), b.iter().map(|v| 2.0 * v).collect()].concat();
            lu.solve_columns_in_place(&mut two, 2).unwrap();
            for i in 0..n {
                assert_eq!(two[i], x[i]);
                assert!((two[n + i] - 2.0 * x[i]).abs() <= 1e-5 * scale);
            }
        }
    }

    #[test]
    fn a_zero_pivot_is_reported_and_bad_calls_are_refused() {
        let (pattern, mut values) = grid_matrix(6, 4, 1);
        let mut lu = EnvelopeLu::new(pattern.clone(), FactorPrecision::Double).unwrap();
        let mut x = vec![1.0; pattern.n()];
        assert!(
            lu.solve_in_place(&mut x).is_err(),
            "solve before factorization"
        );
        // A zero row and column at one unknown: its pivot is zero in any order.
        for (col, range) in pattern.col_ptr().windows(2).enumerate() {
            for pos in range[0]..range[1] {
                if col == 5 || pattern.row_idx()[pos] == 5 {
                    values[pos] = 0.0;
                }
            }
        }
        let err = lu.factorize(&values).unwrap_err().to_string();
        assert!(err.contains("pivot") && err.contains("unknown 5"), "{err}");
        assert!(
            lu.solve_in_place(&mut x).is_err(),
            "no factors after a breakdown"
        );
        assert!(lu.factorize(&values[1..]).is_err());
        values[0] = f64::NAN;
        assert!(lu
            .factorize(&values)
            .unwrap_err()
            .to_string()
            .contains("not finite"));
    }

    #[test]
    fn dispatched_and_generic_builds_give_the_same_bits() {
        let (pattern, values) = grid_matrix(30, 6, 3);
        let env = Envelope::new(&pattern);
        fn check<T: Real + std::fmt::Debug>(env: &Envelope, p: &SparsityPattern, v: &[f64]) {
            let (mut a, mut b) = (Factors::<T>::new(env), Factors::<T>::new(env));
            a.factorize(env, p, v).unwrap();
            b.factorize_impl(env, p, v).unwrap();
            assert!(a
                .lower
                .iter()
                .zip(&b.lower)
                .all(|(x, y)| x.to_f64() == y.to_f64()));
            assert!(a
                .upper
                .iter()
                .zip(&b.upper)
                .all(|(x, y)| x.to_f64() == y.to_f64()));
            let mut x: Vec<f64> = (0..env.n()).map(|i| (i as f64).sin()).collect();
            let mut y = x.clone();
            a.solve(env, &mut x);
            b.solve_impl(env, &mut y);
            assert_eq!(x, y);
        }
        check::<f32>(&env, &pattern, &values);
        check::<f64>(&env, &pattern, &values);
    }

    #[test]
    fn rcm_orders_every_component() {
        // Two separate grids: every unknown is ordered once.
        let (p1, _) = grid_matrix(5, 3, 1);
        let n1 = p1.n();
        let mut lists: Vec<Vec<usize>> = Vec::new();
        for (col, range) in p1.col_ptr().windows(2).enumerate() {
            for &row in &p1.row_idx()[range[0]..range[1]] {
                lists.push(vec![row, col]);
                lists.push(vec![row + n1, col + n1]);
            }
        }
        let p =
            SparsityPattern::from_element_dofs(2 * n1, lists.iter().map(|l| l.as_slice())).unwrap();
        let env = Envelope::new(&p);
        let mut seen = env.perm.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..2 * n1).collect::<Vec<_>>());
        assert!((0..2 * n1).all(|j| env.first[j] <= j));
    }
}
