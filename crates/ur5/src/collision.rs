//! The arm's collision model: capsules fixed to DH frames, the cutter box on
//! the flange (split into its body and its jaws), and self-collision pairs.
//!
//! The jaws are the front of the box: two blades (the ±y walls, flange
//! frame) around a slot `jaw_opening` wide, open at the front face (+z, the
//! *mouth*) and at the ±x sides, closed at the back by the tool body. The
//! branch being cut (the *target*, when the caller names one) may sit in the
//! slot: it is checked against the blades and the tool body only. Every
//! other obstacle, and the target when none is named, is checked against
//! the whole jaw box.
//!
//! Distances are exact or certified lower bounds: capsule–sphere,
//! capsule–capsule and capsule–box by closed forms, capsule–cylinder by the
//! exact cylinder kernel of `kinoplan-geom` (closed form on the lateral
//! surface, certified lower bound at the caps), box–cylinder by certified
//! GJK. Clearance is never over-estimated.

use kinoplan_geom::shapes::{Obb, SignedDistance, Witness};
use kinoplan_geom::{Aabb, Against, Capsule, Mat3, ObstacleId, ObstacleSet, Part, Vec3};
use nalgebra::Point3;

use crate::fk::Pose;

/// One capsule of the arm, fixed to a DH frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkCapsule {
    /// Name, unique in the model (used in reports and self-collision pairs).
    pub name: String,
    /// DH frame it is fixed to: 0 = base, i = after joint i, 6 = flange.
    pub frame: usize,
    /// First end point, in that frame, m.
    pub a: Vec3,
    /// Second end point, in that frame, m.
    pub b: Vec3,
    /// Radius, m.
    pub radius: f64,
}

/// A part of the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Body {
    /// A capsule, by index in [`CollisionModel::capsules`].
    Link(usize),
    /// The cutter box behind its jaws.
    Tool,
    /// The cutter's jaws: the front of the box, where a branch to be cut sits
    /// (against the target: their blades).
    Jaws,
}

/// Which obstacles a clearance query measures, and how it meets the branch
/// being cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Among {
    /// Every obstacle; obstacle `slot`, if given, may sit in the jaws' slot
    /// (the jaws meet it through their blades only).
    All {
        /// The obstacle the slot may hold.
        slot: Option<usize>,
    },
    /// Every obstacle but this one.
    AllBut(usize),
    /// Only obstacle `index`; `slot` says whether it may sit in the slot.
    Only {
        /// The obstacle.
        index: usize,
        /// May it sit in the jaws' slot?
        slot: bool,
    },
}

/// The arm's nearest approach to an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmClearance {
    /// Signed distance, m (negative when penetrating; +∞ without obstacles).
    pub distance: f64,
    /// The arm part.
    pub body: Body,
    /// The obstacle.
    pub obstacle: Option<ObstacleId>,
}

/// The arm's nearest approach to itself over the checked pairs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfClearance {
    /// Signed distance, m (+∞ without pairs).
    pub distance: f64,
    /// The closest pair.
    pub pair: Option<(Body, Body)>,
}

/// One distance of the arm's clearance: a part against one obstacle, or a
/// self-collision pair. The clearance is the smallest of many such
/// distances; each is smooth where the clearance is not, which is what a
/// gradient of the clearance needs (see
/// [`CollisionModel::term_distance`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClearanceTerm {
    /// A part against an obstacle shape.
    Obstacle {
        /// The part.
        body: Body,
        /// The obstacle, an index into the set's shapes.
        obstacle: usize,
        /// The obstacle sits in the jaws' slot (then the jaws meet it
        /// through their blades only).
        slot: bool,
    },
    /// A self-collision pair.
    Pair(Body, Body),
}

/// The collision model of an arm with its cutter.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionModel {
    /// The link capsules.
    pub capsules: Vec<LinkCapsule>,
    /// Centre of the cutter box in the flange frame, m.
    pub tool_center: Vec3,
    /// Half extents of the cutter box along the flange axes, m.
    pub tool_half_extents: Vec3,
    /// Depth of the jaws at the front (+z end) of the box, m.
    pub jaw_depth: f64,
    /// Width of the slot between the blades (along the flange y axis), m.
    pub jaw_opening: f64,
    /// Pairs checked for self-collision.
    pub self_pairs: Vec<(Body, Body)>,
}

/// The arm's shapes in the world at one configuration.
#[derive(Debug, Clone, Default)]
pub struct ArmGeometry {
    /// One per [`CollisionModel::capsules`].
    pub capsules: Vec<Capsule>,
    /// The cutter box behind the jaws.
    pub tool: Option<Obb>,
    /// The jaws.
    pub jaws: Option<Obb>,
    /// The jaws' two blades (the walls of the slot), when the slot is
    /// narrower than the box.
    pub blades: Option<[Obb; 2]>,
}

fn obb_in(pose: &Pose, center: Vec3, half: Vec3) -> Obb {
    Obb {
        center: (pose * Point3::from(center)).coords,
        rotation: Mat3::from(*pose.rotation.matrix()),
        half_extents: half,
    }
}

impl CollisionModel {
    /// A body's name for reports.
    pub fn body_name(&self, b: Body) -> &str {
        match b {
            Body::Link(i) => &self.capsules[i].name,
            Body::Tool => "tool",
            Body::Jaws => "jaws",
        }
    }

    /// The cutter box behind the jaws and the jaws, in the flange frame
    /// (centre, half extents).
    pub fn tool_parts(&self) -> [(Vec3, Vec3); 2] {
        let h = self.tool_half_extents;
        let depth = self.jaw_depth.min(2.0 * h.z);
        let body_half = Vec3::new(h.x, h.y, h.z - depth / 2.0);
        let jaw_half = Vec3::new(h.x, h.y, depth / 2.0);
        [
            (self.tool_center - Vec3::z() * (depth / 2.0), body_half),
            (self.tool_center + Vec3::z() * (h.z - depth / 2.0), jaw_half),
        ]
    }

    /// The two blades of the jaws in the flange frame (centre, half extents):
    /// the ±y walls of the jaw box outside the slot. `None` when the slot
    /// spans the box.
    pub fn blade_parts(&self) -> Option<[(Vec3, Vec3); 2]> {
        let [_, (jc, jh)] = self.tool_parts();
        let w = (self.jaw_opening / 2.0).min(jh.y);
        let t = (jh.y - w) / 2.0;
        (t > 0.0 && jh.z > 0.0).then(|| {
            let half = Vec3::new(jh.x, t, jh.z);
            let off = Vec3::y() * (w + t);
            [(jc + off, half), (jc - off, half)]
        })
    }

    /// The world shapes for the DH frames `frames` (base .. flange), into `out`.
    pub fn geometry_into(&self, frames: &[Pose; 7], out: &mut ArmGeometry) {
        out.capsules.clear();
        for c in &self.capsules {
            let f = &frames[c.frame];
            out.capsules.push(Capsule {
                a: (f * Point3::from(c.a)).coords,
                b: (f * Point3::from(c.b)).coords,
                radius: c.radius,
            });
        }
        let [(bc, bh), _] = self.tool_parts();
        out.tool = (bh.z > 0.0).then(|| obb_in(&frames[6], bc, bh));
        out.jaws = self.jaws_in(&frames[6]);
        out.blades = self
            .blade_parts()
            .map(|parts| parts.map(|(c, h)| obb_in(&frames[6], c, h)));
    }

    /// The jaw box with the flange at `flange` (the [`ArmGeometry::jaws`]
    /// of [`Self::geometry_into`], computed alone).
    pub fn jaws_in(&self, flange: &Pose) -> Option<Obb> {
        let [_, (jc, jh)] = self.tool_parts();
        (jh.z > 0.0).then(|| obb_in(flange, jc, jh))
    }

    /// The world shapes for the DH frames `frames`.
    pub fn geometry(&self, frames: &[Pose; 7]) -> ArmGeometry {
        let mut g = ArmGeometry::default();
        self.geometry_into(frames, &mut g);
        g
    }

    /// The nearest approach of the arm to `obstacles`. Every part is checked
    /// against every obstacle, except that obstacle `target` (the branch
    /// being cut), when one is given, may sit in the jaws' slot: the jaws are
    /// checked against it through their blades only.
    pub fn clearance(
        &self,
        g: &ArmGeometry,
        obstacles: &ObstacleSet,
        target: Option<usize>,
    ) -> ArmClearance {
        self.clearance_below(g, obstacles, target, f64::INFINITY)
    }

    /// [`Self::clearance`] if it is below `upper`; otherwise `upper` with no
    /// obstacle. Obstacles farther than `upper` are not measured exactly, which
    /// makes "is the clearance at least X, and how much below X is it" cheap.
    pub fn clearance_below(
        &self,
        g: &ArmGeometry,
        obstacles: &ObstacleSet,
        target: Option<usize>,
        upper: f64,
    ) -> ArmClearance {
        self.clearance_among_below(g, obstacles, Among::All { slot: target }, upper)
    }

    /// The nearest approach of the arm to the obstacles `among` selects, if
    /// below `upper` (otherwise `upper` with no obstacle).
    pub fn clearance_among_below(
        &self,
        g: &ArmGeometry,
        obstacles: &ObstacleSet,
        among: Among,
        upper: f64,
    ) -> ArmClearance {
        // Parts in index order: the cutter first (jaws, tool, blades), then
        // the links from the wrist back to the base, the parts nearest the
        // tree first (the order a large set's BVH path visits them; a small
        // set's pairwise path visits the pairs by their box bounds, ties in
        // this order).
        let n = g.capsules.len();
        let body = |k: usize| match k {
            0 | 2 | 3 => Body::Jaws,
            1 => Body::Tool,
            k => Body::Link(n + 3 - k),
        };
        let (jaws, tool, blades, links) = match among {
            Among::All { slot } => (
                Against::AllBut(slot),
                Against::AllBut(None),
                slot.map(Against::Only),
                Against::AllBut(None),
            ),
            Among::AllBut(s) => {
                let a = Against::AllBut(Some(s));
                (a, a, None, a)
            }
            Among::Only { index, slot } => {
                let a = Against::Only(index);
                // With the slot, the jaws meet the target through their
                // blades only.
                (a, a, slot.then_some(a), a)
            }
        };
        let jaws_whole = !matches!(among, Among::Only { slot: true, .. });
        let blades_of = |i: usize| g.blades.as_ref().map(|b| &b[i]);
        let found = obstacles.parts_clearance_below(
            n + 4,
            |k| match k {
                0 => g
                    .jaws
                    .as_ref()
                    .filter(|_| jaws_whole)
                    .map(|b| (Part::Obb(b), jaws)),
                1 => g.tool.as_ref().map(|b| (Part::Obb(b), tool)),
                2 | 3 => blades.and_then(|a| blades_of(k - 2).map(|b| (Part::Obb(b), a))),
                k => Some((Part::Capsule(&g.capsules[n + 3 - k]), links)),
            },
            upper,
        );
        ArmClearance {
            distance: found.distance,
            body: found.obstacle.map_or(Body::Link(0), |_| body(found.part)),
            obstacle: found.obstacle,
        }
    }

    /// The distance of one term, measured as the clearance queries measure
    /// it (the same kernels; a term the queries would not measure, the
    /// jaws against a slot obstacle where the slot spans the whole box, is
    /// +∞), m.
    pub fn term_distance(
        &self,
        g: &ArmGeometry,
        obstacles: &ObstacleSet,
        term: ClearanceTerm,
    ) -> f64 {
        match term {
            ClearanceTerm::Pair(a, b) => self.body_pair_distance(g, a, b),
            ClearanceTerm::Obstacle {
                body,
                obstacle,
                slot,
            } => {
                let to_box =
                    |b: &Obb| obstacles.shape_obb_distance_below(obstacle, b, f64::INFINITY);
                match body {
                    Body::Link(i) => {
                        let c = &g.capsules[i];
                        obstacles.shapes()[obstacle].segment_distance_below(
                            &c.a,
                            &c.b,
                            f64::INFINITY,
                        ) - c.radius
                    }
                    Body::Tool => g.tool.as_ref().map_or(f64::INFINITY, to_box),
                    Body::Jaws if slot => self
                        .target_blades(g)
                        .map(to_box)
                        .fold(f64::INFINITY, f64::min),
                    Body::Jaws => g.jaws.as_ref().map_or(f64::INFINITY, to_box),
                }
            }
        }
    }

    /// The nearest points of one term, for its gradient: per body of the
    /// term its frame ([`Self::body_frame`]) and [`Witness`] (the body's
    /// nearest point, and the unit normal along which moving that point
    /// increases the term's distance; a pair's second body gets the
    /// opposite normal; an obstacle term's second entry is the obstacle, as
    /// frame 0, which no joint moves).
    /// `None` where no closed form gives the nearest points: box–box pairs,
    /// the jaws' blades against the branch in the slot, the cases
    /// [`kinoplan_geom::Shape::segment_witness`] and
    /// [`kinoplan_geom::Shape::obb_witness`] leave out, and parts that touch.
    pub fn term_witnesses(
        &self,
        g: &ArmGeometry,
        obstacles: &ObstacleSet,
        term: ClearanceTerm,
    ) -> Option<[(usize, Witness); 2]> {
        let obb = |x: Body| match x {
            Body::Tool => g.tool,
            Body::Jaws => g.jaws,
            Body::Link(_) => None,
        };
        // The other body's witness: its own point, the opposite normal.
        let facing = |w: &Witness, point: Vec3| Witness {
            point,
            normal: -w.normal,
        };
        match term {
            ClearanceTerm::Pair(a, b) => {
                let (wa, wb) = match (a, b) {
                    (Body::Link(i), Body::Link(j)) => {
                        let (p, q) = (&g.capsules[i], &g.capsules[j]);
                        let pair = kinoplan_geom::kernels::segment_segment(&p.a, &p.b, &q.a, &q.b);
                        let on_b = q.a + (q.b - q.a) * pair.t;
                        let wa = Witness::between(p.a + (p.b - p.a) * pair.s, on_b)?;
                        (wa, facing(&wa, on_b))
                    }
                    (Body::Link(i), other) | (other, Body::Link(i)) => {
                        let (c, o) = (&g.capsules[i], obb(other)?);
                        let wl = Witness::segment_box(&c.a, &c.b, &o)?;
                        let wo = facing(&wl, o.closest_point(&wl.point));
                        // In the order of the pair.
                        if matches!(a, Body::Link(_)) {
                            (wl, wo)
                        } else {
                            (wo, wl)
                        }
                    }
                    _ => return None,
                };
                Some([(self.body_frame(a), wa), (self.body_frame(b), wb)])
            }
            ClearanceTerm::Obstacle {
                body,
                obstacle,
                slot,
            } => {
                let shape = &obstacles.shapes()[obstacle];
                let w = match body {
                    Body::Link(i) => {
                        let c = &g.capsules[i];
                        shape.segment_witness(&c.a, &c.b)?
                    }
                    Body::Jaws if slot => return None,
                    Body::Tool | Body::Jaws => shape.obb_witness(&obb(body)?)?,
                };
                // The obstacle's entry: frame 0 moves with no joint.
                Some([(self.body_frame(body), w), (0, w)])
            }
        }
    }

    /// Does every part keep at least `margin` from `obstacles` (the jaws
    /// ignoring `target`)? Stops at the first part that does not.
    pub fn is_clear(
        &self,
        g: &ArmGeometry,
        obstacles: &ObstacleSet,
        margin: f64,
        target: Option<usize>,
    ) -> bool {
        for (part, except) in [(&g.jaws, target), (&g.tool, None)] {
            if let Some(b) = part
                && obstacles.obb_clearance_below(b, margin, except).distance < margin
            {
                return false;
            }
        }
        if let Some(t) = target
            && self
                .target_blades(g)
                .any(|blade| obstacles.shape_obb_distance_below(t, blade, margin) < margin)
        {
            return false;
        }
        g.capsules
            .iter()
            .rev()
            .all(|c| obstacles.segment_is_clear_except(&c.a, &c.b, margin + c.radius, None))
    }

    /// The parts of the jaws the target is checked against: the blades (none
    /// when the slot spans the whole box).
    fn target_blades<'g>(&self, g: &'g ArmGeometry) -> impl Iterator<Item = &'g Obb> {
        g.blades.iter().flatten()
    }

    /// Distance between two parts; values ≥ `bound` may be any value ≥ `bound`
    /// (bounding-sphere tests skip far pairs: the box's around a capsule's
    /// axis, or two capsules' spheres).
    fn body_pair_distance_below(&self, g: &ArmGeometry, a: Body, b: Body, bound: f64) -> f64 {
        let coarse = self.body_pair_coarse(g, a, b);
        if coarse >= bound {
            return coarse;
        }
        self.body_pair_distance(g, a, b)
    }

    /// A lower bound of the distance between two parts from bounding
    /// spheres (the box's around a capsule's axis, or two capsules'); −∞
    /// for two boxes.
    fn body_pair_coarse(&self, g: &ArmGeometry, a: Body, b: Body) -> f64 {
        let obb = |x: Body| match x {
            Body::Tool => g.tool,
            Body::Jaws => g.jaws,
            Body::Link(_) => None,
        };
        match (a, b) {
            (Body::Link(i), Body::Link(j)) => {
                // About the axes' midpoints, half an axis plus the radius.
                let (p, q) = (&g.capsules[i], &g.capsules[j]);
                let reach = |c: &Capsule| 0.5 * (c.b - c.a).norm() + c.radius;
                (0.5 * (p.a + p.b - q.a - q.b)).norm() - reach(p) - reach(q)
            }
            (Body::Link(i), other) | (other, Body::Link(i)) => {
                obb(other).map_or(f64::NEG_INFINITY, |o| {
                    let c = &g.capsules[i];
                    kinoplan_geom::kernels::point_segment_distance(&o.center, &c.a, &c.b)
                        - c.radius
                        - o.half_extents.norm()
                })
            }
            _ => f64::NEG_INFINITY,
        }
    }

    fn body_pair_distance(&self, g: &ArmGeometry, a: Body, b: Body) -> f64 {
        let obb = |x: Body| match x {
            Body::Tool => g.tool,
            Body::Jaws => g.jaws,
            Body::Link(_) => None,
        };
        match (a, b) {
            (Body::Link(i), Body::Link(j)) => {
                let (p, q) = (&g.capsules[i], &g.capsules[j]);
                kinoplan_geom::kernels::segment_segment(&p.a, &p.b, &q.a, &q.b).distance()
                    - p.radius
                    - q.radius
            }
            (Body::Link(i), other) | (other, Body::Link(i)) => {
                let c = &g.capsules[i];
                obb(other).map_or(f64::INFINITY, |o| o.segment_distance(&c.a, &c.b) - c.radius)
            }
            (x, y) => match (obb(x), obb(y)) {
                (Some(p), Some(q)) => kinoplan_geom::shapes::obb_obb_distance(&p, &q),
                _ => f64::INFINITY,
            },
        }
    }

    /// The nearest approach over the self-collision pairs.
    pub fn self_clearance(&self, g: &ArmGeometry) -> SelfClearance {
        self.self_clearance_below(g, f64::INFINITY)
    }

    /// [`Self::self_clearance`] if below `upper`; otherwise `upper`, no pair.
    pub fn self_clearance_below(&self, g: &ArmGeometry, upper: f64) -> SelfClearance {
        let mut best = SelfClearance {
            distance: upper,
            pair: None,
        };
        for &(a, b) in &self.self_pairs {
            let d = self.body_pair_distance_below(g, a, b, best.distance);
            if d < best.distance {
                best = SelfClearance {
                    distance: d,
                    pair: Some((a, b)),
                };
            }
        }
        best
    }

    /// The frame a body moves with: a capsule's own frame, the flange's (6)
    /// for the tool and the jaws.
    pub fn body_frame(&self, b: Body) -> usize {
        match b {
            Body::Link(i) => self.capsules[i].frame,
            Body::Tool | Body::Jaws => 6,
        }
    }

    /// [`Self::self_clearance_below`] per *lower frame*: `out[f]` is the
    /// nearest approach over the pairs whose nearer-the-base body moves with
    /// frame `f` (0 = base … 6 = flange), if below `upper`; otherwise
    /// `upper`. Such a pair moves relative to frame `f` only through the
    /// joints after it, which is what lets the motion validator bound its
    /// approach by those joints alone.
    pub fn self_clearance_by_frame_below(&self, g: &ArmGeometry, upper: f64) -> [f64; 7] {
        let mut out = [upper; 7];
        for &(a, b) in &self.self_pairs {
            let f = self.body_frame(a).min(self.body_frame(b));
            let d = self.body_pair_distance_below(g, a, b, out[f]);
            if d < out[f] {
                out[f] = d;
            }
        }
        out
    }

    /// Do all self-collision pairs keep at least `margin`?
    pub fn self_is_clear(&self, g: &ArmGeometry, margin: f64) -> bool {
        self.self_pairs
            .iter()
            .all(|&(a, b)| self.body_pair_distance_below(g, a, b, margin) >= margin)
    }

    /// An upper bound on how far any point of the arm's surface can be from
    /// the axis of joint `j` (0-based), over all configurations. Used to bound
    /// the motion of the arm between two configurations (see `kinoplan-plan`'s
    /// motion validator).
    ///
    /// The bounding sphere of the parts fixed to frame `f` (capsules, and
    /// on the flange the whole cutter box): centre in that frame and
    /// radius, m; `None` when no part is fixed to it.
    pub fn frame_sphere(&self, f: usize) -> Option<(Vec3, f64)> {
        let mut points: Vec<(Vec3, f64)> = self
            .capsules
            .iter()
            .filter(|c| c.frame == f)
            .flat_map(|c| [(c.a, c.radius), (c.b, c.radius)])
            .collect();
        if f == 6 && self.tool_half_extents.z > 0.0 {
            let (c, h) = (self.tool_center, self.tool_half_extents);
            points.extend(Aabb::new(c - h, c + h).corners().map(|p| (p, 0.0)));
        }
        if points.is_empty() {
            return None;
        }
        let lo = points
            .iter()
            .fold(Vec3::repeat(f64::INFINITY), |m, p| m.inf(&p.0));
        let hi = points
            .iter()
            .fold(Vec3::repeat(f64::NEG_INFINITY), |m, p| m.sup(&p.0));
        let center = (lo + hi) / 2.0;
        let radius = points
            .iter()
            .map(|(p, r)| (p - center).norm() + r)
            .fold(0.0, f64::max);
        Some((center, radius))
    }

    /// Joint j turns about z of frame j. A point fixed in frame k is reached
    /// from frame j's origin (on the axis) by the link translations
    /// d_i·z_i + a_i·x_{i+1} (i = j..k−1) and then its own offset. The distance
    /// from the axis is at most the sum of each piece's part perpendicular to
    /// the axis: a d_i along an axis parallel to joint j's (every twist between
    /// them zero, or π) contributes nothing, and so does the axial part of a
    /// point's own offset when frame k's z axis is parallel to joint j's.
    /// `alpha` are the DH twists, `a` and `d` the lengths.
    pub fn reach_from_joint(&self, a: &[f64; 6], d: &[f64; 6], alpha: &[f64; 6], j: usize) -> f64 {
        // Is z of frame `k` parallel to z of frame j?
        let parallel = |k: usize| (j..k).all(|m| alpha[m].sin().abs() < 1e-12);
        let chain = |k: usize| -> f64 {
            (j..k)
                .map(|i| a[i].abs() + if parallel(i) { 0.0 } else { d[i].abs() })
                .sum()
        };
        // Distance bound of a point p of frame k from the axis, past the chain.
        let own = |k: usize, p: &Vec3| {
            if parallel(k) {
                p.x.hypot(p.y)
            } else {
                p.norm()
            }
        };
        let mut r: f64 = 0.0;
        for c in &self.capsules {
            if c.frame <= j {
                continue; // fixed before joint j: does not move with it
            }
            let base = chain(c.frame);
            r = r.max(base + own(c.frame, &c.a).max(own(c.frame, &c.b)) + c.radius);
        }
        let corners = Aabb::new(
            self.tool_center - self.tool_half_extents,
            self.tool_center + self.tool_half_extents,
        )
        .corners();
        let tool = corners.iter().map(|p| own(6, p)).fold(0.0, f64::max);
        r.max(chain(6) + tool)
    }
}
