//! Bucket-grid search of the segments near a point.
//!
//! The segments' bounding boxes, grown by the search radius, are binned into a
//! uniform grid of square cells (side: the longest segment plus the radius, so a
//! segment touches at most a few cells). The bins are one sorted list of
//! `(cell key, segment)`, rebuilt in place each time the bodies move (every Newton
//! evaluation): building is `O(n log n)`, a query `O(log n + k)` for the `k`
//! segments near the point, instead of the `O(n)` scan of all segments.

/// Candidate segments near points, for segments given by their end points.
#[derive(Debug, Clone, Default)]
pub struct SegmentGrid {
    cell: f64,
    origin: [f64; 2],
    bins: Vec<(u64, u32)>,
}

fn key(i: i64, j: i64) -> u64 {
    // Cells are within +-2^31 of the origin (checked when binning).
    (((i + (1 << 31)) as u64) << 32) | ((j + (1 << 31)) as u64 & 0xffff_ffff)
}

impl SegmentGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebins the segments `ends[k] = (a, b)`, grown by `radius` [m].
    pub fn rebuild(&mut self, ends: &[([f64; 2], [f64; 2])], radius: f64) {
        self.bins.clear();
        let mut longest: f64 = 0.0;
        let mut lo = [f64::INFINITY; 2];
        for (a, b) in ends {
            longest = longest.max((b[0] - a[0]).abs().max((b[1] - a[1]).abs()));
            lo = [lo[0].min(a[0]).min(b[0]), lo[1].min(a[1]).min(b[1])];
        }
        self.cell = (longest + radius).max(f64::MIN_POSITIVE);
        self.origin = lo;
        for (k, (a, b)) in ends.iter().enumerate() {
            let (i0, j0) = self.index([a[0].min(b[0]) - radius, a[1].min(b[1]) - radius]);
            let (i1, j1) = self.index([a[0].max(b[0]) + radius, a[1].max(b[1]) + radius]);
            for i in i0..=i1 {
                for j in j0..=j1 {
                    self.bins.push((key(i, j), k as u32));
                }
            }
        }
        self.bins.sort_unstable();
    }

    fn index(&self, x: [f64; 2]) -> (i64, i64) {
        let f = |v: f64, o: f64| (((v - o) / self.cell).floor()).clamp(-2e9, 2e9) as i64;
        (f(x[0], self.origin[0]), f(x[1], self.origin[1]))
    }

    /// The segments whose grown boxes may contain `x` (a superset; each once).
    pub fn candidates(&self, x: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        let (i, j) = self.index(x);
        let k = key(i, j);
        let start = self.bins.partition_point(|b| b.0 < k);
        self.bins[start..]
            .iter()
            .take_while(move |b| b.0 == k)
            .map(|b| b.1 as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid finds every segment that a brute-force scan finds within the radius.
    #[test]
    fn grid_candidates_contain_all_segments_within_the_radius() {
        let n = 200;
        let ends: Vec<_> = (0..n)
            .map(|i| {
                let a = i as f64 * 0.05;
                (
                    [a.cos() * (1.0 + 0.1 * a), a.sin()],
                    [(a + 0.05).cos() * (1.0 + 0.1 * a), (a + 0.05).sin()],
                )
            })
            .collect();
        let r = 0.03;
        let mut g = SegmentGrid::new();
        g.rebuild(&ends, r);
        let mut seen = 0;
        for p in 0..400 {
            let x = [-2.0 + 0.01 * p as f64, 0.3 + 0.002 * p as f64];
            let cand: Vec<usize> = g.candidates(x).collect();
            for (k, (a, b)) in ends.iter().enumerate() {
                let (_, q) = crate::geometry::closest_point_on_segment(x, *a, *b);
                if (x[0] - q[0]).hypot(x[1] - q[1]) <= r {
                    seen += 1;
                    assert!(cand.contains(&k), "point {x:?} misses segment {k}");
                }
            }
            assert!(cand.len() < n / 4, "the grid should prune: {}", cand.len());
        }
        assert!(seen > 0);
    }
}
