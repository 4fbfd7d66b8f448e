//! [`ContactPair`]: two tagged surfaces of deformable bodies (or one surface and a
//! rigid line) in frictional contact, as a [`SolidContribution`] of the structure.
//!
//! **Symmetric two-pass node-to-segment.** Each surface is slave once: pass A
//! projects the nodes of A onto the segments of B, pass B the nodes of B onto A,
//! and each pass carries half the force (weight 1/2), so neither surface is master
//! and two identical bodies see identical pressures. Against a rigid line there is
//! one pass of weight 1. The kernel (normal augmented Lagrangian, regularized
//! Coulomb friction, exact tangent) is in [`crate::kernel`].
//!
//! **Search.** At every evaluation (every Newton iterate and line-search trial) the
//! master segments are rebinned in a [`SegmentGrid`] at their current positions and
//! each slave node takes, among the segments within the search radius onto which it
//! projects (`0 <= xi <= 1`) and that face it (slave and master normals opposed),
//! the one with the smallest `|g|` (segments take nodes up to 5% of their length
//! beyond their ends with a force that fades out there, so that no force jumps at
//! a free end or a convex corner); a node that still projects within the segment of
//! its committed state (to 0.1% of its length) keeps it, so that a node on a master
//! node does not flip between its two segments with round-off.
//!
//! **Time steps.** The first Newton iterate of a step, at the constant-velocity
//! predictor, takes each element closed at the committed state linearized there
//! ([`SolidContribution::add_force_predicted`]): at the predictor, surfaces in
//! contact have moved by `dt` times their relative velocity, much more than a
//! penalty penetration, and the active set seen there is noise.
//!
//! **Penalty and tolerance from the model.** For each surface, `k = mean over its
//! segments of E* / h` with `E* = E / (1 - nu^2)` (plane strain) of the cell behind
//! the segment and `h` = that cell's area over the segment's length (its depth);
//! `eps_N = penalty_factor * min(k_A, k_B)` [Pa/m], `eps_T = tangential_ratio *
//! eps_N`. Uzawa updates `lambda <- p_N` after each converged Newton solve until
//! every closed node has `|g| <= gap_tolerance_m` (default: 1% of the smallest cell
//! depth on the surfaces): no penetration beyond it, and no node held closed by its
//! multiplier beyond it either. Nodes in the margin beyond a master
//! surface's end are held by the penalty alone (no multiplier, not counted). When
//! an update does not cut the penetration to a quarter, the penalty of the step is
//! doubled (up to 64 times; it returns to `eps_N` for the next step).
//!
//! **Pattern.** A slave node can touch any master segment: the couplings of every
//! (slave node, master segment) pair within `reach_m` in the reference configuration
//! (default: all pairs) are reserved in the structure's pattern.
//!
//! Pressures are nominal (force per reference tributary length and unit depth), in Pa.

use crate::error::{ContactError, Result};
use crate::kernel::{node_segment, ContactStatus, KernelOut, KernelParams, PrevPoint};
use crate::search::SegmentGrid;
use std::any::Any;
use voxrs_fem::solid::{SolidContribution, SolidModel};
use voxrs_fem::stateio::{StateReader, StateWriter};
use voxrs_fem::FemError;

/// How far beyond its ends [fraction of its length] a master segment still takes a
/// slave node, with a force that fades to zero across this margin: without it, a
/// node at the free end of the master surface (or at a convex corner) would drop
/// out of contact when it moves by a round-off, and its force would jump between
/// Newton iterates (which then cycle).
const XI_MARGIN: f64 = 0.05;

/// How far beyond its ends [fraction of its length] a node still counts as projecting
/// within the master segment of its committed state, which then keeps it (the tolerance
/// of [`NodeEval::in_segment`]).
const XI_KEEP: f64 = 1e-3;

/// Options of a contact pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactOptions {
    /// Coulomb friction coefficient `mu` (>= 0; 0 = frictionless).
    pub friction_coefficient: f64,
    /// Normal penalty as a multiple of the surfaces' stiffness `E*/h` (> 0).
    pub penalty_factor: f64,
    /// Tangential penalty over normal penalty (> 0).
    pub tangential_ratio: f64,
    /// Largest penetration [m] accepted by the augmented Lagrangian; `None`: 1% of the
    /// smallest cell depth on the contact surfaces.
    pub gap_tolerance_m: Option<f64>,
    /// Largest number of multiplier updates per step.
    pub max_augmentations: usize,
    /// Search radius [m]; `None`: four times the longest segment of the surfaces (a
    /// Newton iterate may overshoot into the other body by more than one segment,
    /// and a node beyond the radius would drop out of contact).
    pub search_radius_m: Option<f64>,
    /// Only pairs closer than this [m] in the reference configuration may touch
    /// (their couplings are reserved); `None`: all pairs.
    pub reach_m: Option<f64>,
    /// Multiplier updates within HHT time steps too (default off: the contact is then
    /// the penalty alone in time steps, and `max_penetration_m` of the results says
    /// whether it stayed within the tolerance). Enforcing the gap at `t_{n+1}` exactly
    /// lets the Newmark update carry the large constraint force of the last closed
    /// step into the step where the bodies separate, and impacts gain energy
    /// (docs/contact.md).
    pub augment_in_time_steps: bool,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            friction_coefficient: 0.0,
            penalty_factor: 10.0,
            tangential_ratio: 1.0,
            gap_tolerance_m: None,
            max_augmentations: 30,
            search_radius_m: None,
            reach_m: None,
            augment_in_time_steps: false,
        }
    }
}

impl ContactOptions {
    /// Frictional options with coefficient `mu`, the rest default.
    pub fn with_friction(mu: f64) -> Self {
        ContactOptions {
            friction_coefficient: mu,
            ..Default::default()
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |name: &str, v: f64, allowed: &str| {
            Err(ContactError::InvalidInput(format!(
                "{name} = {v} is not allowed (must be {allowed})"
            )))
        };
        let o = self;
        if !(o.friction_coefficient >= 0.0 && o.friction_coefficient.is_finite()) {
            return bad(
                "friction_coefficient",
                o.friction_coefficient,
                "finite and >= 0",
            );
        }
        if !(o.penalty_factor > 0.0 && o.penalty_factor.is_finite()) {
            return bad("penalty_factor", o.penalty_factor, "finite and > 0");
        }
        if !(o.tangential_ratio > 0.0 && o.tangential_ratio.is_finite()) {
            return bad("tangential_ratio", o.tangential_ratio, "finite and > 0");
        }
        for (name, v) in [
            ("gap_tolerance_m", o.gap_tolerance_m),
            ("search_radius_m", o.search_radius_m),
            ("reach_m", o.reach_m),
        ] {
            if let Some(v) = v {
                if !(v > 0.0 && v.is_finite()) {
                    return bad(name, v, "finite and > 0 m");
                }
            }
        }
        if o.max_augmentations == 0 {
            return bad("max_augmentations", 0.0, ">= 1");
        }
        Ok(())
    }
}

/// One contact surface: oriented segments (body on the left), its nodes and the
/// reference quantities the pair needs.
#[derive(Debug, Clone)]
struct Side {
    tag: String,
    segments: Vec<[usize; 2]>,
    nodes: Vec<usize>,
    /// For each node, its segments (one or two).
    node_segments: Vec<Vec<usize>>,
    /// Reference tributary length of each node [m].
    tributary_m: Vec<f64>,
    segment_length_m: Vec<f64>,
    stiffness_pa_m: f64,
    min_depth_m: f64,
}

impl Side {
    fn from_tag(model: &SolidModel, tag: &str) -> Result<Side> {
        let mesh = model.mesh();
        let edges = mesh.edges_with_tag(tag)?;
        if edges.is_empty() {
            return Err(ContactError::InvalidInput(format!(
                "contact surface '{tag}' has no edges"
            )));
        }
        let mut segments = Vec::with_capacity(edges.len());
        let mut k_sum = 0.0;
        let mut min_depth = f64::INFINITY;
        let mut segment_length_m = Vec::new();
        for e in &edges {
            let cell = mesh.cell(e.cell);
            let c = cell.iter().fold([0.0, 0.0], |acc, &n| {
                let p = mesh.node(n);
                [acc[0] + p[0], acc[1] + p[1]]
            });
            let c = [c[0] / cell.len() as f64, c[1] / cell.len() as f64];
            let (a, b) = (mesh.node(e.nodes[0]), mesh.node(e.nodes[1]));
            // body (cell centroid) on the left of a -> b
            let left = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            let seg = if left >= 0.0 {
                e.nodes
            } else {
                [e.nodes[1], e.nodes[0]]
            };
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            if len <= 0.0 {
                return Err(ContactError::InvalidInput(format!(
                    "contact surface '{tag}': edge {:?} has zero length",
                    e.nodes
                )));
            }
            let m = model.cell_material(e.cell);
            let e_star = m.youngs_modulus_pa / (1.0 - m.poisson_ratio * m.poisson_ratio);
            let depth = model.cell_geometry(e.cell).area() / len;
            k_sum += e_star / depth;
            min_depth = min_depth.min(depth);
            segments.push(seg);
            segment_length_m.push(len);
        }
        let mut nodes: Vec<usize> = segments.iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        let mut node_segments = vec![Vec::new(); nodes.len()];
        let mut tributary_m = vec![0.0; nodes.len()];
        for (s, seg) in segments.iter().enumerate() {
            for &n in seg {
                let k = nodes.binary_search(&n).unwrap_or(0);
                node_segments[k].push(s);
                tributary_m[k] += 0.5 * segment_length_m[s];
            }
        }
        Ok(Side {
            tag: tag.to_string(),
            stiffness_pa_m: k_sum / segments.len() as f64,
            segments,
            nodes,
            node_segments,
            tributary_m,
            segment_length_m,
            min_depth_m: min_depth,
        })
    }

    /// Outward unit normal of segment `s` at positions `x`.
    fn normal(&self, s: usize, x: &dyn Fn(usize) -> [f64; 2]) -> [f64; 2] {
        let [a, b] = self.segments[s];
        let (pa, pb) = (x(a), x(b));
        let t = [pb[0] - pa[0], pb[1] - pa[1]];
        let l = t[0].hypot(t[1]).max(f64::MIN_POSITIVE);
        [t[1] / l, -t[0] / l]
    }
}

/// A rigid obstacle: the half-plane behind a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidLine {
    /// A point of the line [m].
    pub point_m: [f64; 2],
    /// Unit normal pointing out of the obstacle (towards the body).
    pub normal: [f64; 2],
}

/// Per slave node: multiplier and friction history.
#[derive(Debug, Clone, Copy, Default)]
struct NodeState {
    lambda_pa: f64,
    /// Master segment and parameter at the last commit (deformable master).
    prev_segment: Option<(usize, f64)>,
    /// Projection point at the last commit (rigid master).
    prev_point: Option<[f64; 2]>,
    traction_pa: f64,
    /// Closed at the last commit.
    closed: bool,
}

/// Per slave node: the last evaluation.
#[derive(Debug, Clone, Copy, Default)]
struct NodeEval {
    out: KernelOut,
    segment: Option<usize>,
    point: [f64; 2],
    /// The node had a projection (the gap is defined).
    projected: bool,
}

impl NodeEval {
    /// Projects within its master segment (or on the rigid line), not in the margin
    /// (a node on a master node, at `xi` = 1 of one segment and 0 of the next, must
    /// not flip in and out with round-off).
    fn in_segment(&self) -> bool {
        self.segment.is_none() || (-XI_KEEP..=1.0 + XI_KEEP).contains(&self.out.xi)
    }
}

#[derive(Debug, Clone)]
struct Pass {
    slave: usize,
    /// Master side, `None` for the rigid line.
    master: Option<usize>,
    weight: f64,
    state: Vec<NodeState>,
    eval: Vec<NodeEval>,
}

/// A contact pair. See the module documentation.
#[derive(Debug, Clone)]
pub struct ContactPair {
    sides: Vec<Side>,
    rigid: Option<RigidLine>,
    options: ContactOptions,
    eps_n: f64,
    eps_t: f64,
    gap_tolerance_m: f64,
    radius_m: f64,
    passes: Vec<Pass>,
    grid: SegmentGrid,
    ends: Vec<([f64; 2], [f64; 2])>,
    augmentations: usize,
    /// Penalty multiplier of the current step (see `augment`).
    penalty_scale: f64,
    /// Penetration at the previous update of the current step [m].
    last_penetration_m: f64,
    frictional_work_j_per_m: f64,
    side_force: Vec<[f64; 2]>,
    /// Total contact force on each node of each side (both passes) [N/m].
    node_force: Vec<Vec<[f64; 2]>>,
    /// Outward unit normal of each node of each side at the last evaluation.
    node_normal: Vec<Vec<[f64; 2]>>,
    /// Status of the closed contact elements acting on each node as a master node
    /// (slip if any slips).
    node_master_status: Vec<Vec<ContactStatus>>,
}

/// The history of one pass of a pair (its slave surface's nodes, in the order of
/// [`SurfaceResults::nodes`]), as its last commit left it.
#[derive(Debug, Clone, PartialEq)]
pub struct PassState {
    /// The slave surface's tag.
    pub slave_tag: String,
    /// Augmented-Lagrangian multiplier of each node [Pa] (0 after a time step: the
    /// penalty alone acts there).
    pub multiplier_pa: Vec<f64>,
    /// Master segment (index into the master surface's segments) and parameter `xi`
    /// the node projected on (deformable master), the point of friction's slip.
    pub segment: Vec<Option<(usize, f64)>>,
    /// Projection point [m] (rigid master).
    pub point_m: Vec<Option<[f64; 2]>>,
    /// Friction traction [Pa].
    pub traction_pa: Vec<f64>,
    /// Closed at the commit.
    pub closed: Vec<bool>,
}

/// The committed history of a pair: what a static solve or a time step hands to the
/// next one (multipliers, friction's stick points and tractions, the closed set), and
/// the frictional work so far. [`ContactPair::state`] and [`ContactPair::set_state`]
/// carry it from one pair to a copy (e.g. from the pre-adduction to a transient).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactState {
    /// One per pass (two for two surfaces, one against a rigid line).
    pub passes: Vec<PassState>,
    /// Energy dissipated by friction so far [J/m].
    pub frictional_work_j_per_m: f64,
}

/// Results of one surface of a pair at the last evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceResults {
    /// The surface's tag.
    pub tag: String,
    /// Its nodes (mesh indices, ascending).
    pub nodes: Vec<usize>,
    /// Normal gap of each node to the other surface [m] (`NaN` where it projects on none).
    pub gap_m: Vec<f64>,
    /// Contact pressure of each node [Pa] (0 where open): the normal component of the
    /// total contact force on the node (from both passes, as slave and as master) over
    /// its reference tributary length. (The multipliers of the two passes are not
    /// unique one by one on non-matching meshes; their total force on a node is.)
    pub pressure_pa: Vec<f64>,
    /// Tangential (friction) traction of each node [Pa]: the tangential component of
    /// the same force (along the surface with the body on the left) over the length.
    pub friction_traction_pa: Vec<f64>,
    /// Status of each node: that of its own contact element (the node as slave), or
    /// if that one is open, of the elements acting on it as a master node (slip if
    /// any slips); frictionless contact is slip.
    pub status: Vec<ContactStatus>,
    /// Its segments (node pairs, body on the left).
    pub segments: Vec<[usize; 2]>,
    /// Mean pressure of the two nodes of each segment [Pa].
    pub segment_pressure_pa: Vec<f64>,
    /// A segment is closed if one of its nodes is (slip if one slips).
    pub segment_status: Vec<ContactStatus>,
    /// Segments (surface elements) in contact.
    pub contact_elements: usize,
    /// Length in contact [m]: each segment's reference length times the fraction of
    /// its two nodes in contact.
    pub contact_length_m: f64,
    /// Resultant of the contact forces on this surface [N/m] (per unit depth).
    pub force_n_per_m: [f64; 2],
}

/// Results of a pair at the last evaluation (after a step: at the accepted state).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactResults {
    /// One entry per deformable surface (two, or one against a rigid line).
    pub surfaces: Vec<SurfaceResults>,
    /// Largest penetration over all slave nodes [m] (0 if none).
    pub max_penetration_m: f64,
    /// Energy dissipated by friction since the pair was made [J/m].
    pub frictional_work_j_per_m: f64,
}

impl ContactPair {
    /// A pair of two tagged surfaces of the model's mesh (the same or different bodies).
    pub fn surfaces(
        model: &SolidModel,
        tag_a: &str,
        tag_b: &str,
        options: ContactOptions,
    ) -> Result<Self> {
        options.validate()?;
        if tag_a == tag_b {
            return Err(ContactError::InvalidInput(format!(
                "a contact pair needs two different surfaces, got '{tag_a}' twice \
                 (self-contact is not supported)"
            )));
        }
        let a = Side::from_tag(model, tag_a)?;
        let b = Side::from_tag(model, tag_b)?;
        if let Some(n) = a.nodes.iter().find(|n| b.nodes.binary_search(n).is_ok()) {
            return Err(ContactError::InvalidInput(format!(
                "contact surfaces '{tag_a}' and '{tag_b}' share node {n} (they must be apart)"
            )));
        }
        let k = a.stiffness_pa_m.min(b.stiffness_pa_m);
        let depth = a.min_depth_m.min(b.min_depth_m);
        let longest = a
            .segment_length_m
            .iter()
            .chain(&b.segment_length_m)
            .fold(0.0f64, |m, &l| m.max(l));
        let passes = vec![
            Self::pass(0, Some(1), 0.5, &a),
            Self::pass(1, Some(0), 0.5, &b),
        ];
        Self::finish(vec![a, b], None, options, k, depth, longest, passes)
    }

    /// A tagged surface against a rigid line through `point_m` [m] with unit normal
    /// `normal` pointing out of the obstacle (e.g. a symmetry plane of a half model).
    pub fn rigid_line(
        model: &SolidModel,
        tag: &str,
        point_m: [f64; 2],
        normal: [f64; 2],
        options: ContactOptions,
    ) -> Result<Self> {
        options.validate()?;
        let nl = normal[0].hypot(normal[1]);
        if !(nl > 0.0 && nl.is_finite() && point_m.iter().all(|v| v.is_finite())) {
            return Err(ContactError::InvalidInput(format!(
                "rigid line through {point_m:?} with normal {normal:?}: the point must be \
                 finite and the normal finite and non-zero"
            )));
        }
        let a = Side::from_tag(model, tag)?;
        let (k, depth) = (a.stiffness_pa_m, a.min_depth_m);
        let longest = a.segment_length_m.iter().fold(0.0f64, |m, &l| m.max(l));
        let passes = vec![Self::pass(0, None, 1.0, &a)];
        let rigid = RigidLine {
            point_m,
            normal: [normal[0] / nl, normal[1] / nl],
        };
        Self::finish(vec![a], Some(rigid), options, k, depth, longest, passes)
    }

    fn pass(slave: usize, master: Option<usize>, weight: f64, side: &Side) -> Pass {
        Pass {
            slave,
            master,
            weight,
            state: vec![NodeState::default(); side.nodes.len()],
            eval: vec![NodeEval::default(); side.nodes.len()],
        }
    }

    fn finish(
        sides: Vec<Side>,
        rigid: Option<RigidLine>,
        options: ContactOptions,
        stiffness: f64,
        depth: f64,
        longest: f64,
        passes: Vec<Pass>,
    ) -> Result<Self> {
        if !(stiffness > 0.0 && stiffness.is_finite()) {
            return Err(ContactError::InvalidInput(format!(
                "the contact surfaces' stiffness E*/h = {stiffness} Pa/m is not positive"
            )));
        }
        let eps_n = options.penalty_factor * stiffness;
        let n_sides = sides.len();
        let node_force: Vec<Vec<[f64; 2]>> = sides
            .iter()
            .map(|s| vec![[0.0; 2]; s.nodes.len()])
            .collect();
        let node_normal = node_force.clone();
        let node_master_status = sides
            .iter()
            .map(|s| vec![ContactStatus::Open; s.nodes.len()])
            .collect();
        Ok(ContactPair {
            node_master_status,
            node_force,
            node_normal,
            sides,
            rigid,
            eps_n,
            eps_t: options.tangential_ratio * eps_n,
            gap_tolerance_m: options.gap_tolerance_m.unwrap_or(0.01 * depth),
            radius_m: options.search_radius_m.unwrap_or(4.0 * longest),
            options,
            passes,
            grid: SegmentGrid::new(),
            ends: Vec::new(),
            augmentations: 0,
            penalty_scale: 1.0,
            last_penetration_m: f64::INFINITY,
            frictional_work_j_per_m: 0.0,
            side_force: vec![[0.0; 2]; n_sides],
        })
    }

    /// The options.
    pub fn options(&self) -> &ContactOptions {
        &self.options
    }
    /// Normal penalty `eps_N` [Pa/m].
    pub fn normal_penalty_pa_m(&self) -> f64 {
        self.eps_n
    }
    /// Tangential penalty `eps_T` [Pa/m].
    pub fn tangential_penalty_pa_m(&self) -> f64 {
        self.eps_t
    }
    /// Penetration tolerance of the augmented Lagrangian [m].
    pub fn gap_tolerance_m(&self) -> f64 {
        self.gap_tolerance_m
    }
    /// Multiplier updates in the current step so far.
    pub fn augmentations(&self) -> usize {
        self.augmentations
    }
    /// The committed history (see [`ContactState`]).
    pub fn state(&self) -> ContactState {
        ContactState {
            passes: self
                .passes
                .iter()
                .map(|p| PassState {
                    slave_tag: self.sides[p.slave].tag.clone(),
                    multiplier_pa: p.state.iter().map(|s| s.lambda_pa).collect(),
                    segment: p.state.iter().map(|s| s.prev_segment).collect(),
                    point_m: p.state.iter().map(|s| s.prev_point).collect(),
                    traction_pa: p.state.iter().map(|s| s.traction_pa).collect(),
                    closed: p.state.iter().map(|s| s.closed).collect(),
                })
                .collect(),
            frictional_work_j_per_m: self.frictional_work_j_per_m,
        }
    }

    /// Takes over a committed history from [`ContactPair::state`] of a pair of the same
    /// surfaces (the results stay those of the last evaluation until the next one).
    pub fn set_state(&mut self, state: &ContactState) -> Result<()> {
        let bad = |what: String| Err(ContactError::InvalidInput(format!("contact state: {what}")));
        if state.passes.len() != self.passes.len() {
            return bad(format!(
                "{} passes for a pair of {}",
                state.passes.len(),
                self.passes.len()
            ));
        }
        if !(state.frictional_work_j_per_m.is_finite() && state.frictional_work_j_per_m >= 0.0) {
            return bad(format!(
                "frictional_work_j_per_m = {} (must be finite and >= 0)",
                state.frictional_work_j_per_m
            ));
        }
        for (p, ps) in self.passes.iter().zip(&state.passes) {
            let side = &self.sides[p.slave];
            if ps.slave_tag != side.tag {
                return bad(format!(
                    "pass of slave surface '{}' where this pair has '{}'",
                    ps.slave_tag, side.tag
                ));
            }
            let n = side.nodes.len();
            let lens = [
                ("multiplier_pa", ps.multiplier_pa.len()),
                ("segment", ps.segment.len()),
                ("point_m", ps.point_m.len()),
                ("traction_pa", ps.traction_pa.len()),
                ("closed", ps.closed.len()),
            ];
            for (name, len) in lens {
                if len != n {
                    return bad(format!(
                        "'{}': {name} has {len} values for {n} nodes",
                        side.tag
                    ));
                }
            }
            let n_master = p.master.map_or(0, |m| self.sides[m].segments.len());
            for k in 0..n {
                if !(ps.multiplier_pa[k].is_finite() && ps.multiplier_pa[k] >= 0.0) {
                    return bad(format!(
                        "'{}': multiplier_pa[{k}] = {} (must be finite and >= 0)",
                        side.tag, ps.multiplier_pa[k]
                    ));
                }
                if !ps.traction_pa[k].is_finite() {
                    return bad(format!("'{}': traction_pa[{k}] is not finite", side.tag));
                }
                match (p.master, ps.segment[k]) {
                    (Some(_), Some((s, xi))) if s >= n_master || !xi.is_finite() => {
                        return bad(format!(
                            "'{}': segment[{k}] = ({s}, {xi}) (the master surface has \
                             {n_master} segments)",
                            side.tag
                        ))
                    }
                    (None, Some(_)) => {
                        return bad(format!(
                            "'{}': segment[{k}] given against a rigid line",
                            side.tag
                        ))
                    }
                    _ => {}
                }
                if ps.point_m[k].is_some_and(|q| !(q[0].is_finite() && q[1].is_finite())) {
                    return bad(format!("'{}': point_m[{k}] is not finite", side.tag));
                }
            }
        }
        for (p, ps) in self.passes.iter_mut().zip(&state.passes) {
            for (k, st) in p.state.iter_mut().enumerate() {
                *st = NodeState {
                    lambda_pa: ps.multiplier_pa[k],
                    prev_segment: ps.segment[k],
                    prev_point: ps.point_m[k],
                    traction_pa: ps.traction_pa[k],
                    closed: ps.closed[k],
                };
            }
        }
        self.frictional_work_j_per_m = state.frictional_work_j_per_m;
        Ok(())
    }

    /// Sets every multiplier to 0: the contact is then the penalty alone, the
    /// formulation of time steps (with `augment_in_time_steps` off). A static solve
    /// ends with the multipliers of its last update (`lambda = p_N`), which a time step
    /// would add to the penalty force at the same gaps: [`ContactPair::settle`] solves
    /// the static state again without them, so that a transient starts from it in
    /// equilibrium.
    pub fn clear_multipliers(&mut self) {
        self.scale_multipliers(0.0);
    }

    fn scale_multipliers(&mut self, factor: f64) {
        for p in &mut self.passes {
            for st in &mut p.state {
                st.lambda_pa *= factor;
            }
        }
    }

    /// Solves the static equilibrium of `model` at `u` (overwritten) again with this
    /// pair's multipliers taken away in `stages` equal parts (each stage one static
    /// solve from the last: removing them at once drops the normal pressure at the
    /// current gaps, and a sticking contact then slips in the first iterates), and
    /// leaves none: the state, displacement and friction history of the penalty alone,
    /// in which time steps continue in equilibrium. If the penalty alone penetrates
    /// beyond the gap tolerance, the static solve's own multiplier updates bring some
    /// back, and they are cleared at the end all the same (the first time step then
    /// starts slightly out of equilibrium). Returns the Newton reports of the solves.
    pub fn settle(
        &mut self,
        model: &mut SolidModel,
        u: &mut [f64],
        stages: usize,
        options: voxrs_fem::NewtonOptions,
    ) -> voxrs_fem::Result<Vec<voxrs_fem::NewtonReport>> {
        if stages == 0 {
            return Err(FemError::InvalidInput(
                "contact settle: stages = 0 is not allowed (must be >= 1)".into(),
            ));
        }
        let mut reports = Vec::new();
        for k in 1..=stages {
            // after the last commit lambda = p_N: keep the fraction 1 - k / stages of it
            self.scale_multipliers(1.0 - k as f64 / stages as f64);
            let rep = voxrs_fem::solid::solve_static_with(
                model,
                u,
                1,
                options,
                &mut [self as &mut dyn SolidContribution],
            )?;
            reports.extend(rep.steps);
        }
        self.clear_multipliers();
        Ok(reports)
    }

    /// Changes the friction coefficient (>= 0).
    pub fn set_friction(&mut self, mu: f64) -> Result<()> {
        let o = ContactOptions {
            friction_coefficient: mu,
            ..self.options
        };
        o.validate()?;
        self.options = o;
        Ok(())
    }

    /// Evaluates all passes at `u`: fills `eval`, the side resultants and, if given,
    /// adds `-F` to `force` and `-dF/du` to `tangent`.
    ///
    /// With `reference` (the displacement of the committed state), the element of each
    /// node closed there is its committed one (the same master segment) linearized
    /// about `reference`: force `F(x_ref) + dF/dx(x_ref) (x - x_ref)`, tangent
    /// `dF/dx(x_ref)` (see [`SolidContribution::add_force_predicted`]).
    fn evaluate(
        &mut self,
        model: &SolidModel,
        u: &[f64],
        reference: Option<&[f64]>,
        mut force: Option<&mut [f64]>,
        mut tangent: Option<&mut [f64]>,
    ) -> Result<()> {
        let n_dofs = model.n_dofs();
        if u.len() != n_dofs || reference.is_some_and(|r| r.len() != n_dofs) {
            return Err(ContactError::InvalidInput(format!(
                "displacement of length {} for a model with {n_dofs} dofs",
                u.len()
            )));
        }
        let mesh = model.mesh();
        let x = |n: usize| {
            let p = mesh.node(n);
            [p[0] + u[2 * n], p[1] + u[2 * n + 1]]
        };
        let u_ref = reference.unwrap_or(u);
        let x_ref = |n: usize| {
            let p = mesh.node(n);
            [p[0] + u_ref[2 * n], p[1] + u_ref[2 * n + 1]]
        };
        let pattern = model.pattern().clone();
        let mu = self.options.friction_coefficient;
        self.side_force.iter_mut().for_each(|f| *f = [0.0; 2]);
        for nf in &mut self.node_force {
            nf.iter_mut().for_each(|f| *f = [0.0; 2]);
        }
        for ns in &mut self.node_master_status {
            ns.iter_mut().for_each(|s| *s = ContactStatus::Open);
        }
        for pi in 0..self.passes.len() {
            let (slave, master, weight) = {
                let p = &self.passes[pi];
                (p.slave, p.master, p.weight)
            };
            if let Some(m) = master {
                self.ends.clear();
                for &[a, b] in &self.sides[m].segments {
                    self.ends.push((x(a), x(b)));
                }
                self.grid.rebuild(&self.ends, self.radius_m);
            }
            let ss = &self.sides[slave];
            for k in 0..ss.nodes.len() {
                let node = ss.nodes[k];
                let xs = x(node);
                // slave normal: mean of its segments' normals
                let mut ns = [0.0, 0.0];
                for &s in &ss.node_segments[k] {
                    let n = ss.normal(s, &x);
                    ns = [ns[0] + n[0], ns[1] + n[1]];
                }
                let nl = ns[0].hypot(ns[1]).max(f64::MIN_POSITIVE);
                self.node_normal[slave][k] = [ns[0] / nl, ns[1] / nl];
                // (master segment or None for rigid, x1, x2)
                let found: Option<(Option<usize>, [f64; 2], [f64; 2])> = match master {
                    None => {
                        let r = self.rigid.as_ref().ok_or_else(|| {
                            ContactError::InvalidInput("internal: rigid pass without line".into())
                        })?;
                        let n = r.normal;
                        if ns[0] * n[0] + ns[1] * n[1] < 0.0 {
                            let tau = [-n[1], n[0]];
                            Some((
                                None,
                                r.point_m,
                                [r.point_m[0] + tau[0], r.point_m[1] + tau[1]],
                            ))
                        } else {
                            None
                        }
                    }
                    Some(m) => {
                        let ms = &self.sides[m];
                        let committed = self.passes[pi].state[k].prev_segment.map(|(s, _)| s);
                        let mut best: Option<(usize, f64)> = None;
                        for s in self.grid.candidates(xs) {
                            let (a, b) = self.ends[s];
                            let t = [b[0] - a[0], b[1] - a[1]];
                            let l2 = t[0] * t[0] + t[1] * t[1];
                            if l2 <= 0.0 {
                                continue;
                            }
                            let d = [xs[0] - a[0], xs[1] - a[1]];
                            let xi = (d[0] * t[0] + d[1] * t[1]) / l2;
                            if !(-XI_MARGIN..=1.0 + XI_MARGIN).contains(&xi) {
                                continue;
                            }
                            let l = l2.sqrt();
                            let nm = [t[1] / l, -t[0] / l];
                            if ns[0] * nm[0] + ns[1] * nm[1] >= 0.0 {
                                continue;
                            }
                            let g = d[0] * nm[0] + d[1] * nm[1];
                            if g.abs() > self.radius_m {
                                continue;
                            }
                            // The segment of the committed state keeps the node while
                            // it projects within it: a node on a master node (matching
                            // meshes, the mirrored folds) would otherwise flip between
                            // the two segments with round-off, from one Newton iterate
                            // to the next, and its friction slip would be measured from
                            // a point of another segment, held fixed (an inconsistent
                            // tangent: Newton then converged linearly, by a factor of
                            // about 0.45 an iteration, in the fold transient).
                            if committed == Some(s) && (-XI_KEEP..=1.0 + XI_KEEP).contains(&xi) {
                                best = Some((s, g));
                                break;
                            }
                            let closer = match best {
                                None => true,
                                Some((_, gb)) => g.abs() < gb.abs(),
                            };
                            if closer {
                                best = Some((s, g));
                            }
                        }
                        best.map(|(s, _)| {
                            let [a, b] = ms.segments[s];
                            (Some(s), x(a), x(b))
                        })
                    }
                };
                let pass = &self.passes[pi];
                let st = pass.state[k];
                // closed at the committed state: its element there, linearized
                // (positions at the reference, and the current ones of the same nodes)
                let linearized = match (reference.is_some() && st.closed, master) {
                    (false, _) => None,
                    (true, Some(m)) => st.prev_segment.map(|(ps, _)| {
                        let [a, b] = self.sides[m].segments[ps];
                        (Some(ps), x_ref(node), x_ref(a), x_ref(b), [x(a), x(b)])
                    }),
                    (true, None) => self.rigid.as_ref().map(|r| {
                        let tau = [-r.normal[1], r.normal[0]];
                        let x2 = [r.point_m[0] + tau[0], r.point_m[1] + tau[1]];
                        (None, x_ref(node), r.point_m, x2, [r.point_m, x2])
                    }),
                };
                let (seg, xs_eval, x1, x2, masters_now) = match (linearized, found) {
                    (Some(l), _) => l,
                    (None, Some((seg, x1, x2))) => (seg, xs, x1, x2, [x1, x2]),
                    (None, None) => {
                        self.passes[pi].eval[k] = NodeEval::default();
                        continue;
                    }
                };
                let prev = match (seg, st.prev_segment, st.prev_point) {
                    (None, _, Some(p)) => PrevPoint::Fixed(p),
                    (Some(s), Some((ps, xi)), _) if ps == s => PrevPoint::SameSegment(xi),
                    (Some(_), Some((ps, xi)), _) => {
                        let m = master.unwrap_or(0);
                        let [a, b] = self.sides[m].segments[ps];
                        let (pa, pb) = (x(a), x(b));
                        PrevPoint::Fixed([
                            pa[0] + xi * (pb[0] - pa[0]),
                            pa[1] + xi * (pb[1] - pa[1]),
                        ])
                    }
                    _ => PrevPoint::None,
                };
                let params = KernelParams {
                    weight_m: weight * ss.tributary_m[k],
                    lambda_pa: st.lambda_pa,
                    eps_n: self.eps_n * self.penalty_scale,
                    eps_t: self.eps_t,
                    mu,
                    prev,
                    t_prev_pa: st.traction_pa,
                    margin: if master.is_some() { XI_MARGIN } else { 0.0 },
                };
                let xk = [xs_eval[0], xs_eval[1], x1[0], x1[1], x2[0], x2[1]];
                let mut jac = [[0.0; 6]; 6];
                let want_jac = tangent.is_some() || linearized.is_some();
                let out = node_segment(xk, &params, want_jac.then_some(&mut jac));
                let mut f6 = out.force;
                if linearized.is_some() {
                    let [m1, m2] = masters_now;
                    let now = [xs[0], xs[1], m1[0], m1[1], m2[0], m2[1]];
                    for i in 0..6 {
                        for j in 0..6 {
                            f6[i] += jac[i][j] * (now[j] - xk[j]);
                        }
                    }
                }
                let xi = out.xi;
                let point = [x1[0] + xi * (x2[0] - x1[0]), x1[1] + xi * (x2[1] - x1[1])];
                self.passes[pi].eval[k] = NodeEval {
                    out,
                    segment: seg,
                    point,
                    projected: true,
                };
                if !out.status.is_closed() {
                    continue;
                }
                // dofs of the kernel's 6 unknowns (rigid: only the slave's 2)
                let mut dofs = [usize::MAX; 6];
                dofs[0] = 2 * node;
                dofs[1] = 2 * node + 1;
                if let (Some(m), Some(s)) = (master, seg) {
                    let [a, b] = self.sides[m].segments[s];
                    dofs[2..].copy_from_slice(&[2 * a, 2 * a + 1, 2 * b, 2 * b + 1]);
                    let fs = &mut self.side_force[m];
                    fs[0] += f6[2] + f6[4];
                    fs[1] += f6[3] + f6[5];
                    for (j, nd) in [a, b].into_iter().enumerate() {
                        if let Ok(km) = self.sides[m].nodes.binary_search(&nd) {
                            let f = &mut self.node_force[m][km];
                            f[0] += f6[2 + 2 * j];
                            f[1] += f6[3 + 2 * j];
                            let ms = &mut self.node_master_status[m][km];
                            if *ms != ContactStatus::Slip {
                                *ms = out.status;
                            }
                        }
                    }
                }
                let fs = &mut self.side_force[slave];
                fs[0] += f6[0];
                fs[1] += f6[1];
                let f = &mut self.node_force[slave][k];
                f[0] += f6[0];
                f[1] += f6[1];
                let nk = if master.is_some() { 6 } else { 2 };
                if let Some(f) = force.as_deref_mut() {
                    for i in 0..nk {
                        f[dofs[i]] -= f6[i];
                    }
                }
                if let Some(t) = tangent.as_deref_mut() {
                    for i in 0..nk {
                        for j in 0..nk {
                            let slot = pattern.find(dofs[i], dofs[j]).ok_or_else(|| {
                                ContactError::InvalidInput(format!(
                                    "node {node} of '{}' touches a segment whose coupling is not \
                                     reserved (raise reach_m, or leave it unset)",
                                    ss.tag
                                ))
                            })?;
                            t[slot] -= jac[i][j];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Largest violation of the contact conditions at the last evaluation [m]: the
    /// penetration of a closed node, or the gap at which its multiplier alone still
    /// holds it closed (a force at a distance, which in dynamics pushes separating
    /// bodies apart with energy they never had), over the nodes that project within
    /// their master segment.
    fn max_violation(&self) -> f64 {
        self.passes
            .iter()
            .flat_map(|p| p.eval.iter())
            .filter(|e| e.out.status.is_closed() && e.in_segment())
            .map(|e| e.out.gap_m.abs())
            .fold(0.0, f64::max)
    }

    /// Largest penetration of the last evaluation [m], over the closed nodes that
    /// project within their master segment (a node beyond the end of the master
    /// surface does not penetrate it).
    fn max_penetration(&self) -> f64 {
        self.passes
            .iter()
            .flat_map(|p| p.eval.iter())
            .filter(|e| e.out.status.is_closed() && e.in_segment())
            .map(|e| (-e.out.gap_m).max(0.0))
            .fold(0.0, f64::max)
    }

    /// The results at the last evaluation (after a step: at its accepted state).
    pub fn results(&self) -> ContactResults {
        let surfaces = self
            .sides
            .iter()
            .enumerate()
            .map(|(si, side)| {
                let pass = self.passes.iter().find(|p| p.slave == si);
                let n = side.nodes.len();
                let mut r = SurfaceResults {
                    tag: side.tag.clone(),
                    nodes: side.nodes.clone(),
                    gap_m: vec![f64::NAN; n],
                    pressure_pa: vec![0.0; n],
                    friction_traction_pa: vec![0.0; n],
                    status: vec![ContactStatus::Open; n],
                    segments: side.segments.clone(),
                    segment_pressure_pa: vec![0.0; side.segments.len()],
                    segment_status: vec![ContactStatus::Open; side.segments.len()],
                    contact_elements: 0,
                    contact_length_m: 0.0,
                    force_n_per_m: self.side_force[si],
                };
                if let Some(p) = pass {
                    for (k, e) in p.eval.iter().enumerate() {
                        if e.projected {
                            r.gap_m[k] = e.out.gap_m;
                        }
                        r.status[k] = if e.out.status.is_closed() {
                            e.out.status
                        } else {
                            self.node_master_status[si][k]
                        };
                    }
                }
                for k in 0..n {
                    let f = self.node_force[si][k];
                    let nn = self.node_normal[si][k];
                    let fnorm = -(f[0] * nn[0] + f[1] * nn[1]);
                    let ftan = f[0] * nn[1] - f[1] * nn[0];
                    if fnorm > 0.0 {
                        r.pressure_pa[k] = fnorm / side.tributary_m[k];
                        r.friction_traction_pa[k] = ftan / side.tributary_m[k];
                    }
                }
                for (s, seg) in side.segments.iter().enumerate() {
                    let ks = seg.map(|nd| side.nodes.binary_search(&nd).unwrap_or(0));
                    r.segment_pressure_pa[s] = 0.5 * (r.pressure_pa[ks[0]] + r.pressure_pa[ks[1]]);
                    let st = [r.status[ks[0]], r.status[ks[1]]];
                    let closed = st.iter().filter(|s| s.is_closed()).count();
                    r.segment_status[s] = if st.contains(&ContactStatus::Slip) {
                        ContactStatus::Slip
                    } else if closed > 0 {
                        ContactStatus::Stick
                    } else {
                        ContactStatus::Open
                    };
                    if closed > 0 {
                        r.contact_elements += 1;
                    }
                    r.contact_length_m += side.segment_length_m[s] * closed as f64 / 2.0;
                }
                r
            })
            .collect();
        ContactResults {
            surfaces,
            max_penetration_m: self.max_penetration(),
            frictional_work_j_per_m: self.frictional_work_j_per_m,
        }
    }
}

impl SolidContribution for ContactPair {
    fn couplings(&self, model: &SolidModel) -> voxrs_fem::Result<Vec<Vec<usize>>> {
        let mesh = model.mesh();
        let mut groups = Vec::new();
        for p in &self.passes {
            let Some(m) = p.master else { continue };
            let (ss, ms) = (&self.sides[p.slave], &self.sides[m]);
            for &n in &ss.nodes {
                let xn = mesh.node(n);
                for &[a, b] in &ms.segments {
                    if let Some(reach) = self.options.reach_m {
                        let (_, q) = crate::geometry::closest_point_on_segment(
                            xn,
                            mesh.node(a),
                            mesh.node(b),
                        );
                        if (xn[0] - q[0]).hypot(xn[1] - q[1]) > reach {
                            continue;
                        }
                    }
                    groups.push(vec![2 * n, 2 * n + 1, 2 * a, 2 * a + 1, 2 * b, 2 * b + 1]);
                }
            }
        }
        Ok(groups)
    }

    fn add_force(
        &mut self,
        model: &SolidModel,
        u: &[f64],
        force: &mut [f64],
        tangent: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        self.evaluate(model, u, None, Some(force), tangent)
            .map_err(FemError::from)
    }

    fn add_force_predicted(
        &mut self,
        model: &SolidModel,
        u_committed: &[f64],
        u: &[f64],
        force: &mut [f64],
        tangent: Option<&mut [f64]>,
    ) -> voxrs_fem::Result<()> {
        self.evaluate(model, u, Some(u_committed), Some(force), tangent)
            .map_err(FemError::from)
    }

    fn augment(&mut self, model: &SolidModel, u: &[f64], dt_s: f64) -> voxrs_fem::Result<bool> {
        self.evaluate(model, u, None, None, None)?;
        if dt_s > 0.0 && !self.options.augment_in_time_steps {
            return Ok(true);
        }
        let pen = self.max_violation();
        if pen <= self.gap_tolerance_m {
            return Ok(true);
        }
        if self.augmentations >= self.options.max_augmentations {
            return Err(ContactError::Augmentation(format!(
                "the gap of a closed node is still {pen:.3e} m after {} multiplier updates (tolerance \
                 {:.3e} m); raise penalty_factor (now {}), max_augmentations, or gap_tolerance_m",
                self.augmentations, self.gap_tolerance_m, self.options.penalty_factor
            ))
            .into());
        }
        for p in &mut self.passes {
            for (st, e) in p.state.iter_mut().zip(&p.eval) {
                // Uzawa, except beyond the ends of the master segments (the margin),
                // where the node is held by the penalty alone: there the two passes
                // fight over a corner (one penetrating, the other apart) and the
                // multipliers would drift by only eps_N g per update.
                st.lambda_pa = if e.out.status.is_closed() && e.in_segment() {
                    e.out.pressure_pa
                } else {
                    0.0
                };
            }
        }
        // Where the two passes disagree (faces not parallel over a cell), each update
        // moves the multipliers by only eps_N g: if the penetration has not fallen to
        // a quarter, the penalty of this step doubles (up to 64 times), the classic
        // penalty update of augmented-Lagrangian methods.
        if pen > 0.25 * self.last_penetration_m && self.penalty_scale < 64.0 {
            self.penalty_scale *= 2.0;
        }
        self.last_penetration_m = pen;
        self.augmentations += 1;
        Ok(false)
    }

    fn commit(&mut self, model: &SolidModel, u: &[f64], dt_s: f64) -> voxrs_fem::Result<()> {
        self.evaluate(model, u, None, None, None)?;
        let eps_t = self.eps_t;
        let mut work = 0.0;
        for p in &mut self.passes {
            let ss = &self.sides[p.slave];
            for (k, (st, e)) in p.state.iter_mut().zip(&p.eval).enumerate() {
                let closed = e.out.status.is_closed();
                if closed && self.options.friction_coefficient > 0.0 {
                    // plastic slip = total slip - elastic part (t_n - t) / eps_T
                    let dgp = e.out.slip_m + (e.out.traction_pa - st.traction_pa) / eps_t;
                    work += p.weight * ss.tributary_m[k] * (-e.out.traction_pa * dgp);
                }
                st.traction_pa = if closed { e.out.traction_pa } else { 0.0 };
                st.closed = closed;
                // A static load step starts from the last multipliers (fewer updates).
                // A time step starts from none: a multiplier carried into a step in
                // which the bodies separate pushes them on until g = lambda / eps_N,
                // doing work that no potential accounts for (energy gained at every
                // impact); within the step the updates stop at the gap tolerance.
                st.lambda_pa = if closed && dt_s == 0.0 {
                    e.out.pressure_pa
                } else {
                    0.0
                };
                st.prev_segment = match (e.projected, e.segment) {
                    (true, Some(s)) => Some((s, e.out.xi)),
                    _ => None,
                };
                st.prev_point = if e.projected && e.segment.is_none() {
                    Some(e.point)
                } else {
                    None
                };
            }
        }
        self.frictional_work_j_per_m += work;
        self.augmentations = 0;
        self.penalty_scale = 1.0;
        self.last_penetration_m = f64::INFINITY;
        Ok(())
    }

    fn snapshot(&self) -> Option<Box<dyn Any + Send + Sync>> {
        Some(Box::new(self.clone()))
    }

    /// The committed history of every slave node (multiplier, friction's stick point
    /// and traction, closed flag), the frictional work, the friction coefficient, the
    /// step's augmentation state, and the last evaluation (so that
    /// [`ContactPair::results`] after a restore is what it was).
    fn save_state(&self, w: &mut StateWriter) -> voxrs_fem::Result<()> {
        w.section("contact");
        w.f64(self.options.friction_coefficient);
        w.f64(self.frictional_work_j_per_m);
        w.usize(self.augmentations);
        w.f64(self.penalty_scale);
        w.f64(self.last_penetration_m);
        w.usize(self.passes.len());
        for p in &self.passes {
            w.usize(p.state.len());
            for st in &p.state {
                w.f64(st.lambda_pa);
                match st.prev_segment {
                    Some((k, xi)) => {
                        w.bool(true);
                        w.usize(k);
                        w.f64(xi);
                    }
                    None => w.bool(false),
                }
                match st.prev_point {
                    Some(q) => {
                        w.bool(true);
                        w.f64(q[0]);
                        w.f64(q[1]);
                    }
                    None => w.bool(false),
                }
                w.f64(st.traction_pa);
                w.bool(st.closed);
            }
            for e in &p.eval {
                let o = &e.out;
                w.u8(o.status.code());
                for v in [o.gap_m, o.xi, o.pressure_pa, o.traction_pa, o.slip_m] {
                    w.f64(v);
                }
                for v in o.force {
                    w.f64(v);
                }
                w.opt_usize(e.segment);
                w.f64(e.point[0]);
                w.f64(e.point[1]);
                w.bool(e.projected);
            }
        }
        w.points(&self.side_force);
        for k in 0..self.sides.len() {
            w.points(&self.node_force[k]);
            w.points(&self.node_normal[k]);
            w.usize(self.node_master_status[k].len());
            for s in &self.node_master_status[k] {
                w.u8(s.code());
            }
        }
        Ok(())
    }

    fn load_state(&mut self, r: &mut StateReader) -> voxrs_fem::Result<()> {
        let bad = |m: String| FemError::Checkpoint(format!("contact: {m}"));
        let status = |r: &mut StateReader, what: &str| -> voxrs_fem::Result<ContactStatus> {
            match r.u8(what)? {
                0 => Ok(ContactStatus::Open),
                1 => Ok(ContactStatus::Stick),
                2 => Ok(ContactStatus::Slip),
                c => Err(bad(format!(
                    "'{what}' has status code {c} (0, 1 or 2 allowed)"
                ))),
            }
        };
        r.section("contact")?;
        let mu = r.f64("contact.friction_coefficient")?;
        let work = r.f64("contact.frictional_work")?;
        let augmentations = r.usize("contact.augmentations")?;
        let penalty_scale = r.f64("contact.penalty_scale")?;
        let last_penetration = r.f64("contact.last_penetration")?;
        let n_passes = r.usize("contact.passes")?;
        if n_passes != self.passes.len() {
            return Err(bad(format!(
                "{n_passes} passes in the checkpoint where this pair has {}",
                self.passes.len()
            )));
        }
        let mut passes = self.passes.clone();
        for (pi, p) in passes.iter_mut().enumerate() {
            let n = r.usize("contact.pass nodes")?;
            if n != p.state.len() {
                return Err(bad(format!(
                    "pass {pi} has {n} slave nodes in the checkpoint where this pair has {}",
                    p.state.len()
                )));
            }
            let n_master = p.master.map_or(0, |m| self.sides[m].segments.len());
            for st in p.state.iter_mut() {
                st.lambda_pa = r.f64("contact.multiplier")?;
                st.prev_segment = if r.bool("contact.segment")? {
                    let k = r.usize("contact.segment")?;
                    if k >= n_master {
                        return Err(bad(format!(
                            "pass {pi}: master segment {k} (the master has {n_master})"
                        )));
                    }
                    Some((k, r.f64("contact.xi")?))
                } else {
                    None
                };
                st.prev_point = if r.bool("contact.point")? {
                    Some([r.f64("contact.point")?, r.f64("contact.point")?])
                } else {
                    None
                };
                st.traction_pa = r.f64("contact.traction")?;
                st.closed = r.bool("contact.closed")?;
            }
            for e in p.eval.iter_mut() {
                let st = status(r, "contact.eval.status")?;
                let mut v = [0.0; 5];
                for x in v.iter_mut() {
                    *x = r.f64("contact.eval")?;
                }
                let mut force = [0.0; 6];
                for x in force.iter_mut() {
                    *x = r.f64("contact.eval.force")?;
                }
                let segment = r.opt_usize("contact.eval.segment")?;
                if segment.is_some_and(|k| k >= n_master) {
                    return Err(bad(format!(
                        "pass {pi}: evaluated on a segment out of range"
                    )));
                }
                let point = [r.f64("contact.eval.point")?, r.f64("contact.eval.point")?];
                let projected = r.bool("contact.eval.projected")?;
                *e = NodeEval {
                    out: KernelOut {
                        status: st,
                        gap_m: v[0],
                        xi: v[1],
                        pressure_pa: v[2],
                        traction_pa: v[3],
                        slip_m: v[4],
                        force,
                    },
                    segment,
                    point,
                    projected,
                };
            }
        }
        let side_force = r.points_exact("contact.side_force", self.sides.len())?;
        let mut node_force = Vec::with_capacity(self.sides.len());
        let mut node_normal = Vec::with_capacity(self.sides.len());
        let mut node_master_status = Vec::with_capacity(self.sides.len());
        for side in &self.sides {
            let n = side.nodes.len();
            node_force.push(r.points_exact("contact.node_force", n)?);
            node_normal.push(r.points_exact("contact.node_normal", n)?);
            let m = r.usize("contact.node_master_status")?;
            if m != n {
                return Err(bad(format!(
                    "surface '{}' has {m} nodes in the checkpoint where this pair has {n}",
                    side.tag
                )));
            }
            node_master_status.push(
                (0..n)
                    .map(|_| status(r, "contact.node_master_status"))
                    .collect::<voxrs_fem::Result<Vec<_>>>()?,
            );
        }
        self.set_friction(mu).map_err(FemError::from)?;
        self.passes = passes;
        self.frictional_work_j_per_m = work;
        self.augmentations = augmentations;
        self.penalty_scale = penalty_scale;
        self.last_penetration_m = last_penetration;
        self.side_force = side_force;
        self.node_force = node_force;
        self.node_normal = node_normal;
        self.node_master_status = node_master_status;
        Ok(())
    }

    fn restore(&mut self, snapshot: &(dyn Any + Send + Sync)) -> voxrs_fem::Result<()> {
        match snapshot.downcast_ref::<ContactPair>() {
            Some(s) => {
                self.clone_from(s);
                Ok(())
            }
            None => Err(voxrs_fem::FemError::InvalidInput(
                "contact pair restored from a snapshot of another kind".into(),
            )),
        }
    }

    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
