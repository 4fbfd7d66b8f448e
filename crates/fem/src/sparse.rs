//! Compressed sparse column patterns and matrices.
//!
//! A [`SparsityPattern`] is built once from the dof lists of all elements (and
//! any extra couplings, such as potential contact pairs), with sorted row
//! indices in each column. Matrices share the pattern and own only values, so
//! assembly, Dirichlet conditions and factorizations never change structure.

use crate::error::{FemError, Result};
use std::sync::Arc;

/// A square CSC sparsity pattern with sorted, unique row indices per column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SparsityPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl SparsityPattern {
    /// Pattern of an `n x n` matrix coupling every pair of dofs within each list.
    ///
    /// `lists` yields the dof list of each element (or extra coupling group).
    pub fn from_element_dofs<'a, I>(n: usize, lists: I) -> Result<Self>
    where
        I: IntoIterator<Item = &'a [usize]>,
    {
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (e, dofs) in lists.into_iter().enumerate() {
            for &j in dofs {
                if j >= n {
                    return Err(FemError::InvalidInput(format!(
                        "element {e} refers to dof {j}, but the system has {n} dofs"
                    )));
                }
                cols[j].extend_from_slice(dofs);
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (j, c) in cols.iter_mut().enumerate() {
            c.push(j); // the diagonal is always structurally present
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        Ok(SparsityPattern {
            n,
            col_ptr,
            row_idx,
        })
    }

    /// Pattern from raw CSC arrays (checked: sorted unique rows in range).
    pub fn from_csc(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Result<Self> {
        if col_ptr.len() != n + 1 || col_ptr[0] != 0 || col_ptr[n] != row_idx.len() {
            return Err(FemError::InvalidInput(
                "inconsistent CSC column pointers".into(),
            ));
        }
        for j in 0..n {
            if col_ptr[j + 1] < col_ptr[j] {
                return Err(FemError::InvalidInput(format!(
                    "column pointer decreases at column {j}"
                )));
            }
            let rows = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            for w in rows.windows(2) {
                if w[1] <= w[0] {
                    return Err(FemError::InvalidInput(format!(
                        "row indices of column {j} are not sorted and unique"
                    )));
                }
            }
            if let Some(&r) = rows.last() {
                if r >= n {
                    return Err(FemError::InvalidInput(format!(
                        "row index {r} out of range in column {j}"
                    )));
                }
            }
        }
        Ok(SparsityPattern {
            n,
            col_ptr,
            row_idx,
        })
    }

    /// Matrix dimension.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }
    /// Column pointers (length `n + 1`).
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }
    /// Row indices.
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }
    /// Index into the value array of entry `(row, col)`, if it is in the pattern.
    pub fn find(&self, row: usize, col: usize) -> Option<usize> {
        let (a, b) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[a..b].binary_search(&row).ok().map(|k| a + k)
    }
    /// For each entry, the index of its transposed entry `(col, row)`, if present.
    pub fn transpose_positions(&self) -> Vec<Option<usize>> {
        let mut out = vec![None; self.nnz()];
        for j in 0..self.n {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                out[k] = self.find(j, self.row_idx[k]);
            }
        }
        out
    }
    /// True if the pattern is structurally symmetric.
    pub fn is_structurally_symmetric(&self) -> bool {
        self.transpose_positions().iter().all(|p| p.is_some())
    }
    /// Pattern of the submatrix on `keep` (sorted dofs) and the map from its entries to ours.
    pub fn submatrix(&self, keep: &[usize]) -> (SparsityPattern, Vec<usize>) {
        let mut new_index = vec![usize::MAX; self.n];
        for (k, &d) in keep.iter().enumerate() {
            new_index[d] = k;
        }
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut map = Vec::new();
        for &j in keep {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                let r = new_index[self.row_idx[k]];
                if r != usize::MAX {
                    row_idx.push(r);
                    map.push(k);
                }
            }
            col_ptr.push(row_idx.len());
        }
        // rows stay sorted because `keep` is sorted and new_index is monotone on it
        (
            SparsityPattern {
                n: keep.len(),
                col_ptr,
                row_idx,
            },
            map,
        )
    }
}

/// A square sparse matrix: a shared pattern and its values.
#[derive(Debug, Clone)]
pub struct CscMatrix {
    pub pattern: Arc<SparsityPattern>,
    pub values: Vec<f64>,
}

impl CscMatrix {
    /// A zero matrix on `pattern`.
    pub fn zeros(pattern: Arc<SparsityPattern>) -> Self {
        let nnz = pattern.nnz();
        CscMatrix {
            pattern,
            values: vec![0.0; nnz],
        }
    }
    /// Dimension.
    pub fn n(&self) -> usize {
        self.pattern.n()
    }
    /// `y = A x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        mul_vec(&self.pattern, &self.values, x, y)
    }
    /// `||A x - b||_2 / ||b||_2`.
    pub fn relative_residual(&self, x: &[f64], b: &[f64]) -> f64 {
        let mut ax = vec![0.0; self.n()];
        self.mul_vec(x, &mut ax);
        let r: f64 = ax.iter().zip(b).map(|(u, v)| (u - v).powi(2)).sum();
        (r / b.iter().map(|v| v * v).sum::<f64>()).sqrt()
    }
    /// Entry `(i, j)` (zero if not in the pattern).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.pattern.find(i, j).map_or(0.0, |k| self.values[k])
    }
    /// Dense copy, row-major (for tests and small problems).
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.n();
        let mut d = vec![0.0; n * n];
        for j in 0..n {
            for k in self.pattern.col_ptr[j]..self.pattern.col_ptr[j + 1] {
                d[self.pattern.row_idx[k] * n + j] = self.values[k];
            }
        }
        d
    }
    /// The submatrix on the sorted dofs `keep`.
    pub fn submatrix(&self, keep: &[usize]) -> CscMatrix {
        let (p, map) = self.pattern.submatrix(keep);
        CscMatrix {
            pattern: Arc::new(p),
            values: map.iter().map(|&k| self.values[k]).collect(),
        }
    }
}

/// `y = A x` for a CSC matrix given by pattern and values.
pub fn mul_vec(pattern: &SparsityPattern, values: &[f64], x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..pattern.n {
        let xj = x[j];
        if xj == 0.0 {
            continue;
        }
        for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
            y[pattern.row_idx[k]] += values[k] * xj;
        }
    }
}

/// `y = A x` on several threads: the columns are cut into one block per thread
/// (equal numbers of entries), each block scatters into its own buffer over the rows
/// it touches, and the buffers are summed into `y` in a fixed order, so the result
/// does not depend on the scheduling (it may differ from [`mul_vec`] in the last
/// bits where the blocks overlap). Below [`ParallelProduct::MIN_PARALLEL_NNZ`]
/// entries, or on one thread, it runs [`mul_vec`].
#[derive(Debug, Clone)]
pub struct ParallelProduct {
    n: usize,
    nnz: usize,
    /// Column block `c` is `cols[c]..cols[c + 1]`.
    cols: Vec<usize>,
    /// Rows `rows[c].0..rows[c].1` are touched by block `c`; its buffer covers them.
    rows: Vec<(usize, usize)>,
    buffers: Vec<Vec<f64>>,
}

impl ParallelProduct {
    /// Matrices with fewer entries use the serial product.
    pub const MIN_PARALLEL_NNZ: usize = 100_000;

    /// Blocks for `pattern` and the current Rayon thread count.
    pub fn new(pattern: &SparsityPattern) -> Self {
        let threads = rayon::current_num_threads().max(1);
        let blocks = if pattern.nnz() < Self::MIN_PARALLEL_NNZ {
            1
        } else {
            threads
        };
        let n = pattern.n;
        let mut cols = vec![0usize];
        let per = pattern.nnz().div_ceil(blocks);
        for j in 0..n {
            let last = *cols.last().unwrap_or(&0);
            if cols.len() < blocks && pattern.col_ptr[j + 1] - pattern.col_ptr[last] >= per {
                cols.push(j + 1);
            }
        }
        if *cols.last().unwrap_or(&0) != n {
            cols.push(n);
        }
        let mut rows = Vec::with_capacity(cols.len() - 1);
        let mut buffers = Vec::with_capacity(cols.len() - 1);
        for c in 0..cols.len() - 1 {
            let (a, b) = (pattern.col_ptr[cols[c]], pattern.col_ptr[cols[c + 1]]);
            let span = pattern.row_idx[a..b]
                .iter()
                .fold((usize::MAX, 0usize), |(lo, hi), &r| {
                    (lo.min(r), hi.max(r + 1))
                });
            let span = if a == b { (0, 0) } else { span };
            buffers.push(vec![0.0; span.1 - span.0]);
            rows.push(span);
        }
        ParallelProduct {
            n,
            nnz: pattern.nnz(),
            cols,
            rows,
            buffers,
        }
    }

    /// Number of column blocks (1: the serial product).
    pub fn blocks(&self) -> usize {
        self.cols.len() - 1
    }

    /// `y = A x` for the pattern this was built for and `values` on it.
    ///
    /// # Panics
    /// If `pattern` is not the one given to [`ParallelProduct::new`] (size or number
    /// of entries differ), or the lengths of `values`, `x`, `y` do not match it.
    pub fn apply(&mut self, pattern: &SparsityPattern, values: &[f64], x: &[f64], y: &mut [f64]) {
        use rayon::prelude::*;
        assert!(
            pattern.n == self.n && pattern.nnz() == self.nnz,
            "ParallelProduct built for another pattern"
        );
        assert!(values.len() == self.nnz && x.len() == self.n && y.len() == self.n);
        if self.blocks() <= 1 {
            mul_vec(pattern, values, x, y);
            return;
        }
        let (cols, rows) = (&self.cols, &self.rows);
        self.buffers
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, buf)| {
                buf.iter_mut().for_each(|v| *v = 0.0);
                let lo = rows[c].0;
                for j in cols[c]..cols[c + 1] {
                    let xj = x[j];
                    if xj == 0.0 {
                        continue;
                    }
                    for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                        buf[pattern.row_idx[k] - lo] += values[k] * xj;
                    }
                }
            });
        y.iter_mut().for_each(|v| *v = 0.0);
        for (buf, &(lo, hi)) in self.buffers.iter().zip(rows) {
            for (yi, bi) in y[lo..hi].iter_mut().zip(buf) {
                *yi += bi;
            }
        }
    }
}

/// `y = |A| |x|` (entrywise absolute values) for a CSC matrix given by pattern and
/// values: the size of the terms of `A x` row by row, before they cancel.
pub fn abs_mul_vec(pattern: &SparsityPattern, values: &[f64], x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..pattern.n {
        let xj = x[j].abs();
        if xj == 0.0 {
            continue;
        }
        for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
            y[pattern.row_idx[k]] += values[k].abs() * xj;
        }
    }
}

/// Euclidean norm.
pub fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_from_elements_is_sorted_unique_and_symmetric() {
        let p = SparsityPattern::from_element_dofs(5, [&[0usize, 2][..], &[2, 4, 1][..]]).unwrap();
        assert_eq!(p.col_ptr(), &[0, 2, 5, 9, 10, 13]);
        assert!(p.is_structurally_symmetric());
        assert_eq!(p.find(4, 1), Some(4));
        assert_eq!(p.find(3, 0), None);
    }

    #[test]
    fn parallel_product_equals_the_serial_one() {
        // A banded nonsymmetric matrix large enough for the parallel path.
        let n = 40_000;
        let lists: Vec<Vec<usize>> = (0..n - 2).map(|i| vec![i, i + 1, i + 2]).collect();
        let p = SparsityPattern::from_element_dofs(n, lists.iter().map(|l| l.as_slice())).unwrap();
        assert!(p.nnz() >= ParallelProduct::MIN_PARALLEL_NNZ);
        let values: Vec<f64> = (0..p.nnz())
            .map(|k| ((k * 7919) % 1000) as f64 / 37.0 - 9.0)
            .collect();
        let x: Vec<f64> = (0..n)
            .map(|i| ((i * 104_729) % 997) as f64 / 50.0 - 7.0)
            .collect();
        let mut y0 = vec![0.0; n];
        mul_vec(&p, &values, &x, &mut y0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let mut y1 = vec![f64::NAN; n];
        let blocks = pool.install(|| {
            let mut prod = ParallelProduct::new(&p);
            prod.apply(&p, &values, &x, &mut y1);
            prod.blocks()
        });
        assert_eq!(blocks, 3);
        let scale = y0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in y0.iter().zip(&y1) {
            assert!((a - b).abs() <= 1e-14 * scale, "{a} vs {b}");
        }
        // A small matrix takes the serial path.
        let small =
            SparsityPattern::from_element_dofs(5, [&[0usize, 2][..], &[2, 4, 1][..]]).unwrap();
        assert_eq!(ParallelProduct::new(&small).blocks(), 1);
    }

    #[test]
    fn out_of_range_dof_is_rejected() {
        let e = SparsityPattern::from_element_dofs(3, [&[0usize, 3][..]]).unwrap_err();
        assert!(e.to_string().contains("element 0 refers to dof 3"));
    }
}
