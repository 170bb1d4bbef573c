//! Obstacle sets: shapes plus optional workspace walls, behind a BVH (and,
//! for sets of at most [`PAIRWISE_SHAPES`] shapes, their boxes stored by
//! axis for the pairwise parts query).

use crate::Vec3;
use crate::arc::Arc3;
use crate::bvh::{Bvh, SegmentQuery};
use crate::kernels::{insertion_sort_by, segment_hits_aabb};
use crate::shapes::Aabb;
use crate::shapes::{Capsule, First, Obb, Shape, SignedDistance, Sphere, WorkspaceBox};

/// Which obstacle a distance was measured to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObstacleId {
    /// The shape with this index in the set (the order it was given in).
    Shape(usize),
    /// One of the workspace walls.
    Walls,
}

/// The nearest obstacle to a query and the signed distance to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Signed distance (negative when penetrating); `+∞` for an empty set.
    pub distance: f64,
    /// The obstacle it was measured to, `None` for an empty set.
    pub obstacle: Option<ObstacleId>,
}

impl Nearest {
    fn min_with(self, d: f64, id: ObstacleId) -> Nearest {
        if d < self.distance {
            Nearest {
                distance: d,
                obstacle: Some(id),
            }
        } else {
            self
        }
    }
}

/// A part of a moving body (an arm's link or tool), for
/// [`ObstacleSet::parts_clearance_below`].
#[derive(Debug, Clone, Copy)]
pub enum Part<'a> {
    /// A capsule.
    Capsule(&'a Capsule),
    /// An oriented box.
    Obb(&'a Obb),
}

impl Part<'_> {
    /// How far the part's surface lies beyond its query shape (a capsule's
    /// radius around its axis, 0 for a box), m.
    fn radius(&self) -> f64 {
        match self {
            Part::Capsule(c) => c.radius,
            Part::Obb(_) => 0.0,
        }
    }
}

/// The obstacles one part is measured against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Against {
    /// Every shape and the walls, but the shape with index `except`, if any.
    AllBut(Option<usize>),
    /// The shape with this index alone (no walls).
    Only(usize),
}

/// The nearest approach of several parts to the obstacles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartsNearest {
    /// Signed distance, m (the query's `upper` when nothing is nearer).
    pub distance: f64,
    /// The part, by the index the query gave it (0 when nothing is nearer).
    pub part: usize,
    /// The obstacle, `None` when nothing is nearer than `upper`.
    pub obstacle: Option<ObstacleId>,
}

/// The pairs whose first step gave only a lower bound, kept for the second
/// pass: (lower bound, part, shape, the first step's lower bound in the
/// query's units). A full buffer refines at once instead (the same value,
/// only less pruning).
struct Deferred {
    items: [(f64, usize, usize, f64); 32],
    len: usize,
}

/// At most this many shapes, a parts query measures every pair's box gap
/// first (see [`ObstacleSet::parts_clearance_below`]).
pub const PAIRWISE_SHAPES: usize = 16;

/// At most this many parts, a parts query of a small set measures every
/// pair first.
pub const PAIRWISE_PARTS: usize = 16;

/// The bounding boxes of a small set's shapes by axis, for measuring a
/// query box's gap to every shape at once; padded to [`PAIRWISE_SHAPES`]
/// with empty boxes, whose gap is +∞.
#[derive(Debug, Clone)]
struct PairBoxes {
    min: [[f64; PAIRWISE_SHAPES]; 3],
    max: [[f64; PAIRWISE_SHAPES]; 3],
}

impl PairBoxes {
    fn of(boxes: &[Aabb]) -> Option<Box<Self>> {
        (boxes.len() <= PAIRWISE_SHAPES).then(|| {
            let mut b = Box::new(Self {
                min: [[f64::INFINITY; PAIRWISE_SHAPES]; 3],
                max: [[f64::NEG_INFINITY; PAIRWISE_SHAPES]; 3],
            });
            for (i, x) in boxes.iter().enumerate() {
                for a in 0..3 {
                    b.min[a][i] = x.min[a];
                    b.max[a][i] = x.max[a];
                }
            }
            b
        })
    }

    /// The squared gap between `q` and every box (0 where they overlap):
    /// the box gaps of the BVH's queries, in one pass over the boxes.
    #[inline]
    fn gaps(&self, q: &Aabb, out: &mut [f64; PAIRWISE_SHAPES]) {
        let mut sum = [0.0; PAIRWISE_SHAPES];
        for a in 0..3 {
            let (lo, hi) = (q.min[a], q.max[a]);
            for (j, s) in sum.iter_mut().enumerate() {
                // Written as comparisons (not `f64::max`) so that they map
                // to vector instructions; no value here is NaN.
                let x = self.min[a][j] - hi;
                let y = lo - self.max[a][j];
                let g = if x > y { x } else { y };
                let g = if g > 0.0 { g } else { 0.0 };
                *s += g * g;
            }
        }
        *out = sum;
    }

    /// The squared gap between `q` and box `i` (0 where they overlap), as
    /// [`Self::gaps`] measures it.
    #[inline]
    fn gap(&self, q: &Aabb, i: usize) -> f64 {
        let mut sum = 0.0;
        for a in 0..3 {
            let x = self.min[a][i] - q.max[a];
            let y = q.min[a] - self.max[a][i];
            let g = if x > y { x } else { y };
            let g = if g > 0.0 { g } else { 0.0 };
            sum += g * g;
        }
        sum
    }

    /// Box `i` grown by `g` on every side (lower, upper corner).
    fn grown(&self, i: usize, g: f64) -> (Vec3, Vec3) {
        let c = |m: &[[f64; PAIRWISE_SHAPES]; 3], g: f64| {
            Vec3::new(m[0][i] + g, m[1][i] + g, m[2][i] + g)
        };
        (c(&self.min, -g), c(&self.max, g))
    }
}

/// The open pairs of a pairwise parts query sorted by their bounds; any
/// more are visited in index order.
const OPEN_PAIRS: usize = 32;

/// The running state of a parts query.
struct PartsSearch {
    /// The nearest exact value so far.
    best: PartsNearest,
    /// The pairs with bounds only.
    deferred: Deferred,
    /// The smallest upper bound over the deferred pairs: the minimum is at
    /// most this, so it prunes like an exact value (the pair that set it is
    /// refined in the second pass, its lower bound being below).
    prune: f64,
}

impl PartsSearch {
    fn new(upper: f64) -> Self {
        Self {
            best: PartsNearest {
                distance: upper,
                part: 0,
                obstacle: None,
            },
            deferred: Deferred {
                items: [(0.0, 0, 0, 0.0); 32],
                len: 0,
            },
            prune: upper,
        }
    }

    /// The bound below which a pair can still matter, m.
    fn bound(&self) -> f64 {
        self.best.distance.min(self.prune)
    }

    /// Keep `d` (part `k` against `id`) if it is the nearest so far.
    fn keep(&mut self, d: f64, k: usize, id: ObstacleId) {
        self.best.keep(d, k, id);
    }
}

impl PartsNearest {
    /// Become `d` (part `k` against `id`) if that is nearer.
    fn keep(&mut self, d: f64, k: usize, id: ObstacleId) {
        if d < self.distance {
            *self = PartsNearest {
                distance: d,
                part: k,
                obstacle: Some(id),
            };
        }
    }
}

/// A fixed set of obstacle shapes and, optionally, workspace walls.
///
/// All queries are exact or certified lower bounds (see [`SignedDistance`]), and
/// cost far less than one exact test per shape thanks to the BVH: a query only
/// opens the boxes it could come within the best distance (or margin) of. A
/// parts query against a small set measures every pair's box gap instead
/// (see [`ObstacleSet::parts_clearance_below`]).
#[derive(Debug, Clone, Default)]
pub struct ObstacleSet {
    shapes: Vec<Shape>,
    walls: Option<WorkspaceBox>,
    bvh: Bvh,
    /// The shapes' bounding boxes by axis, for small sets (the pairwise
    /// parts query).
    pair_boxes: Option<Box<PairBoxes>>,
    /// The shapes again, when every one is a sphere and there are at most
    /// [`FLAT_SPHERES`]: segment tests then run the exact test on each in
    /// turn, which costs less than the box tests that would prune it.
    spheres: Option<Box<[Sphere]>>,
}

/// The shapes as spheres, if every one is a sphere and there are at most
/// [`FLAT_SPHERES`].
fn flat_spheres(shapes: &[Shape]) -> Option<Box<[Sphere]>> {
    if shapes.len() > FLAT_SPHERES {
        return None;
    }
    shapes
        .iter()
        .map(|s| match s {
            Shape::Sphere(b) => Some(*b),
            _ => None,
        })
        .collect()
}

/// Up to this many shapes, a set of spheres only is tested against a
/// segment sphere by sphere instead of through its boxes.
pub const FLAT_SPHERES: usize = 16;

impl ObstacleSet {
    /// A set of `shapes`, with the inside of `walls` (if any) free.
    pub fn new(shapes: Vec<Shape>, walls: Option<WorkspaceBox>) -> Self {
        let boxes: Vec<_> = shapes.iter().map(|s| s.aabb()).collect();
        let bvh = Bvh::build(&boxes);
        let pair_boxes = PairBoxes::of(&boxes);
        let spheres = flat_spheres(&shapes);
        Self {
            shapes,
            walls,
            bvh,
            pair_boxes,
            spheres,
        }
    }

    /// The shapes, in the order given.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// The workspace walls, if any.
    pub fn walls(&self) -> Option<&WorkspaceBox> {
        self.walls.as_ref()
    }

    /// Signed distance from `p` to the nearest obstacle or wall.
    pub fn point_clearance(&self, p: &Vec3) -> Nearest {
        self.segment_clearance(p, p)
    }

    /// Minimum over the segment `[a, b]` of the signed distance to the nearest
    /// obstacle or wall.
    pub fn segment_clearance(&self, a: &Vec3, b: &Vec3) -> Nearest {
        self.segment_clearance_except(a, b, None)
    }

    /// As [`Self::segment_clearance`], ignoring the shape with index `except`.
    pub fn segment_clearance_except(&self, a: &Vec3, b: &Vec3, except: Option<usize>) -> Nearest {
        self.segment_clearance_below(a, b, f64::INFINITY, except)
    }

    /// The nearest obstacle (ignoring `except`) if its distance to the segment
    /// is below `upper`; otherwise `Nearest { distance: upper, obstacle: None }`.
    /// Lets a caller that already knows a closer obstacle skip the search.
    pub fn segment_clearance_below(
        &self,
        a: &Vec3,
        b: &Vec3,
        upper: f64,
        except: Option<usize>,
    ) -> Nearest {
        let mut best = Nearest {
            distance: upper,
            obstacle: None,
        };
        if let Some(w) = &self.walls {
            best = best.min_with(w.segment_distance(a, b), ObstacleId::Walls);
        }
        let q = SegmentQuery::new(*a, *b);
        let (d, item) = self.bvh.nearest(
            &q,
            |i, bound| {
                if Some(i) == except {
                    f64::INFINITY
                } else {
                    self.shapes[i].segment_distance_below(a, b, bound)
                }
            },
            best.distance,
        );
        if let Some(i) = item {
            best = best.min_with(d, ObstacleId::Shape(i));
        }
        best
    }

    /// Minimum over the arc of the signed distance to the nearest obstacle or
    /// wall: exact for spheres and the walls, a certified lower bound within
    /// `tolerance` for the other shapes (see [`Arc3::shape_distance_below`]).
    /// Never over-estimates the clearance.
    pub fn arc_clearance(&self, arc: &Arc3, tolerance: f64) -> Nearest {
        let mut best = Nearest {
            distance: f64::INFINITY,
            obstacle: None,
        };
        if let Some(w) = &self.walls {
            best = best.min_with(arc.walls_distance(w), ObstacleId::Walls);
        }
        let q = arc.aabb();
        let (d, item) = self.bvh.nearest(
            &q,
            |i, bound| arc.shape_distance_below(&self.shapes[i], tolerance, bound),
            best.distance,
        );
        if let Some(i) = item {
            best = best.min_with(d, ObstacleId::Shape(i));
        }
        best
    }

    /// Does the segment `[a, b]` keep at least `margin` from every obstacle and
    /// wall? Equivalent to `segment_clearance(a, b).distance >= margin`, but
    /// stops at the first obstacle closer than `margin`.
    pub fn segment_is_clear(&self, a: &Vec3, b: &Vec3, margin: f64) -> bool {
        self.segment_is_clear_except(a, b, margin, None)
    }

    /// Do the walls (if any) keep `margin` from the segment?
    #[inline]
    fn walls_clear(&self, a: &Vec3, b: &Vec3, margin: f64) -> bool {
        self.walls
            .as_ref()
            .is_none_or(|w| w.segment_distance(a, b) >= margin)
    }

    /// Into `out` (cleared first, in no particular order), the indices of
    /// the shapes a segment lying in the ball of `radius` around `center`
    /// may come within `margin` of: every shape whose bounding box is that
    /// close to the ball's bounding box (a superset, padded by 1e-9 of the
    /// scale of the coordinates and distances, so that neither rounding nor
    /// a segment ending on the sphere, to an ulp, can leave one out). With
    /// [`Self::segment_is_clear_among`]: the exact test of many short
    /// segments from one point (FPP's candidate steps from a node) against
    /// the few shapes near it instead of the whole set.
    pub fn near_ball(&self, center: &Vec3, radius: f64, margin: f64, out: &mut Vec<usize>) {
        out.clear();
        let pad = 1e-9 * (1.0 + center.amax() + radius.abs() + margin.abs());
        let r = radius.abs() + pad;
        let ball = Aabb::new(center.add_scalar(-r), center.add_scalar(r));
        self.bvh.any_within(
            &ball,
            |i, _| {
                out.push(i);
                false
            },
            margin + pad,
        );
    }

    /// [`Self::segment_is_clear`], testing the walls and the shapes `among`
    /// only: the same answer for a segment inside the ball (and with the
    /// margin) that [`Self::near_ball`] gave `among` for, as every other
    /// shape is farther than the margin from that ball.
    pub fn segment_is_clear_among(&self, a: &Vec3, b: &Vec3, margin: f64, among: &[usize]) -> bool {
        if !self.walls_clear(a, b, margin) {
            return false;
        }
        match &self.spheres {
            Some(spheres) => !among
                .iter()
                .any(|&i| spheres[i].segment_within(a, b, margin)),
            None => !among
                .iter()
                .any(|&i| self.shapes[i].segment_within(a, b, margin)),
        }
    }

    /// As [`Self::segment_is_clear`], ignoring the shape with index `except`.
    pub fn segment_is_clear_except(
        &self,
        a: &Vec3,
        b: &Vec3,
        margin: f64,
        except: Option<usize>,
    ) -> bool {
        if !self.walls_clear(a, b, margin) {
            return false;
        }
        if let Some(spheres) = &self.spheres {
            // The same exact test as through the BVH (whose boxes only ever
            // skip spheres this test finds clear).
            return !spheres
                .iter()
                .enumerate()
                .any(|(i, s)| Some(i) != except && s.segment_within(a, b, margin));
        }
        let q = SegmentQuery::new(*a, *b);
        !self.bvh.any_within(
            &q,
            |i, m| Some(i) != except && self.shapes[i].segment_within(a, b, m),
            margin,
        )
    }

    /// The nearest approach of several parts to the obstacles each is
    /// measured against, if below `upper` (otherwise `upper` with no
    /// obstacle): the minimum over parts `0..count`, where `part(k)` gives
    /// part `k` (or `None` to skip it) and what it is measured against.
    ///
    /// The same minimum as one query per part, found with fewer iterative
    /// searches: every pair first gets its closed-form step (see
    /// [`First`]), the exact values lower the best distance, and only the
    /// pairs whose lower bounds are still below it are refined, nearest
    /// bound first, while their bounds are below the best so far.
    ///
    /// Small sets (at most [`PAIRWISE_SHAPES`] shapes, [`PAIRWISE_PARTS`]
    /// parts) measure every pair's box gap first and visit the pairs
    /// nearest first, so that the first exact values are near the minimum
    /// and the box gaps alone settle most pairs; larger sets query the BVH
    /// part by part, in index order (put the parts likely nearest first).
    /// On an exact tie between pairs, the pair reported is the one visited
    /// first.
    pub fn parts_clearance_below<'a>(
        &self,
        count: usize,
        part: impl Fn(usize) -> Option<(Part<'a>, Against)>,
        upper: f64,
    ) -> PartsNearest {
        let mut s = PartsSearch::new(upper);
        if let Some(boxes) = self.pair_boxes.as_deref()
            && count <= PAIRWISE_PARTS
        {
            self.parts_pairwise(boxes, &mut s, count, &part);
        } else {
            self.parts_by_bvh(&mut s, count, &part);
        }
        self.refine_deferred(&mut s, &part)
    }

    /// [`Self::parts_clearance_below`] over the BVH, part by part.
    fn parts_by_bvh<'a>(
        &self,
        s: &mut PartsSearch,
        count: usize,
        part: &impl Fn(usize) -> Option<(Part<'a>, Against)>,
    ) {
        for k in 0..count {
            let Some((p, against)) = part(k) else {
                continue;
            };
            // A capsule's queries are its axis': its radius nearer.
            let grow = p.radius();
            let bound = s.bound();
            match against {
                Against::AllBut(except) => {
                    self.walls_step(s, k, p);
                    let start = bound.min(s.best.distance) + grow;
                    let scan = |i, bound| {
                        if Some(i) == except {
                            f64::INFINITY
                        } else {
                            self.first_step(s, k, p, i, bound)
                        }
                    };
                    let (d, _) = match p {
                        Part::Capsule(c) => {
                            self.bvh.nearest(&SegmentQuery::new(c.a, c.b), scan, start)
                        }
                        Part::Obb(b) => self.bvh.nearest(&b.aabb(), scan, start),
                    };
                    s.prune = s.prune.min(d - grow);
                }
                Against::Only(i) => {
                    let d = self.first_step(s, k, p, i, bound + grow);
                    s.prune = s.prune.min(d - grow);
                }
            }
        }
    }

    /// [`Self::parts_clearance_below`] for a small set: every pair's box
    /// gap, then the pairs the gaps leave open in the order of their box
    /// bounds.
    fn parts_pairwise<'a>(
        &self,
        boxes: &PairBoxes,
        s: &mut PartsSearch,
        count: usize,
        part: &impl Fn(usize) -> Option<(Part<'a>, Against)>,
    ) {
        // Squared gap between part k's query box (a capsule's axis, a box)
        // and shape i's box at [k][i]; +∞ for the pairs not measured.
        let mut gaps = [[f64::INFINITY; PAIRWISE_SHAPES]; PAIRWISE_PARTS];
        // Each part's radius (how far its surface lies beyond its query
        // box); NaN for a part skipped.
        let mut radii = [f64::NAN; PAIRWISE_PARTS];
        // The one shape a part is measured against, if one (else u8::MAX).
        let mut only = [u8::MAX; PAIRWISE_PARTS];
        let (mut seed, mut seed_gap) = ((usize::MAX, 0), f64::INFINITY);
        for k in 0..count {
            let Some((p, against)) = part(k) else {
                continue;
            };
            radii[k] = p.radius();
            let query = match p {
                Part::Capsule(c) => Aabb::new(c.a.inf(&c.b), c.a.sup(&c.b)),
                Part::Obb(b) => b.aabb(),
            };
            let row = &mut gaps[k];
            let least = match against {
                Against::AllBut(except) => {
                    self.walls_step(s, k, p);
                    boxes.gaps(&query, row);
                    if let Some(e) = except {
                        row[e] = f64::INFINITY;
                    }
                    row.iter()
                        .fold(f64::INFINITY, |m, &g| if g < m { g } else { m })
                }
                Against::Only(i) => {
                    only[k] = i as u8;
                    row[i] = boxes.gap(&query, i);
                    row[i]
                }
            };
            // The row's least gap, and (rarely needed) where it is.
            if least < seed_gap {
                let i = row.iter().position(|&g| g == least).unwrap_or(0);
                (seed, seed_gap) = ((k, i), least);
            }
        }
        if seed.0 == usize::MAX {
            return;
        }
        // A pair's distance is at least its box gap less the part's radius
        // (m: the bound plus that radius); boxes that overlap may hide any
        // penetration, so a zero gap settles nothing.
        let settled = |g: f64, m: f64| g == f64::INFINITY || g > 0.0 && (m <= 0.0 || g >= m * m);
        let visit = |s: &mut PartsSearch, k: usize, i: usize| {
            let Some((p, _)) = part(k) else { return };
            let m = s.bound() + p.radius();
            if settled(gaps[k][i], m) {
                return;
            }
            // A segment within m of the box meets the box grown by m.
            if let Part::Capsule(c) = p {
                let grown = m.max(0.0) + 1e-9;
                let (lo, hi) = boxes.grown(i, grown);
                if grown.is_finite() && !segment_hits_aabb(&c.a, &c.b, &lo, &hi) {
                    return;
                }
            }
            let d = self.first_step(s, k, p, i, m);
            s.prune = s.prune.min(d - p.radius());
        };
        // The pair nearest by its box first: its value prunes the others.
        visit(s, seed.0, seed.1);
        // The pairs still open, by their lower bound (the box gap less the
        // radius); beyond the buffer, in index order.
        let mut open = [(0.0, 0u8, 0u8); OPEN_PAIRS];
        let mut len = 0;
        for k in 0..count {
            let r = radii[k];
            if r.is_nan() {
                continue;
            }
            let m = s.bound() + r;
            let row = &gaps[k];
            // Not settled, for a finite gap (the +∞ ones are never below m²),
            // without branches.
            let m2 = if m > 0.0 { m * m } else { 0.0 };
            let open_lane = |g: f64| (g == 0.0) | (g < m2);
            let mut mask = 0u32;
            if only[k] == u8::MAX {
                for (i, &g) in row.iter().enumerate() {
                    mask |= u32::from(open_lane(g)) << i;
                }
            } else {
                let i = usize::from(only[k]);
                mask = u32::from(open_lane(row[i])) << i;
            }
            if k == seed.0 {
                mask &= !(1 << seed.1);
            }
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if len < OPEN_PAIRS {
                    open[len] = (row[i].sqrt() - r, k as u8, i as u8);
                    len += 1;
                } else {
                    visit(s, k, i);
                }
            }
        }
        // Nearest bound first, ties in index order (the sort is stable; the
        // bounds are finite).
        let open = &mut open[..len];
        insertion_sort_by(open, |x, y| x.0 < y.0);
        for &(_, k, i) in open.iter() {
            visit(s, k as usize, i as usize);
        }
    }

    /// The walls' distance to part `k`, kept if nearest.
    fn walls_step(&self, s: &mut PartsSearch, k: usize, p: Part<'_>) {
        if let Some(w) = &self.walls {
            let d = match p {
                Part::Capsule(c) => w.segment_distance(&c.a, &c.b) - c.radius,
                Part::Obb(b) => b
                    .corners()
                    .iter()
                    .map(|c| w.point_distance(c))
                    .fold(f64::INFINITY, f64::min),
            };
            s.keep(d, k, ObstacleId::Walls);
        }
    }

    /// The first step of shape `i` against part `k`, with `bound` in the
    /// units of the query (a capsule's axis): an exact value is kept,
    /// bounds deferred (or refined at once when the buffer is full).
    /// Returns the new pruning bound, in the units of the query.
    fn first_step(&self, s: &mut PartsSearch, k: usize, p: Part<'_>, i: usize, bound: f64) -> f64 {
        let grow = p.radius();
        let f = match p {
            Part::Capsule(c) => self.shapes[i].segment_distance_first(&c.a, &c.b, bound),
            Part::Obb(b) => self.shapes[i].obb_distance_first(b, bound),
        };
        match f {
            First::Exact(d) => {
                s.keep(d - grow, k, ObstacleId::Shape(i));
                d
            }
            First::Bounds { lower, .. } if lower >= bound => bound,
            First::Bounds { lower, upper } if s.deferred.len < s.deferred.items.len() => {
                s.deferred.items[s.deferred.len] = (lower - grow, k, i, lower);
                s.deferred.len += 1;
                upper.min(bound)
            }
            First::Bounds { lower, .. } => {
                let d = self.refine(i, p, bound - grow, lower);
                s.keep(d, k, ObstacleId::Shape(i));
                (d + grow).min(bound)
            }
        }
    }

    /// The second pass of a parts query: the deferred pairs, lowest bound
    /// first, while their bounds are below the best so far.
    fn refine_deferred<'a>(
        &self,
        s: &mut PartsSearch,
        part: &impl Fn(usize) -> Option<(Part<'a>, Against)>,
    ) -> PartsNearest {
        let PartsSearch { best, deferred, .. } = s;
        let items = &mut deferred.items[..deferred.len];
        items.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
        for &(lower, k, i, first) in items.iter() {
            if lower >= best.distance {
                break;
            }
            let Some((p, _)) = part(k) else { continue };
            let d = self.refine(i, p, best.distance, first);
            best.keep(d, k, ObstacleId::Shape(i));
        }
        s.best
    }

    /// The exact distance of shape `i` to the part when below `bound`
    /// (otherwise some value ≥ `bound`), m, after a first step that gave
    /// only bounds, `lower` the lower one (in the query's units): the
    /// search the first step leaves, without repeating the step. Only a
    /// cylinder's first step gives bounds below the bound.
    fn refine(&self, i: usize, p: Part<'_>, bound: f64, lower: f64) -> f64 {
        match (&self.shapes[i], p) {
            (Shape::Cylinder(cyl), Part::Capsule(c)) => {
                cyl.segment_distance_beyond(&c.a, &c.b, bound + c.radius, lower) - c.radius
            }
            (Shape::Cylinder(cyl), Part::Obb(b)) => {
                Shape::obb_cylinder_distance_below(b, cyl, bound).max(lower)
            }
            (shape, Part::Capsule(c)) => {
                shape.segment_distance_below(&c.a, &c.b, bound + c.radius) - c.radius
            }
            (shape, Part::Obb(b)) => shape.obb_distance_below(b, bound),
        }
    }

    /// Signed distance from an oriented box to the nearest obstacle or wall,
    /// ignoring the shape `except`. See [`Shape::obb_distance`] for exactness.
    pub fn obb_clearance_except(&self, b: &Obb, except: Option<usize>) -> Nearest {
        self.obb_clearance_below(b, f64::INFINITY, except)
    }

    /// Signed distance from the oriented box `b` to shape `index` alone, if
    /// below `upper` (otherwise some value ≥ `upper`); see
    /// [`Shape::obb_distance`](crate::Shape::obb_distance).
    pub fn shape_obb_distance_below(&self, index: usize, b: &Obb, upper: f64) -> f64 {
        self.shapes[index].obb_distance_below(b, upper)
    }

    /// The nearest obstacle to the box (ignoring `except`) if closer than
    /// `upper`; otherwise `Nearest { distance: upper, obstacle: None }`.
    pub fn obb_clearance_below(&self, b: &Obb, upper: f64, except: Option<usize>) -> Nearest {
        let mut best = Nearest {
            distance: upper,
            obstacle: None,
        };
        if let Some(w) = &self.walls {
            let d = b
                .corners()
                .iter()
                .map(|c| w.point_distance(c))
                .fold(f64::INFINITY, f64::min);
            best = best.min_with(d, ObstacleId::Walls);
        }
        let q = b.aabb();
        let (d, item) = self.bvh.nearest(
            &q,
            |i, bound| {
                if Some(i) == except {
                    f64::INFINITY
                } else {
                    self.shapes[i].obb_distance_below(b, bound)
                }
            },
            best.distance,
        );
        if let Some(i) = item {
            best = best.min_with(d, ObstacleId::Shape(i));
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sphere;

    #[test]
    fn nearest_and_threshold_agree_with_brute_force() {
        let shapes: Vec<Shape> = (0..50)
            .map(|i| {
                let f = i as f64;
                Shape::Sphere(Sphere {
                    center: Vec3::new((f * 7.3) % 50.0, (f * 3.1) % 40.0, (f * 1.7) % 20.0),
                    radius: 1.0 + (f % 3.0),
                })
            })
            .collect();
        let set = ObstacleSet::new(shapes.clone(), None);
        for k in 0..40 {
            let f = k as f64;
            let a = Vec3::new(f % 50.0, (f * 2.0) % 40.0, 5.0);
            let b = a + Vec3::new(9.0, -4.0, 3.0);
            let brute = shapes
                .iter()
                .map(|s| s.segment_distance(&a, &b))
                .fold(f64::INFINITY, f64::min);
            let n = set.segment_clearance(&a, &b);
            assert_eq!(n.distance, brute);
            for m in [-1.0, 0.0, 0.5, 2.0, 5.0] {
                assert_eq!(set.segment_is_clear(&a, &b, m), brute >= m, "m = {m}");
            }
        }
    }
}
