//! Sparse LU on two subdomains and their interface, for two cores.
//!
//! The unknowns are cut in two halves by a scalar key per unknown (e.g. the
//! coordinate of its node along the long axis of the mesh): the first half minus the
//! unknowns coupled to the second half forms subdomain 0, the second half subdomain 1,
//! the removed ones the interface `S`. In that order the matrix is
//!
//! ```text
//!     [ A00   0   A0S ]
//! A = [  0   A11  A1S ]
//!     [ AS0  AS1  ASS ]
//! ```
//!
//! and its block LU needs the two subdomain factorizations (faer, COLAMD, run side by
//! side, one per thread), `W_k = A_kk^{-1} A_kS` (one block solve per subdomain, at
//! factorization time) and the dense Schur complement
//! `Z = ASS - AS0 W_0 - AS1 W_1` (LU with partial pivoting). A solve is then
//!
//! ```text
//! y_k = A_kk^{-1} b_k   (both subdomains at once)
//! x_S = Z^{-1} (b_S - AS0 y_0 - AS1 y_1)
//! x_k = y_k - W_k x_S   (both subdomains at once)
//! ```
//!
//! which is the solution with the factors of `A` (to round-off; pivoting is confined
//! to each block). The back-substitutions, which run on one core in a single
//! factorization ([`crate::SparseLu`]), run on two, and each works on about half the
//! factors; the price is reading `W_k` (`n_k x n_S` values) once per solve.
//! Measured on the 33 813-unknown flow-like benchmark system:
//! `examples/split_lu_study.rs` and `docs/fem-core.md`.
//!
//! With [`FactorPrecision::Single`] the subdomain factors and `W_k` are kept in `f32`
//! (a preconditioner accurate to about `1e-7` relative, as for [`crate::SparseLu`]);
//! the Schur complement and all products with the interface stay in `f64`.

use crate::envelope_lu::EnvelopeLu;
use crate::error::{FemError, Result};
use crate::linsolve::{FactorPrecision, SparseLu};
use crate::sparse::SparsityPattern;
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// The largest interface handled (its dense Schur complement has `n_S^2` entries).
pub const MAX_INTERFACE: usize = 4000;

/// `W_k = A_kk^{-1} A_kS`, column-major `n_k x n_S` (as the block solve leaves it;
/// the solve subtracts four columns at a time from `y_k`, streaming `W_k` once), in
/// the factors' precision.
enum Coupling {
    Double(Vec<f64>),
    Single(Vec<f32>),
}

impl Coupling {
    /// Entry `k` of the column-major storage, widened to `f64`.
    fn get(&self, k: usize) -> f64 {
        match self {
            Coupling::Double(w) => w[k],
            Coupling::Single(w) => w[k] as f64,
        }
    }
}

/// `Factorization::Auto` takes the envelope LU for a block whose envelope has an
/// RMS bandwidth of at most this many unknowns ([`EnvelopeLu::rms_bandwidth`]).
/// Measured (flow Jacobians, 3 fields, two threads, `f32` factors): the [i:] airway
/// (RMS bandwidth about 60) refactors 5 times faster with the envelope LU
/// (28 against 148 ms); a 220 x 50 channel (about 170) 3.1 times slower (418
/// against 135 ms). The ratio grows about as the square of the bandwidth, so the
/// two break even near 110; the limit leaves a margin.
pub const AUTO_MAX_RMS_BANDWIDTH: f64 = 90.0;

/// The factorization of a block (the whole matrix or a subdomain).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Factorization {
    /// faer's sparse LU: COLAMD ordering, partial pivoting ([`SparseLu`]).
    #[default]
    General,
    /// Envelope LU in reverse Cuthill–McKee order, no pivoting ([`EnvelopeLu`]):
    /// far less work on long, thin domains; a breakdown falls back to `General`.
    Envelope,
    /// `Envelope` where the block's envelope is narrow (at most
    /// [`AUTO_MAX_RMS_BANDWIDTH`]), else `General`: decided from the pattern alone,
    /// so the same matrix always gets the same factorization.
    Auto,
}

impl Factorization {
    /// The name [`Factorization::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Factorization::General => "general",
            Factorization::Envelope => "envelope",
            Factorization::Auto => "auto",
        }
    }
    /// Parses "general" / "envelope" / "auto".
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "general" => Ok(Factorization::General),
            "envelope" => Ok(Factorization::Envelope),
            "auto" => Ok(Factorization::Auto),
            o => Err(FemError::InvalidInput(format!(
                "factorization '{o}': expected \"general\", \"envelope\" or \"auto\""
            ))),
        }
    }
}

/// The general LU of `pattern`, factored with `values`: what a factorization that
/// broke down falls back to (`sequential` for a subdomain, whose sibling runs beside it).
fn general_lu(
    pattern: &Arc<SparsityPattern>,
    precision: FactorPrecision,
    values: &[f64],
    sequential: bool,
) -> Result<SparseLu> {
    let mut lu = SparseLu::with_precision(pattern.clone(), precision)?;
    lu.set_sequential(sequential);
    lu.factorize(values)?;
    Ok(lu)
}

/// One block's factors: [`Factorization::General`] or [`Factorization::Envelope`].
pub enum BlockLu {
    General(Box<SparseLu>),
    Envelope(Box<EnvelopeLu>),
}

impl BlockLu {
    /// Analyses `pattern` for the chosen factorization.
    pub fn new(
        pattern: Arc<SparsityPattern>,
        precision: FactorPrecision,
        kind: Factorization,
    ) -> Result<Self> {
        Ok(match kind {
            Factorization::General => {
                BlockLu::General(Box::new(SparseLu::with_precision(pattern, precision)?))
            }
            Factorization::Envelope => {
                BlockLu::Envelope(Box::new(EnvelopeLu::new(pattern, precision)?))
            }
            Factorization::Auto => {
                let envelope = EnvelopeLu::new(pattern.clone(), precision)?;
                if envelope.rms_bandwidth() <= AUTO_MAX_RMS_BANDWIDTH {
                    BlockLu::Envelope(Box::new(envelope))
                } else {
                    BlockLu::General(Box::new(SparseLu::with_precision(pattern, precision)?))
                }
            }
        })
    }
    /// Which factorization this is (`General` or `Envelope`, never `Auto`).
    pub fn kind(&self) -> Factorization {
        match self {
            BlockLu::General(_) => Factorization::General,
            BlockLu::Envelope(_) => Factorization::Envelope,
        }
    }
    /// Numeric factorization. An envelope LU that breaks down (a pivot too small
    /// without row exchanges) is replaced by the general LU, for this and all later
    /// factorizations.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        match self {
            BlockLu::General(lu) => lu.factorize(values),
            BlockLu::Envelope(lu) => match lu.factorize(values) {
                Ok(()) => Ok(()),
                Err(FemError::LinearSolver(_)) => {
                    let general = general_lu(lu.pattern(), lu.precision(), values, true)?;
                    *self = BlockLu::General(Box::new(general));
                    Ok(())
                }
                Err(e) => Err(e),
            },
        }
    }
    /// Solves in place with the current factors.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        match self {
            BlockLu::General(lu) => lu.solve_in_place(rhs),
            BlockLu::Envelope(lu) => lu.solve_in_place(rhs),
        }
    }
    fn solve_columns_in_place(&mut self, rhs: &mut [f64], ncols: usize) -> Result<()> {
        match self {
            BlockLu::General(lu) => lu.solve_columns_in_place(rhs, ncols),
            BlockLu::Envelope(lu) => lu.solve_columns_in_place(rhs, ncols),
        }
    }
}

struct Subdomain {
    /// Global unknowns, sorted.
    dofs: Vec<usize>,
    lu: BlockLu,
    /// Positions in the global values of the entries of `A_kk` (its pattern's order).
    sub_positions: Vec<usize>,
    sub_values: Vec<f64>,
    /// Entries of `A_kS`: (local row, interface column, global position).
    to_interface: Vec<(usize, usize, usize)>,
    /// Entries of `A_Sk`: (interface row, local column, global position).
    from_interface: Vec<(usize, usize, usize)>,
    /// Values of `A_Sk` at the last factorization (the solve uses the factored matrix).
    from_values: Vec<f64>,
    w: Coupling,
    /// Work vector of length `n_k`.
    y: Vec<f64>,
}

/// Two-subdomain block LU (see the module documentation).
pub struct SplitLu {
    pattern: Arc<SparsityPattern>,
    sub: [Subdomain; 2],
    /// Global unknowns of the interface, sorted.
    interface: Vec<usize>,
    /// Entries of `ASS`: (interface row, interface column, global position).
    interface_entries: Vec<(usize, usize, usize)>,
    schur: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    precision: FactorPrecision,
    factorized: bool,
}

impl SplitLu {
    /// Cuts the unknowns of `pattern` at the median of `key` (one finite value per
    /// unknown; unknowns with equal keys stay together) and analyses both subdomains. Fails if the cut leaves a subdomain
    /// empty or an interface larger than [`MAX_INTERFACE`].
    pub fn new(
        pattern: Arc<SparsityPattern>,
        key: &[f64],
        precision: FactorPrecision,
    ) -> Result<Self> {
        Self::with_factorization(pattern, key, precision, Factorization::General)
    }

    /// [`SplitLu::new`] with the subdomains factored by `kind`.
    pub fn with_factorization(
        pattern: Arc<SparsityPattern>,
        key: &[f64],
        precision: FactorPrecision,
        kind: Factorization,
    ) -> Result<Self> {
        let n = pattern.n();
        if key.len() != n {
            return Err(FemError::InvalidInput(format!(
                "split LU: {} keys for {n} unknowns",
                key.len()
            )));
        }
        if let Some(i) = key.iter().position(|k| !k.is_finite()) {
            return Err(FemError::InvalidInput(format!(
                "split LU: key of unknown {i} is not finite ({})",
                key[i]
            )));
        }
        // Side 0: the keys below the median key (equal keys, e.g. the unknowns of one
        // node, stay on one side); all of them if that is empty.
        let mut sorted = key.to_vec();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[n / 2];
        let below = key.iter().filter(|&&k| k < median).count();
        let side: Vec<u8> = key
            .iter()
            .map(|&k| u8::from(!(k < median || (below == 0 && k <= median))))
            .collect();
        // Unknowns of side 0 coupled (in either direction) to side 1 form the interface.
        const S: u8 = 2;
        let mut role = side.clone();
        let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
        for j in 0..n {
            for &i in &ri[cp[j]..cp[j + 1]] {
                if side[i] != side[j] {
                    let on0 = if side[i] == 0 { i } else { j };
                    role[on0] = S;
                }
            }
        }
        let mut local = vec![0usize; n];
        let mut lists: [Vec<usize>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for d in 0..n {
            let r = role[d] as usize;
            local[d] = lists[r].len();
            lists[r].push(d);
        }
        let [d0, d1, interface] = lists;
        if d0.is_empty() || d1.is_empty() {
            return Err(FemError::InvalidInput(format!(
                "split LU: the cut at the median key leaves subdomains of {} and {} unknowns \
                 (interface {}); the matrix does not split in two",
                d0.len(),
                d1.len(),
                interface.len()
            )));
        }
        if interface.len() > MAX_INTERFACE {
            return Err(FemError::InvalidInput(format!(
                "split LU: interface of {} unknowns (at most {MAX_INTERFACE})",
                interface.len()
            )));
        }
        let ns = interface.len();
        let mut to_if: [Vec<(usize, usize, usize)>; 2] = [Vec::new(), Vec::new()];
        let mut from_if: [Vec<(usize, usize, usize)>; 2] = [Vec::new(), Vec::new()];
        let mut interface_entries = Vec::new();
        for j in 0..n {
            for (pos, &i) in (cp[j]..cp[j + 1]).zip(&ri[cp[j]..cp[j + 1]]) {
                match (role[i], role[j]) {
                    (S, S) => interface_entries.push((local[i], local[j], pos)),
                    (k, S) => to_if[k as usize].push((local[i], local[j], pos)),
                    (S, k) => from_if[k as usize].push((local[i], local[j], pos)),
                    (a, b) if a != b => {
                        return Err(FemError::InvalidInput(format!(
                            "split LU: entry ({i}, {j}) couples the two subdomains"
                        )))
                    }
                    _ => {}
                }
            }
        }
        let make = |dofs: Vec<usize>,
                    to_interface: Vec<(usize, usize, usize)>,
                    from_interface: Vec<(usize, usize, usize)>|
         -> Result<Subdomain> {
            let (p, sub_positions) = pattern.submatrix(&dofs);
            let mut lu = BlockLu::new(Arc::new(p), precision, kind)?;
            if let BlockLu::General(lu) = &mut lu {
                lu.set_sequential(true);
            }
            let nk = dofs.len();
            Ok(Subdomain {
                sub_values: vec![0.0; sub_positions.len()],
                sub_positions,
                from_values: vec![0.0; from_interface.len()],
                to_interface,
                from_interface,
                w: match precision {
                    FactorPrecision::Double => Coupling::Double(vec![0.0; nk * ns]),
                    FactorPrecision::Single => Coupling::Single(vec![0.0; nk * ns]),
                },
                y: vec![0.0; nk],
                dofs,
                lu,
            })
        };
        let [t0, t1] = to_if;
        let [f0, f1] = from_if;
        let (s0, s1) = rayon::join(|| make(d0, t0, f0), || make(d1, t1, f1));
        Ok(SplitLu {
            pattern,
            sub: [s0?, s1?],
            interface,
            interface_entries,
            schur: None,
            precision,
            factorized: false,
        })
    }

    /// Number of unknowns of subdomain 0, subdomain 1 and the interface.
    pub fn sizes(&self) -> [usize; 3] {
        [
            self.sub[0].dofs.len(),
            self.sub[1].dofs.len(),
            self.interface.len(),
        ]
    }

    /// The precision of the subdomain factors.
    pub fn precision(&self) -> FactorPrecision {
        self.precision
    }

    /// The pattern this solver was built for.
    pub fn pattern(&self) -> &Arc<SparsityPattern> {
        &self.pattern
    }

    /// Numeric factorization of the matrix with `values` on the pattern.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.pattern.nnz() {
            return Err(FemError::InvalidInput(format!(
                "{} matrix values given for a pattern of {} entries",
                values.len(),
                self.pattern.nnz()
            )));
        }
        self.factorized = false;
        let ns = self.interface.len();
        let [a, b] = &mut self.sub;
        let (ra, rb) = rayon::join(
            || factor_subdomain(a, values, ns),
            || factor_subdomain(b, values, ns),
        );
        ra?;
        rb?;
        // Z = ASS - sum_k AS_k W_k.
        let mut z = DMatrix::<f64>::zeros(ns, ns);
        for &(r, c, pos) in &self.interface_entries {
            z[(r, c)] += values[pos];
        }
        for s in &self.sub {
            let nk = s.dofs.len();
            for (&(r, c, _), &v) in s.from_interface.iter().zip(&s.from_values) {
                for j in 0..ns {
                    z[(r, j)] -= v * s.w.get(j * nk + c);
                }
            }
        }
        if let Some((i, _)) = z.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FemError::LinearSolver(format!(
                "split LU: interface Schur complement entry {i} is not finite"
            )));
        }
        let lu = z.lu();
        if !lu.is_invertible() {
            return Err(FemError::LinearSolver(
                "split LU: the interface Schur complement is singular (singular matrix?)".into(),
            ));
        }
        self.schur = Some(lu);
        self.factorized = true;
        Ok(())
    }

    /// Solves `A x = b` in place with the current factors.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        if !self.factorized {
            return Err(FemError::LinearSolver(
                "solve called before a successful factorization".into(),
            ));
        }
        let n = self.pattern.n();
        if rhs.len() != n {
            return Err(FemError::InvalidInput(format!(
                "right-hand side of length {} for a system of {} unknowns",
                rhs.len(),
                n
            )));
        }
        let [a, b] = &mut self.sub;
        let rhs_ref: &[f64] = rhs;
        let (ra, rb) = rayon::join(|| interior_solve(a, rhs_ref), || interior_solve(b, rhs_ref));
        ra?;
        rb?;
        let ns = self.interface.len();
        let mut g = DVector::<f64>::from_iterator(ns, self.interface.iter().map(|&d| rhs[d]));
        for s in &self.sub {
            for (&(r, c, _), &v) in s.from_interface.iter().zip(&s.from_values) {
                g[r] -= v * s.y[c];
            }
        }
        let schur = self.schur.as_ref().expect("factorized above");
        if !schur.solve_mut(&mut g) {
            return Err(FemError::LinearSolver(
                "split LU: the interface Schur complement is singular".into(),
            ));
        }
        let xs = g.as_slice();
        let [a, b] = &mut self.sub;
        rayon::join(|| back_substitute(a, xs), || back_substitute(b, xs));
        for s in &self.sub {
            for (&d, &v) in s.dofs.iter().zip(&s.y) {
                rhs[d] = v;
            }
        }
        for (&d, &v) in self.interface.iter().zip(xs) {
            rhs[d] = v;
        }
        if let Some(k) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(FemError::LinearSolver(format!(
                "solution component {k} is not finite: the matrix is singular or nearly so"
            )));
        }
        Ok(())
    }
}

/// Factors `A_kk` and forms `W_k = A_kk^{-1} A_kS`.
fn factor_subdomain(s: &mut Subdomain, values: &[f64], ns: usize) -> Result<()> {
    for (v, &p) in s.sub_values.iter_mut().zip(&s.sub_positions) {
        *v = values[p];
    }
    s.lu.factorize(&s.sub_values)?;
    for (v, &(_, _, p)) in s.from_values.iter_mut().zip(&s.from_interface) {
        *v = values[p];
    }
    let nk = s.dofs.len();
    let to_interface = &s.to_interface;
    let fill = |w: &mut [f64]| {
        w.fill(0.0);
        for &(r, c, p) in to_interface {
            w[c * nk + r] = values[p];
        }
    };
    match &mut s.w {
        // Double: the block solve runs in the kept storage (no copy, no allocation).
        Coupling::Double(w) => {
            fill(w);
            s.lu.solve_columns_in_place(w, ns)?;
        }
        Coupling::Single(w32) => {
            let mut w = vec![0.0; nk * ns];
            fill(&mut w);
            s.lu.solve_columns_in_place(&mut w, ns)?;
            for (d, &v) in w32.iter_mut().zip(&w) {
                *d = v as f32;
            }
        }
    }
    Ok(())
}

/// `y_k = A_kk^{-1} b_k`.
fn interior_solve(s: &mut Subdomain, rhs: &[f64]) -> Result<()> {
    for (y, &d) in s.y.iter_mut().zip(&s.dofs) {
        *y = rhs[d];
    }
    s.lu.solve_in_place(&mut s.y)
}

/// `x_k = y_k - W_k x_S`.
fn back_substitute(s: &mut Subdomain, xs: &[f64]) {
    match &s.w {
        Coupling::Double(w) => subtract_columns(w, xs, &mut s.y),
        Coupling::Single(w) => subtract_columns(w, xs, &mut s.y),
    }
}

/// A storage precision of `W_k`.
trait Widen: Copy {
    fn widen(self) -> f64;
}

impl Widen for f64 {
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
}

impl Widen for f32 {
    #[inline(always)]
    fn widen(self) -> f64 {
        self as f64
    }
}

/// `y -= W x` for a column-major `W` (`y.len()` rows, `x.len()` columns), with AVX2
/// where the processor has it (the same operations in the same order either way, so
/// the same result bit for bit: no fused multiply-adds).
fn subtract_columns<T: Widen>(w: &[T], x: &[f64], y: &mut [f64]) {
    debug_assert_eq!(w.len(), x.len() * y.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2 (checked above).
        unsafe { subtract_columns_avx2(w, x, y) };
        return;
    }
    subtract_columns_generic(w, x, y);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn subtract_columns_avx2<T: Widen>(w: &[T], x: &[f64], y: &mut [f64]) {
    subtract_columns_generic(w, x, y);
}

/// Four columns per pass over `y` (a quarter of the passes of one at a time; the
/// inner loop over rows vectorizes).
#[inline(always)]
fn subtract_columns_generic<T: Widen>(w: &[T], x: &[f64], y: &mut [f64]) {
    let nk = y.len();
    if nk == 0 {
        return;
    }
    let mut cols = w.chunks_exact(4 * nk);
    let mut xs = x.chunks_exact(4);
    for (block, xb) in (&mut cols).zip(&mut xs) {
        let (c0, rest) = block.split_at(nk);
        let (c1, rest) = rest.split_at(nk);
        let (c2, c3) = rest.split_at(nk);
        let (x0, x1, x2, x3) = (xb[0], xb[1], xb[2], xb[3]);
        for ((((y, a), b), c), d) in y.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
            *y -= a.widen() * x0 + b.widen() * x1 + c.widen() * x2 + d.widen() * x3;
        }
    }
    for (col, &xj) in cols.remainder().chunks_exact(nk).zip(xs.remainder()) {
        for (y, a) in y.iter_mut().zip(col) {
            *y -= a.widen() * xj;
        }
    }
}

/// A sparse LU of the whole matrix ([`SparseLu`]) or split in two subdomains
/// ([`SplitLu`]), chosen at construction; one interface for the solvers that use it.
pub enum AnyLu {
    /// One factorization.
    Whole(Box<BlockLu>),
    /// Two subdomains and their interface.
    Split(Box<SplitLu>),
}

/// Systems with fewer unknowns are not split (the interface work does not pay).
pub const MIN_SPLIT_UNKNOWNS: usize = 20_000;

impl AnyLu {
    /// A split LU when `key` is given, the system has at least
    /// [`MIN_SPLIT_UNKNOWNS`] unknowns, Rayon has more than one thread and the cut
    /// at the median key succeeds; otherwise one factorization.
    pub fn new(
        pattern: Arc<SparsityPattern>,
        precision: FactorPrecision,
        key: Option<&[f64]>,
    ) -> Result<Self> {
        Self::with_factorization(pattern, precision, key, Factorization::General)
    }

    /// [`AnyLu::new`] with the blocks factored by `kind`.
    pub fn with_factorization(
        pattern: Arc<SparsityPattern>,
        precision: FactorPrecision,
        key: Option<&[f64]>,
        kind: Factorization,
    ) -> Result<Self> {
        if let Some(key) = key {
            if pattern.n() >= MIN_SPLIT_UNKNOWNS && rayon::current_num_threads() > 1 {
                if let Ok(s) = SplitLu::with_factorization(pattern.clone(), key, precision, kind) {
                    return Ok(AnyLu::Split(Box::new(s)));
                }
            }
        }
        Ok(AnyLu::Whole(Box::new(BlockLu::new(
            pattern, precision, kind,
        )?)))
    }

    /// The factorization of the blocks (of subdomain 0 for a split one; `Auto`
    /// resolved): an envelope LU that broke down reports `General` from then on.
    pub fn factorization(&self) -> Factorization {
        match self {
            AnyLu::Whole(lu) => lu.kind(),
            AnyLu::Split(s) => s.sub[0].lu.kind(),
        }
    }

    /// True for the two-subdomain factorization.
    pub fn is_split(&self) -> bool {
        matches!(self, AnyLu::Split(_))
    }

    /// Replaces a split factorization by one of the whole matrix (no factors until the
    /// next [`AnyLu::factorize`]), as a split that met a singular block does: for a
    /// solver restored from a checkpoint written after that fallback.
    pub fn make_whole(&mut self) -> Result<()> {
        if let AnyLu::Split(s) = self {
            let lu = SparseLu::with_precision(s.pattern().clone(), s.precision())?;
            *self = AnyLu::Whole(Box::new(BlockLu::General(Box::new(lu))));
        }
        Ok(())
    }

    /// Numeric factorization. A split factorization whose subdomain or interface
    /// block is singular (the whole matrix may not be) is replaced by one
    /// factorization of the whole matrix, for this and all later calls.
    pub fn factorize(&mut self, values: &[f64]) -> Result<()> {
        match self {
            AnyLu::Whole(lu) => lu.factorize(values),
            AnyLu::Split(s) => match s.factorize(values) {
                Ok(()) => Ok(()),
                Err(FemError::LinearSolver(_)) => {
                    let lu = general_lu(s.pattern(), s.precision(), values, false)?;
                    *self = AnyLu::Whole(Box::new(BlockLu::General(Box::new(lu))));
                    Ok(())
                }
                Err(e) => Err(e),
            },
        }
    }

    /// Solves `A x = b` in place with the current factors.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<()> {
        match self {
            AnyLu::Whole(lu) => lu.solve_in_place(rhs),
            AnyLu::Split(s) => s.solve_in_place(rhs),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pattern of `nx x ny` quads with `d` unknowns per node.
    fn grid_pattern(nx: usize, ny: usize, d: usize) -> Arc<SparsityPattern> {
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        let lists: Vec<Vec<usize>> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| {
                [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]
                    .iter()
                    .flat_map(|&v| (0..d).map(move |c| v * d + c))
                    .collect()
            })
            .collect();
        let n = (nx + 1) * (ny + 1) * d;
        Arc::new(SparsityPattern::from_element_dofs(n, lists.iter().map(|l| l.as_slice())).unwrap())
    }

    /// `Auto` takes the envelope LU on a long strip (about 21 unknowns wide) and
    /// the general one on a square (about 180), whole and split; names parse.
    #[test]
    fn auto_chooses_the_envelope_on_thin_domains_only() {
        for (nx, ny, want) in [
            (300, 6, Factorization::Envelope),
            (60, 60, Factorization::General),
        ] {
            let p = grid_pattern(nx, ny, 3);
            let lu = BlockLu::new(p.clone(), FactorPrecision::Single, Factorization::Auto).unwrap();
            assert_eq!(lu.kind(), want, "{nx} x {ny}");
            // The key: the node's x (3 unknowns per node).
            let key: Vec<f64> = (0..p.n()).map(|k| ((k / 3) % (nx + 1)) as f64).collect();
            let split =
                SplitLu::with_factorization(p, &key, FactorPrecision::Single, Factorization::Auto)
                    .unwrap();
            assert!(
                split.sub.iter().all(|s| s.lu.kind() == want),
                "{nx} x {ny} split"
            );
        }
        for f in [
            Factorization::General,
            Factorization::Envelope,
            Factorization::Auto,
        ] {
            assert_eq!(Factorization::parse(f.name()).unwrap(), f);
        }
        assert!(Factorization::parse("band")
            .unwrap_err()
            .to_string()
            .contains("'band'"));
    }

    /// The blocked kernel (and its AVX2 build, where the processor has it) against the
    /// textbook column-by-column loop, for column counts that are and are not
    /// multiples of the block of four, in both storage precisions.
    #[test]
    fn subtract_columns_matches_the_plain_product() {
        for (nk, ns) in [(1usize, 1usize), (7, 3), (13, 4), (37, 9), (64, 17)] {
            let w: Vec<f64> = (0..nk * ns)
                .map(|k| ((k * 7919 % 1013) as f64 - 500.0) * 1e-3)
                .collect();
            let w32: Vec<f32> = w.iter().map(|&v| v as f32).collect();
            let x: Vec<f64> = (0..ns).map(|j| (j as f64 + 0.5).sin()).collect();
            let y0: Vec<f64> = (0..nk).map(|i| i as f64 * 0.25).collect();
            let plain = |w: &dyn Fn(usize) -> f64| -> Vec<f64> {
                let mut y = y0.clone();
                for j in 0..ns {
                    for (i, yi) in y.iter_mut().enumerate() {
                        *yi -= w(j * nk + i) * x[j];
                    }
                }
                y
            };
            let (r64, r32) = (plain(&|k| w[k]), plain(&|k| w32[k] as f64));
            let mut y = y0.clone();
            subtract_columns(&w, &x, &mut y);
            let mut g = y0.clone();
            subtract_columns_generic(&w, &x, &mut g);
            assert_eq!(y, g, "dispatched and generic kernels differ ({nk} x {ns})");
            let mut y32 = y0.clone();
            subtract_columns(&w32, &x, &mut y32);
            for (a, b) in y.iter().zip(&r64).chain(y32.iter().zip(&r32)) {
                assert!(
                    (a - b).abs() <= 1e-13 * (1.0 + b.abs()),
                    "{a} vs {b} ({nk} x {ns})"
                );
            }
        }
    }
}
