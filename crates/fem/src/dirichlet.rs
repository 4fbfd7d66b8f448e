//! Dirichlet conditions imposed on an assembled system without touching its pattern.
//!
//! For constrained dofs `c` with values `g`, the system `A x = b` becomes
//! `b_f -= A_fc g`, row and column `c` zeroed, `A_cc = d_c`, `b_c = d_c g_c`,
//! where `d_c` is the original diagonal (or 1 if it was zero), so symmetry and
//! the scale of the matrix are kept. The entries to touch are found once.

use crate::error::{FemError, Result};
use crate::sparse::SparsityPattern;

/// A set of constrained dofs on a fixed pattern, with precomputed positions.
#[derive(Debug, Clone)]
pub struct DirichletBc {
    dofs: Vec<usize>,
    is_constrained: Vec<bool>,
    /// CSC positions of row `c` entries outside column `c`, per constrained dof.
    row_positions: Vec<Vec<usize>>,
    diag_positions: Vec<usize>,
}

impl DirichletBc {
    /// Constrains the (deduplicated) `dofs` of a system with `pattern`.
    pub fn new(pattern: &SparsityPattern, dofs: &[usize]) -> Result<Self> {
        let n = pattern.n();
        let mut d = dofs.to_vec();
        d.sort_unstable();
        d.dedup();
        if let Some(&bad) = d.iter().find(|&&x| x >= n) {
            return Err(FemError::InvalidInput(format!(
                "constrained dof {bad} out of range (system has {n} dofs)"
            )));
        }
        let mut is_constrained = vec![false; n];
        let mut index_of = vec![usize::MAX; n];
        for (k, &c) in d.iter().enumerate() {
            is_constrained[c] = true;
            index_of[c] = k;
        }
        let mut row_positions = vec![Vec::new(); d.len()];
        let mut diag_positions = vec![usize::MAX; d.len()];
        let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
        for j in 0..n {
            for p in cp[j]..cp[j + 1] {
                let r = ri[p];
                if is_constrained[r] {
                    if r == j {
                        diag_positions[index_of[r]] = p;
                    } else {
                        row_positions[index_of[r]].push(p);
                    }
                }
            }
        }
        Ok(DirichletBc {
            dofs: d,
            is_constrained,
            row_positions,
            diag_positions,
        })
    }

    /// The constrained dofs, sorted.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs
    }
    /// True if `dof` is constrained.
    pub fn is_constrained(&self, dof: usize) -> bool {
        self.is_constrained[dof]
    }
    /// The unconstrained dofs, sorted.
    pub fn free_dofs(&self) -> Vec<usize> {
        (0..self.is_constrained.len())
            .filter(|&i| !self.is_constrained[i])
            .collect()
    }

    /// Imposes `x_c = values[k]` for the k-th constrained dof on `(matrix, rhs)`.
    /// `values` may be `None` for homogeneous conditions (Newton increments).
    pub fn apply(
        &self,
        pattern: &SparsityPattern,
        matrix: &mut [f64],
        rhs: Option<&mut [f64]>,
        values: Option<&[f64]>,
    ) {
        let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
        let mut rhs = rhs;
        // Column elimination: b_f -= A_fc g.
        if let (Some(b), Some(g)) = (rhs.as_deref_mut(), values) {
            for (k, &c) in self.dofs.iter().enumerate() {
                if g[k] != 0.0 {
                    for p in cp[c]..cp[c + 1] {
                        let r = ri[p];
                        if !self.is_constrained[r] {
                            b[r] -= matrix[p] * g[k];
                        }
                    }
                }
            }
        }
        for (k, &c) in self.dofs.iter().enumerate() {
            for p in cp[c]..cp[c + 1] {
                if ri[p] != c {
                    matrix[p] = 0.0;
                }
            }
            for &p in &self.row_positions[k] {
                matrix[p] = 0.0;
            }
            let dp = self.diag_positions[k];
            let d = if matrix[dp] != 0.0 {
                matrix[dp].abs()
            } else {
                1.0
            };
            matrix[dp] = d;
            if let Some(b) = rhs.as_deref_mut() {
                b[c] = d * values.map_or(0.0, |g| g[k]);
            }
        }
    }

    /// Sets the constrained entries of a vector (e.g. a residual) to zero.
    pub fn zero_constrained(&self, v: &mut [f64]) {
        for &c in &self.dofs {
            v[c] = 0.0;
        }
    }
}
