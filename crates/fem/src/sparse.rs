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
    fn out_of_range_dof_is_rejected() {
        let e = SparsityPattern::from_element_dofs(3, [&[0usize, 3][..]]).unwrap_err();
        assert!(e.to_string().contains("element 0 refers to dof 3"));
    }
}
