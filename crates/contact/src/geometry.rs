//! Node-to-segment geometry for 2D contact.
//!
//! A [`ContactSurface`] is an ordered chain of segments (node pairs) with the body
//! on the left of each segment, so that the outward normal of segment `(a, b)` is
//! `n = (t_y, -t_x)` with `t = (b - a)/|b - a|`. The signed gap of a point `x` is
//! `g = (x - x_p) · n` at its closest point `x_p`: positive outside the body,
//! negative when the point penetrates.

/// The projection of a point onto one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Segment index in the surface.
    pub segment: usize,
    /// Parametric coordinate in `[0, 1]` from the segment's first node.
    pub xi: f64,
    /// Closest point.
    pub point: [f64; 2],
    /// Outward unit normal of the segment.
    pub normal: [f64; 2],
    /// Signed normal gap (m): positive when separated.
    pub gap: f64,
    /// Euclidean distance to the closest point (m).
    pub distance: f64,
}

/// Closest point of segment `a`-`b` to `x`: (parametric coordinate clamped to [0, 1], point).
pub fn closest_point_on_segment(x: [f64; 2], a: [f64; 2], b: [f64; 2]) -> (f64, [f64; 2]) {
    let t = [b[0] - a[0], b[1] - a[1]];
    let l2 = t[0] * t[0] + t[1] * t[1];
    if l2 == 0.0 {
        return (0.0, a);
    }
    let xi = (((x[0] - a[0]) * t[0] + (x[1] - a[1]) * t[1]) / l2).clamp(0.0, 1.0);
    (xi, [a[0] + xi * t[0], a[1] + xi * t[1]])
}

/// A chain of segments given by node indices, evaluated at given coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSurface {
    segments: Vec<[usize; 2]>,
}

impl ContactSurface {
    /// A surface of `segments` (node pairs, body on the left).
    pub fn new(segments: Vec<[usize; 2]>) -> Self {
        ContactSurface { segments }
    }
    /// The segments.
    pub fn segments(&self) -> &[[usize; 2]] {
        &self.segments
    }
    /// Number of segments.
    pub fn len(&self) -> usize {
        self.segments.len()
    }
    /// True if the surface has no segment.
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// Projects `x` onto segment `s` at nodal coordinates `coords`.
    pub fn project_on(&self, s: usize, x: [f64; 2], coords: &[[f64; 2]]) -> Projection {
        let [ia, ib] = self.segments[s];
        let (a, b) = (coords[ia], coords[ib]);
        let (xi, p) = closest_point_on_segment(x, a, b);
        let t = [b[0] - a[0], b[1] - a[1]];
        let l = t[0].hypot(t[1]).max(f64::MIN_POSITIVE);
        let normal = [t[1] / l, -t[0] / l];
        let d = [x[0] - p[0], x[1] - p[1]];
        Projection {
            segment: s,
            xi,
            point: p,
            normal,
            gap: d[0] * normal[0] + d[1] * normal[1],
            distance: d[0].hypot(d[1]),
        }
    }

    /// The projection of `x` onto its closest segment, searching only segments whose
    /// bounding box, grown by `search_radius`, contains `x`. `None` if none is that close.
    pub fn closest(
        &self,
        x: [f64; 2],
        coords: &[[f64; 2]],
        search_radius: f64,
    ) -> Option<Projection> {
        let mut best: Option<Projection> = None;
        for (s, &[ia, ib]) in self.segments.iter().enumerate() {
            let (a, b) = (coords[ia], coords[ib]);
            let lo = [
                a[0].min(b[0]) - search_radius,
                a[1].min(b[1]) - search_radius,
            ];
            let hi = [
                a[0].max(b[0]) + search_radius,
                a[1].max(b[1]) + search_radius,
            ];
            if x[0] < lo[0] || x[0] > hi[0] || x[1] < lo[1] || x[1] > hi[1] {
                continue;
            }
            let p = self.project_on(s, x, coords);
            // Ties (a point closest to a shared node) go to the segment it lies more
            // squarely in front of, so the normal is that of the nearer face.
            let better = match &best {
                None => true,
                Some(b) => {
                    p.distance < b.distance - 1e-15
                        || ((p.distance - b.distance).abs() <= 1e-15 && p.gap.abs() > b.gap.abs())
                }
            };
            if better && p.distance <= search_radius {
                best = Some(p);
            }
        }
        best
    }

    /// The smallest distance between the nodes of `slave` and this surface, within
    /// `search_radius`, with the node and its projection.
    pub fn min_gap_to(
        &self,
        slave_nodes: &[usize],
        coords: &[[f64; 2]],
        search_radius: f64,
    ) -> Option<(usize, Projection)> {
        slave_nodes
            .iter()
            .filter_map(|&n| {
                self.closest(coords[n], coords, search_radius)
                    .map(|p| (n, p))
            })
            .min_by(|a, b| {
                a.1.gap
                    .partial_cmp(&b.1.gap)
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_is_orthogonal_and_clamped() {
        let (xi, p) = closest_point_on_segment([0.3, 2.0], [0.0, 0.0], [1.0, 0.0]);
        assert_eq!((xi, p), (0.3, [0.3, 0.0]));
        let (xi, p) = closest_point_on_segment([-1.0, 1.0], [0.0, 0.0], [1.0, 0.0]);
        assert_eq!((xi, p), (0.0, [0.0, 0.0]));
    }

    #[test]
    fn signed_gap_is_positive_outside_and_negative_inside() {
        // body below the segment from (1,0) to (0,0)? Body on the left of (a -> b):
        // a = (0,0), b = (1,0): left is +y, outward normal is -y.
        let coords = [[0.0, 0.0], [1.0, 0.0]];
        let s = ContactSurface::new(vec![[0, 1]]);
        let out = s.project_on(0, [0.5, -0.2], &coords);
        let inside = s.project_on(0, [0.5, 0.1], &coords);
        assert!((out.gap - 0.2).abs() < 1e-15 && (inside.gap + 0.1).abs() < 1e-15);
        assert_eq!(out.normal, [0.0, -1.0]);
    }

    #[test]
    fn closest_segment_search_on_a_curved_surface() {
        // a polyline approximating a circle of radius 1 (body inside, CCW traversal)
        let n = 64;
        let coords: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                [a.cos(), a.sin()]
            })
            .collect();
        let segs: Vec<[usize; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
        let s = ContactSurface::new(segs);
        let mut pts = coords.clone();
        pts.push([1.1 * 0.6f64.cos(), 1.1 * 0.6f64.sin()]);
        let p = s.closest(pts[n], &pts, 0.5).unwrap();
        // gap ~ 0.1 (minus the chord sagitta), outward normal ~ radial
        assert!((p.gap - 0.1).abs() < 2e-3, "{}", p.gap);
        assert!((p.normal[0] - 0.6f64.cos()).abs() < 0.06);
        assert!(s.closest([5.0, 5.0], &pts, 0.5).is_none());
        let (node, pr) = s.min_gap_to(&[n], &pts, 0.5).unwrap();
        assert_eq!(node, n);
        assert_eq!(pr.segment, p.segment);
    }
}
