//! Boundary loads on a solid: follower pressure, dead tractions, nodal forces.
//!
//! Loads act per unit depth (plane strain): pressures and tractions in Pa give
//! forces in N/m. On a straight two-node edge with current end points `x_1`, `x_2`
//! the pressure `p` (positive pushes into the body) acts against the current outward
//! normal: `f = -p int N_a n ds`, and since `n ds = R (x_2 - x_1) dxi / 2` with the
//! rotation `R (a, b) = (b, -a)`, each node receives `f_a = -(p/2) R (x_2 - x_1)`:
//! exactly linear in the displacements, so its tangent `d f / d u` is a constant
//! skew pattern (not symmetric on an open surface). A dead traction `t` [Pa] acts on
//! the reference length: `f_a = t L_0 / 2`. Nodal forces [N/m] are handed in from
//! outside (the fluid) as a full dof vector.

/// A pressure on the edges of one tag, following the deformed surface.
#[derive(Debug, Clone)]
pub struct PressureLoad {
    /// Tag name (for messages).
    pub tag: String,
    /// Edges, nodes oriented with the body on the left.
    pub edges: Vec<[usize; 2]>,
    /// Pressure [Pa]; positive pushes into the body.
    pub pressure_pa: f64,
}

/// A traction on the edges of one tag, fixed in direction and per reference length.
#[derive(Debug, Clone)]
pub struct TractionLoad {
    pub tag: String,
    pub edges: Vec<[usize; 2]>,
    /// Traction vector [Pa] (force per reference area).
    pub traction_pa: [f64; 2],
}

/// Adds the nodal forces `f` [N/m] of a pressure `p` on the edge with current end points
/// `x1`, `x2` (body on the left), in the order `[f_1x, f_1y, f_2x, f_2y]`.
#[inline]
pub fn pressure_edge_force(p: f64, x1: [f64; 2], x2: [f64; 2]) -> [f64; 4] {
    let d = [x2[0] - x1[0], x2[1] - x1[1]];
    let f = [-0.5 * p * d[1], 0.5 * p * d[0]];
    [f[0], f[1], f[0], f[1]]
}

/// `d f / d x` of [`pressure_edge_force`], row-major 4 x 4 in the dof order
/// `[x_1, y_1, x_2, y_2]` (equal to `d f / d u`).
#[inline]
pub fn pressure_edge_tangent(p: f64) -> [[f64; 4]; 4] {
    let h = 0.5 * p;
    // f_x = -h (y2 - y1), f_y = h (x2 - x1), the same on both nodes.
    let rx = [0.0, h, 0.0, -h];
    let ry = [-h, 0.0, h, 0.0];
    [rx, ry, rx, ry]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_on_closed_square_has_zero_resultant_and_matches_fd_tangent() {
        let pts = [[0.0, 0.0], [1.0, 0.1], [1.1, 1.0], [0.0, 0.9]];
        let mut total = [0.0; 2];
        for e in 0..4 {
            let f = pressure_edge_force(3.0, pts[e], pts[(e + 1) % 4]);
            total[0] += f[0] + f[2];
            total[1] += f[1] + f[3];
        }
        assert!(total[0].abs() < 1e-14 && total[1].abs() < 1e-14);
        // Tangent by central differences (exact for a linear map).
        let (x1, x2) = ([0.2, 0.1], [1.3, 0.7]);
        let t = pressure_edge_tangent(2.0);
        for d in 0..4 {
            let h = 1e-3;
            let mut xp = [x1[0], x1[1], x2[0], x2[1]];
            let mut xm = xp;
            xp[d] += h;
            xm[d] -= h;
            let fp = pressure_edge_force(2.0, [xp[0], xp[1]], [xp[2], xp[3]]);
            let fm = pressure_edge_force(2.0, [xm[0], xm[1]], [xm[2], xm[3]]);
            for r in 0..4 {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                assert!((fd - t[r][d]).abs() < 1e-12, "row {r} col {d}");
            }
        }
    }
}
