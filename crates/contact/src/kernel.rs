//! The node-to-segment contact element: normal augmented Lagrangian and
//! regularized Coulomb friction for one slave node against one master segment.
//!
//! With the current positions `x_s` (slave), `x_1`, `x_2` (master segment, body on
//! its left), `t = x_2 - x_1`, `l = |t|`, `tau = t / l`, outward normal
//! `n = (tau_y, -tau_x)`:
//!
//! * parametric coordinate `xi = (x_s - x_1) . t / l^2`, gap `g = (x_s - x_1) . n`;
//! * normal pressure `p_N = max(0, lambda_N - eps_N g)` [Pa] (`lambda_N` the
//!   augmented-Lagrangian multiplier, `eps_N` the penalty [Pa/m]);
//! * tangential slip over the step `dg_T = (x_s - X_n) . tau`, where `X_n` is the
//!   master material point the slave was projected on at the last committed state
//!   (`X_n = x_1 + xi_n t` on the same segment: `dg_T = (xi - xi_n) l`);
//! * return mapping: trial `t_tr = t_n - eps_T dg_T`; stick if `|t_tr| <= mu p_N`
//!   (`t_T = t_tr`), slip otherwise (`t_T = mu p_N sign(t_tr)`);
//! * force on the slave `F_s = W (p_N n + t_T tau)` and on the master nodes
//!   `-(1 - xi) F_s`, `-xi F_s`, with `W` [m] the slave node's tributary length times
//!   the pass weight, times a taper that takes the force smoothly to zero over a
//!   margin beyond the segment's ends (`xi < 0` or `xi > 1`).
//!
//! The structural residual gets `-F` (the contact force acts on the bodies) and the
//! tangent `-dF/dx`, computed exactly by forward differentiation ([`crate::dual`]).

use crate::dual::{Dual6, Scalar};

/// Contact status of a slave node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactStatus {
    /// Not in contact.
    #[default]
    Open,
    /// In contact, no relative tangential motion beyond the regularization.
    Stick,
    /// In contact and sliding (also every closed node without friction).
    Slip,
}

impl ContactStatus {
    /// 0 = open, 1 = stick, 2 = slip.
    pub fn code(self) -> u8 {
        match self {
            ContactStatus::Open => 0,
            ContactStatus::Stick => 1,
            ContactStatus::Slip => 2,
        }
    }
    /// True unless open.
    pub fn is_closed(self) -> bool {
        self != ContactStatus::Open
    }
}

/// Where the slave was at the last committed state, for the slip increment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PrevPoint {
    /// On the same master segment at parameter `xi_n`.
    SameSegment(f64),
    /// At this current position of a master material point (another segment, or a
    /// rigid obstacle): treated as fixed within the kernel.
    Fixed([f64; 2]),
    /// No history (first contact without a prior projection): no friction this step.
    None,
}

/// Parameters of one evaluation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct KernelParams {
    pub weight_m: f64,
    pub lambda_pa: f64,
    pub eps_n: f64,
    pub eps_t: f64,
    pub mu: f64,
    pub prev: PrevPoint,
    pub t_prev_pa: f64,
    /// Width of the taper beyond the segment's ends (fraction of its length; 0 = none).
    pub margin: f64,
}

/// What the kernel computes.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct KernelOut {
    pub status: ContactStatus,
    pub gap_m: f64,
    pub xi: f64,
    pub pressure_pa: f64,
    pub traction_pa: f64,
    pub slip_m: f64,
    /// Contact force on (slave, master 1, master 2) [N/m], interleaved x, y.
    pub force: [f64; 6],
}

fn eval<T: Scalar>(x: [T; 6], p: &KernelParams) -> (KernelOut, [T; 6]) {
    let (xs, ys, x1, y1, x2, y2) = (x[0], x[1], x[2], x[3], x[4], x[5]);
    let (tx, ty) = (x2 - x1, y2 - y1);
    let l2 = tx * tx + ty * ty;
    let l = l2.sqrt();
    let (taux, tauy) = (tx / l, ty / l);
    let (nx, ny) = (tauy, -taux);
    let (dx, dy) = (xs - x1, ys - y1);
    let xi = (dx * tx + dy * ty) / l2;
    let g = dx * nx + dy * ny;
    let pn = -(g * p.eps_n) + p.lambda_pa;
    let mut out = KernelOut {
        gap_m: g.val(),
        xi: xi.val(),
        ..Default::default()
    };
    let zero = [T::cst(0.0); 6];
    if pn.val() <= 0.0 {
        return (out, zero);
    }
    let dgt = match p.prev {
        PrevPoint::SameSegment(xin) => Some((xi + (-xin)) * l),
        PrevPoint::Fixed(xp) => Some((xs + (-xp[0])) * taux + (ys + (-xp[1])) * tauy),
        PrevPoint::None => None,
    };
    let (tt, status) = match dgt {
        Some(dgt) if p.mu > 0.0 => {
            let trial = -(dgt * p.eps_t) + p.t_prev_pa;
            let limit = pn * p.mu;
            out.slip_m = dgt.val();
            if trial.val().abs() <= limit.val() {
                (trial, ContactStatus::Stick)
            } else {
                let s = trial.val().signum();
                (limit * s, ContactStatus::Slip)
            }
        }
        _ => (T::cst(0.0), ContactStatus::Slip),
    };
    out.status = status;
    out.pressure_pa = pn.val();
    out.traction_pa = tt.val();
    // beyond the segment's ends the force fades out smoothly over the margin
    // (smoothstep of the distance into it), so that no force jumps when a node leaves
    let taper = if p.margin > 0.0 && (xi.val() < 0.0 || xi.val() > 1.0) {
        let t = if xi.val() < 0.0 {
            (xi + p.margin) / T::cst(p.margin)
        } else {
            (-xi + (1.0 + p.margin)) / T::cst(p.margin)
        };
        if t.val() <= 0.0 {
            return (out, zero);
        }
        t * t * (-(t * 2.0) + 3.0)
    } else {
        T::cst(1.0)
    };
    let w = taper * p.weight_m;
    let fsx = (pn * nx + tt * taux) * w;
    let fsy = (pn * ny + tt * tauy) * w;
    let one_m_xi = -xi + 1.0;
    let f = [
        fsx,
        fsy,
        -(fsx * one_m_xi),
        -(fsy * one_m_xi),
        -(fsx * xi),
        -(fsy * xi),
    ];
    for k in 0..6 {
        out.force[k] = f[k].val();
    }
    (out, f)
}

/// Evaluates the kernel at positions `x = [x_s, y_s, x_1, y_1, x_2, y_2]` [m];
/// with `jacobian`, also `dF/dx` (row-major 6 x 6, `jac[i][j] = dF_i/dx_j`).
pub(crate) fn node_segment(
    x: [f64; 6],
    p: &KernelParams,
    jacobian: Option<&mut [[f64; 6]; 6]>,
) -> KernelOut {
    match jacobian {
        None => eval(x, p).0,
        Some(jac) => {
            let xd: [Dual6; 6] = std::array::from_fn(|k| Dual6::var(x[k], k));
            let (out, f) = eval(xd, p);
            for i in 0..6 {
                jac[i] = f[i].d;
            }
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(prev: PrevPoint, t_prev: f64, mu: f64) -> KernelParams {
        KernelParams {
            weight_m: 0.3,
            lambda_pa: 50.0,
            eps_n: 1e4,
            eps_t: 2e4,
            mu,
            prev,
            t_prev_pa: t_prev,
            margin: 0.05,
        }
    }

    /// The forward-differentiated tangent equals central differences of the force in
    /// every branch (open excluded: zero), on a tilted, stretched segment.
    #[test]
    fn kernel_tangent_matches_finite_differences_in_stick_and_slip() {
        let x0 = [0.43, 0.046, 0.0, 0.0, 1.0, 0.1];
        let cases = [
            (
                params(PrevPoint::SameSegment(0.4305), 3.0, 0.5),
                ContactStatus::Stick,
            ),
            (
                params(PrevPoint::SameSegment(0.2), 0.0, 0.5),
                ContactStatus::Slip,
            ),
            (
                params(PrevPoint::Fixed([0.5, 0.05]), -10.0, 0.3),
                ContactStatus::Slip,
            ),
            (
                params(PrevPoint::Fixed([0.4301, 0.04]), 1.0, 1.0),
                ContactStatus::Stick,
            ),
            (params(PrevPoint::None, 0.0, 1.0), ContactStatus::Slip),
        ];
        // and in the taper beyond the segment's first node
        let mut xt = x0;
        xt[0] = -0.03;
        xt[1] = -0.002;
        let mut all: Vec<_> = cases.into_iter().map(|(p, w)| (x0, p, w)).collect();
        all.push((xt, params(PrevPoint::None, 0.0, 1.0), ContactStatus::Slip));
        all.push((
            xt,
            params(PrevPoint::SameSegment(-0.0298), 0.0, 1.0),
            ContactStatus::Stick,
        ));
        for (x0, p, want) in all {
            let mut jac = [[0.0; 6]; 6];
            let out = node_segment(x0, &p, Some(&mut jac));
            assert_eq!(out.status, want, "{p:?}");
            let h = 1e-7;
            for j in 0..6 {
                let (mut xp, mut xm) = (x0, x0);
                xp[j] += h;
                xm[j] -= h;
                let (fp, fm) = (node_segment(xp, &p, None), node_segment(xm, &p, None));
                assert_eq!(fp.status, want);
                assert_eq!(fm.status, want);
                for i in 0..6 {
                    let fd = (fp.force[i] - fm.force[i]) / (2.0 * h);
                    let scale = jac[i].iter().fold(1.0f64, |a, b| a.max(b.abs()));
                    assert!(
                        (fd - jac[i][j]).abs() <= 1e-6 * scale,
                        "{want:?} dF{i}/dx{j}: fd {fd} vs {}",
                        jac[i][j]
                    );
                }
            }
        }
    }

    #[test]
    fn forces_balance_and_open_node_gives_nothing() {
        let x0 = [0.43, 0.046, 0.0, 0.0, 1.0, 0.1];
        let out = node_segment(x0, &params(PrevPoint::SameSegment(0.2), 0.0, 0.5), None);
        for c in 0..2 {
            let s: f64 = (0..3).map(|k| out.force[2 * k + c]).sum();
            assert!(s.abs() < 1e-12);
        }
        // outside (the outward normal points to -y here), beyond lambda / eps_N
        let far = [0.43, -1.0, 0.0, 0.0, 1.0, 0.1];
        let open = node_segment(far, &params(PrevPoint::None, 0.0, 1.0), None);
        assert_eq!(open.status, ContactStatus::Open);
        assert!(open.force.iter().all(|f| *f == 0.0));
    }
}
