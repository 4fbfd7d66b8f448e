//! The M5 vocal-fold outline (Scherer et al. 2001, JASA 109:1616) with exact
//! tangency, and its inner offsets that bound the tissue layers.
//!
//! Coordinates: `x` medial-positive (the left fold lies at `x <= -g`, `g` the half
//! glottal gap), `y` along the flow, `y = 0` on the superior surface. With
//! `p = psi / 2`, `n = (cos p, -sin p)`, `t = (-sin p, -cos p)`,
//! `R_psi = R_o / (1 - sin p)`:
//!
//! ```text
//! G = (-g - R_psi, -R_psi);  B = (G.x, 0);  C = G + R_psi n          exit arc B -> C about G
//! s = (C.y + T + R_L sin p) / cos p;  D = C + s t;  H = D - R_L n     medial wall, entrance arc about H
//! E = H + R_L (sin theta, -cos theta)                                 inferior line at theta, laterally
//! ```
//!
//! The outline is traversed from the lateral end of the inferior surface `K0`
//! through `E, D, C, B` to the lateral end of the superior surface `K5`, so the fold
//! lies on its left. An inner offset at distance `d` is the boundary of the set of
//! tissue points at least `d` from the outline: lines shift by `d` along their inner
//! normal, arcs shrink to radius `R - d`, and an arc with `R <= d` disappears, its
//! neighbours meeting in a corner. These offsets are exact, so every layer has its
//! nominal thickness everywhere.

use crate::error::{PhonationError, Result};
use crate::geom::{Curve, Seg};

/// Parameters of one M5 fold (SI units: metres and radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct M5Params {
    /// Medial (vertical) thickness `T` of the fold, m (3 mm in M5).
    pub medial_thickness_m: f64,
    /// Exit (superior) radius `R_o`, m (0.987 mm).
    pub exit_radius_m: f64,
    /// Glottal angle `psi`, rad (0 rectangular, > 0 convergent).
    pub glottal_angle_rad: f64,
    /// Angle `theta` of the inferior surface below horizontal, rad (40 deg).
    pub inferior_angle_rad: f64,
    /// Mediolateral depth `D_VF` from the medial-most point to the clamped lateral end, m.
    pub depth_m: f64,
    /// Half of the glottal gap: the medial-most point lies at `x = -g`, m.
    pub half_gap_m: f64,
}

impl Default for M5Params {
    /// The paper's fold (Table 1 and docs/references.md R2): T = 3 mm, R_o = 0.987 mm,
    /// psi = 0, theta = 40 deg, D_VF = 9 mm, glottal gap 0.2 mm.
    fn default() -> Self {
        M5Params {
            medial_thickness_m: 3.0e-3,
            exit_radius_m: 0.987e-3,
            glottal_angle_rad: 0.0,
            inferior_angle_rad: 40f64.to_radians(),
            depth_m: 9.0e-3,
            half_gap_m: 0.1e-3,
        }
    }
}

/// The key points of the outline and its five pieces.
#[derive(Debug, Clone, PartialEq)]
pub struct M5Outline {
    pub params: M5Params,
    /// Centre of the exit arc.
    pub g_center: [f64; 2],
    /// Centre of the entrance arc.
    pub h_center: [f64; 2],
    /// Lateral end of the inferior surface (on `x = x_lateral`).
    pub k0: [f64; 2],
    /// Start of the entrance arc (end of the inferior line).
    pub e: [f64; 2],
    /// Bottom of the medial wall.
    pub d: [f64; 2],
    /// Top of the medial wall.
    pub c: [f64; 2],
    /// End of the exit arc on the superior surface.
    pub b: [f64; 2],
    /// Lateral end of the superior surface.
    pub k5: [f64; 2],
    /// Abscissa of the clamped lateral end, m.
    pub x_lateral: f64,
    /// Exit radius corrected for the glottal angle, `R_psi`, m.
    pub r_psi: f64,
    /// Entrance radius `R_L = T / 2`, m.
    pub r_l: f64,
}

/// The three sections of an outline or offset curve that the meshers treat alike:
/// inferior (lateral end to the middle of the entrance arc), medial (the second half
/// of the entrance arc, the medial wall, the first half of the exit arc), superior
/// (middle of the exit arc to the lateral end).
#[derive(Debug, Clone, PartialEq)]
pub struct Sections {
    pub inferior: Curve,
    pub medial: Curve,
    pub superior: Curve,
}

impl Sections {
    /// The whole curve.
    pub fn whole(&self) -> Curve {
        let mut segs = self.inferior.segs.clone();
        segs.extend(self.medial.segs.iter().copied());
        segs.extend(self.superior.segs.iter().copied());
        Curve::new(segs)
    }
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}
fn scale(a: [f64; 2], s: f64) -> [f64; 2] {
    [a[0] * s, a[1] * s]
}

/// Intersection of the lines through `p` along `u` and through `q` along `v`.
fn intersect(p: [f64; 2], u: [f64; 2], q: [f64; 2], v: [f64; 2]) -> Option<[f64; 2]> {
    let det = u[0] * (-v[1]) - u[1] * (-v[0]);
    if det.abs() < 1e-14 {
        return None;
    }
    let r = [q[0] - p[0], q[1] - p[1]];
    let s = (r[0] * (-v[1]) - r[1] * (-v[0])) / det;
    Some(add(p, scale(u, s)))
}

impl M5Outline {
    /// Builds the outline, checking the parameters. `half_gap_m` is the distance of
    /// the fold's medial-most point from the axis: for a divergent glottis (psi < 0)
    /// that is on the entrance arc, not on the exit arc where the relations above put
    /// it, so the outline is shifted laterally until it is.
    pub fn new(params: M5Params) -> Result<Self> {
        let o = Self::construct(params)?;
        let overshoot = o.medial_most_x() + params.half_gap_m;
        if overshoot > 1e-15 {
            let mut shifted = Self::construct(M5Params {
                half_gap_m: params.half_gap_m + overshoot,
                ..params
            })?;
            // Depth and gap keep their meaning: recompute the lateral end from the
            // requested gap.
            shifted.params = params;
            let x_lateral = -params.half_gap_m - params.depth_m;
            let theta = params.inferior_angle_rad;
            shifted.x_lateral = x_lateral;
            shifted.k0 = [
                x_lateral,
                shifted.e[1] - (shifted.e[0] - x_lateral) * theta.tan(),
            ];
            shifted.k5 = [x_lateral, 0.0];
            return Ok(shifted);
        }
        Ok(o)
    }

    /// Largest `x` of the outline (its medial-most point).
    pub fn medial_most_x(&self) -> f64 {
        let p = self.params.glottal_angle_rad / 2.0;
        let mut x = self.c[0].max(self.d[0]).max(self.b[0]).max(self.e[0]);
        // Exit arc spans angles [-p, 90 deg] about G; entrance arc [theta - 90 deg, -p] about H.
        if -p <= 0.0 {
            x = x.max(self.g_center[0] + self.r_psi);
        }
        if -p >= 0.0 {
            x = x.max(self.h_center[0] + self.r_l);
        }
        x
    }

    fn construct(params: M5Params) -> Result<Self> {
        let M5Params {
            medial_thickness_m: t_med,
            exit_radius_m: r_o,
            glottal_angle_rad: psi,
            inferior_angle_rad: theta,
            depth_m,
            half_gap_m: g,
        } = params;
        let bad = |what: &str| Err(PhonationError::Geometry(what.to_string()));
        if !(t_med > 0.0 && r_o > 0.0 && depth_m > 0.0 && g >= 0.0) {
            return bad(
                "M5 needs positive medial thickness, exit radius and depth, and a non-negative gap",
            );
        }
        if psi.is_nan() || psi.abs() >= 40f64.to_radians() {
            return bad("M5 glottal angle must lie within +-40 degrees");
        }
        if !(theta > 5f64.to_radians() && theta < 85f64.to_radians()) {
            return bad("M5 inferior angle must lie between 5 and 85 degrees");
        }
        let p = psi / 2.0;
        let n = [p.cos(), -p.sin()];
        let t = [-p.sin(), -p.cos()];
        let r_psi = r_o / (1.0 - p.sin());
        let r_l = t_med / 2.0;
        let gc = [-g - r_psi, -r_psi];
        let b = [gc[0], 0.0];
        let c = add(gc, scale(n, r_psi));
        let s = (c[1] + t_med + r_l * p.sin()) / p.cos();
        if s <= 0.0 {
            return bad(
                "M5 medial wall has non-positive length (exit radius too large for the thickness)",
            );
        }
        let d = add(c, scale(t, s));
        let hc = add(d, scale(n, -r_l));
        let e = add(hc, [r_l * theta.sin(), -r_l * theta.cos()]);
        let x_lateral = -g - depth_m;
        if !(e[0] > x_lateral && b[0] > x_lateral) {
            return bad("M5 depth too small: the arcs reach the lateral end");
        }
        let k0 = [x_lateral, e[1] - (e[0] - x_lateral) * theta.tan()];
        let k5 = [x_lateral, 0.0];
        Ok(M5Outline {
            params,
            g_center: gc,
            h_center: hc,
            k0,
            e,
            d,
            c,
            b,
            k5,
            x_lateral,
            r_psi,
            r_l,
        })
    }

    /// Total inferosuperior height of the fold at its lateral end, m.
    pub fn height(&self) -> f64 {
        -self.k0[1]
    }

    /// Angles of the arcs: entrance from E to D about H, exit from C to B about G.
    fn arc_angles(&self) -> ((f64, f64), (f64, f64)) {
        let p = self.params.glottal_angle_rad / 2.0;
        let theta = self.params.inferior_angle_rad;
        let entrance = (theta - std::f64::consts::FRAC_PI_2, -p);
        let exit = (-p, std::f64::consts::FRAC_PI_2);
        (entrance, exit)
    }

    /// The fluid-facing outline (offset 0).
    pub fn outline(&self) -> Sections {
        self.offset(0.0)
            .expect("offset 0 of a valid outline exists")
    }

    /// The inner offset curve at distance `d` (m), split into its three sections.
    pub fn offset(&self, dist: f64) -> Result<Sections> {
        let theta = self.params.inferior_angle_rad;
        let p = self.params.glottal_angle_rad / 2.0;
        // Inner (left) normals of the three lines, traversed K0->E, D->C, B->K5.
        let u1 = [theta.cos(), theta.sin()];
        let n1 = [-theta.sin(), theta.cos()];
        let u2 = [p.sin(), p.cos()];
        let n2 = [-p.cos(), p.sin()];
        let u3 = [-1.0, 0.0];
        let n3 = [0.0, -1.0];
        let ((ea0, ea1), (xa0, xa1)) = self.arc_angles();
        let re = self.r_l - dist;
        let rx = self.r_psi - dist;
        let eps = 1e-9 * self.r_l;
        // Junction inferior|medial.
        let (e_end, d_start, entrance) = if re > eps {
            let arc = Seg::Arc {
                center: self.h_center,
                radius: re,
                phi0: ea0,
                phi1: ea1,
            };
            (arc.start(), arc.end(), Some(arc))
        } else {
            let q = intersect(
                add(self.e, scale(n1, dist)),
                u1,
                add(self.d, scale(n2, dist)),
                u2,
            )
            .ok_or_else(|| PhonationError::Geometry("parallel inferior and medial lines".into()))?;
            (q, q, None)
        };
        let (c_end, b_start, exit) = if rx > eps {
            let arc = Seg::Arc {
                center: self.g_center,
                radius: rx,
                phi0: xa0,
                phi1: xa1,
            };
            (arc.start(), arc.end(), Some(arc))
        } else {
            let q = intersect(
                add(self.c, scale(n2, dist)),
                u2,
                add(self.b, scale(n3, dist)),
                u3,
            )
            .ok_or_else(|| PhonationError::Geometry("parallel medial and superior lines".into()))?;
            (q, q, None)
        };
        let k0 = intersect(
            add(self.e, scale(n1, dist)),
            u1,
            [self.x_lateral, 0.0],
            [0.0, 1.0],
        )
        .ok_or_else(|| {
            PhonationError::Geometry("inferior line parallel to the lateral end".into())
        })?;
        let k5 = [self.x_lateral, -dist];
        // The medial line must keep a positive length, the superior one must end laterally.
        let med_dir = [c_end[0] - d_start[0], c_end[1] - d_start[1]];
        if med_dir[0] * u2[0] + med_dir[1] * u2[1] <= 0.0 || b_start[0] <= self.x_lateral {
            return Err(PhonationError::Geometry(format!(
                "layer offset {:.3} mm is too deep for this M5 outline",
                dist * 1e3
            )));
        }
        // Sections split at the arc midpoints: a vanished arc's midpoint is its corner,
        // so the section ends of every offset lie on the outline's normals there.
        let halves = |a: Option<Seg>| match a {
            Some(Seg::Arc {
                center,
                radius,
                phi0,
                phi1,
            }) => {
                let mid = 0.5 * (phi0 + phi1);
                let h = |p0, p1| Seg::Arc {
                    center,
                    radius,
                    phi0: p0,
                    phi1: p1,
                };
                (Some(h(phi0, mid)), Some(h(mid, phi1)))
            }
            _ => (None, None),
        };
        let (e1, e2) = halves(entrance);
        let (x1, x2) = halves(exit);
        let mut inf = vec![Seg::Line { a: k0, b: e_end }];
        inf.extend(e1);
        let mut med: Vec<Seg> = e2.into_iter().collect();
        med.push(Seg::Line {
            a: d_start,
            b: c_end,
        });
        med.extend(x1);
        let mut sup: Vec<Seg> = x2.into_iter().collect();
        sup.push(Seg::Line { a: b_start, b: k5 });
        Ok(Sections {
            inferior: Curve::new(inf),
            medial: Curve::new(med),
            superior: Curve::new(sup),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangular_m5_key_points_match_the_cad_values() {
        let o = M5Outline::new(M5Params {
            half_gap_m: 0.0,
            ..Default::default()
        })
        .unwrap();
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-12;
        assert!(close(o.c, [0.0, -0.987e-3]));
        assert!(close(o.d, [0.0, -3.0e-3]));
        assert!(close(o.h_center, [-1.5e-3, -3.0e-3]));
        assert!((o.height() - 11.25e-3).abs() < 0.01e-3, "{}", o.height());
    }

    #[test]
    fn medial_most_point_is_at_the_half_gap_for_any_glottal_angle() {
        for psi in [-20f64, -10.0, 0.0, 10.0, 20.0] {
            let o = M5Outline::new(M5Params {
                glottal_angle_rad: psi.to_radians(),
                ..Default::default()
            })
            .unwrap();
            let c = o.outline().whole();
            let l = c.length();
            let xmax = (0..=20000)
                .map(|k| c.point_at(l * k as f64 / 20000.0)[0])
                .fold(f64::MIN, f64::max);
            assert!(
                (xmax + 0.1e-3).abs() < 1e-9,
                "psi {psi}: medial-most x {xmax}"
            );
            assert!((o.x_lateral + 9.1e-3).abs() < 1e-15);
        }
    }

    #[test]
    fn offsets_keep_their_distance_from_the_outline() {
        let o = M5Outline::new(M5Params::default()).unwrap();
        let outline = o.outline().whole();
        for &d in &[0.05e-3, 1.05e-3, 1.6e-3] {
            let off = o.offset(d).unwrap().whole();
            let l = off.length();
            for k in 1..200 {
                let q = off.point_at(l * k as f64 / 200.0);
                // Distance to the outline by dense sampling.
                let lo = outline.length();
                let mut dmin = f64::INFINITY;
                for m in 0..=20000 {
                    let p = outline.point_at(lo * m as f64 / 20000.0);
                    dmin = dmin.min((p[0] - q[0]).hypot(p[1] - q[1]));
                }
                let near_lateral = q[0] < o.x_lateral + d + 1e-6;
                if !near_lateral {
                    assert!((dmin - d).abs() < 2e-6, "d {d}: point {q:?} at {dmin}");
                }
            }
        }
    }
}
