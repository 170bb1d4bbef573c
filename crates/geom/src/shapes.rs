//! Shapes and their exact signed distances from points and segments.

use crate::gjk::{Support, distance_bounds};
use crate::kernels::{
    closest_param_on_segment, convex_segment_bounds, convex_segment_min, insertion_sort_by,
    point_segment_distance, segment_segment,
};
use crate::{Mat3, Vec3};

/// Signed distance of points and segments to a shape's boundary.
///
/// Positive outside, zero on the boundary, negative inside. A segment's value is
/// the minimum of the point value over the whole closed segment. Implementations
/// never over-estimate it: the value is exact up to rounding, or a certified
/// lower bound within 1e-9 where the type's documentation says so.
pub trait SignedDistance {
    /// Signed distance from point `p` to the boundary.
    fn point_distance(&self, p: &Vec3) -> f64;
    /// Minimum signed distance over the segment `[a, b]`.
    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64;
    /// [`Self::segment_distance`] when it is below `bound`; otherwise any
    /// value ≥ `bound`. Lets shapes skip exact work that cannot matter to a
    /// query (a threshold test, or a nearest query that already has a closer
    /// obstacle).
    #[inline]
    fn segment_distance_below(&self, a: &Vec3, b: &Vec3, bound: f64) -> f64 {
        let _ = bound;
        self.segment_distance(a, b)
    }
    /// Is the segment's minimum signed distance below `margin`? Same answer as
    /// `segment_distance(a, b) < margin`, possibly cheaper.
    #[inline]
    fn segment_within(&self, a: &Vec3, b: &Vec3, margin: f64) -> bool {
        self.segment_distance_below(a, b, margin) < margin
    }
    /// The smallest axis-aligned box containing the shape.
    fn aabb(&self) -> Aabb;
}

/// The cheap first step of a distance query: the exact value, or bounds on
/// it whose exact value needs an iterative search (a cylinder's cap or rim,
/// or GJK against a box). A query over many pairs measures every pair's
/// first step, prunes by the smallest upper bound, and then refines the
/// lower bounds in ascending order, only while they are below the best
/// exact value found: most searches are then never run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum First {
    /// The exact distance (up to rounding), m.
    Exact(f64),
    /// Bounds on the distance, m: `lower` ≤ distance ≤ `upper` (the upper
    /// bound is a distance between two points of the shapes, or +∞).
    Bounds {
        /// A certified lower bound.
        lower: f64,
        /// An upper bound.
        upper: f64,
    },
}

/// A solid ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius (≥ 0).
    pub radius: f64,
}

impl SignedDistance for Sphere {
    #[inline]
    fn point_distance(&self, p: &Vec3) -> f64 {
        (p - self.center).norm() - self.radius
    }
    #[inline]
    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64 {
        point_segment_distance(&self.center, a, b) - self.radius
    }
    fn aabb(&self) -> Aabb {
        let r = Vec3::repeat(self.radius);
        Aabb::new(self.center - r, self.center + r)
    }
}

/// A capsule: all points within `radius` of the segment `[a, b]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// First end of the axis segment.
    pub a: Vec3,
    /// Second end of the axis segment.
    pub b: Vec3,
    /// Radius (≥ 0).
    pub radius: f64,
}

impl SignedDistance for Capsule {
    #[inline]
    fn point_distance(&self, p: &Vec3) -> f64 {
        point_segment_distance(p, &self.a, &self.b) - self.radius
    }
    #[inline]
    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64 {
        segment_segment(a, b, &self.a, &self.b).distance() - self.radius
    }
    fn aabb(&self) -> Aabb {
        let r = Vec3::repeat(self.radius);
        Aabb::new(self.a.inf(&self.b) - r, self.a.sup(&self.b) + r)
    }
}

/// A finite solid cylinder with flat caps: the axis runs from `a` to `b` (the
/// centres of the two caps).
///
/// Point distance is the exact closed form. Segment distance is exact (the
/// capsule closed form) whenever the closest approach lies on the lateral
/// surface, which is the common case; otherwise (the nearest point is on a cap
/// or its rim, or the segment enters the cylinder) it is the certified
/// tangent-bracketing search of [`convex_segment_bounds`]: a lower bound within
/// about 1e-12 of the exact minimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Centre of the first cap.
    pub a: Vec3,
    /// Centre of the second cap.
    pub b: Vec3,
    /// Radius (≥ 0).
    pub radius: f64,
}

impl Cylinder {
    /// The capsule with the same axis and radius: it contains the cylinder, so
    /// its distances are lower bounds of the cylinder's.
    pub fn bounding_capsule(&self) -> Capsule {
        Capsule {
            a: self.a,
            b: self.b,
            radius: self.radius,
        }
    }
}

impl Cylinder {
    /// The closed-form first step of [`SignedDistance::segment_distance`]:
    /// the distance to the bounding capsule, which is the cylinder's exact
    /// distance when the capsule's minimiser lies beside the axis interior
    /// (where the cylinder and its bounding capsule have the same surface),
    /// and a lower bound otherwise.
    ///
    /// The upper bound is the cylinder's distance from the segment's point
    /// nearest the axis, or +∞ when the lower bound is already at least
    /// `bound` (the caller then needs neither).
    pub fn segment_distance_first(&self, a: &Vec3, b: &Vec3, bound: f64) -> First {
        let pair = segment_segment(a, b, &self.a, &self.b);
        let d = pair.distance();
        let lower = d - self.radius;
        if pair.t > 0.0 && pair.t < 1.0 && d >= self.radius {
            First::Exact(lower)
        } else if lower >= bound {
            First::Bounds {
                lower,
                upper: f64::INFINITY,
            }
        } else {
            First::Bounds {
                lower,
                upper: self.point_distance(&(a + (b - a) * pair.s)),
            }
        }
    }

    /// The segment distance when [`Self::segment_distance_first`] gave
    /// bounds with lower bound `capsule`: the certified search, when the
    /// bound is below `bound` (otherwise `capsule` itself, which is then
    /// ≥ `bound`).
    pub fn segment_distance_beyond(&self, a: &Vec3, b: &Vec3, bound: f64, capsule: f64) -> f64 {
        // The bounding capsule is a lower bound of the cylinder's distance.
        if capsule >= bound {
            return capsule;
        }
        let axis = CylinderAxis::of(self);
        let (lower, _) = convex_segment_bounds(
            |x| axis.point_distance_and_gradient(x),
            a,
            b,
            |lo, _| lo >= bound,
        );
        lower.max(capsule)
    }

    /// Signed distance from `p` and a subgradient of it (unit length outside).
    pub fn point_distance_and_gradient(&self, p: &Vec3) -> (f64, Vec3) {
        CylinderAxis::of(self).point_distance_and_gradient(p)
    }
}

/// A cylinder with its axis measured once, for the iterative searches that
/// query it many times (the certified segment search, GJK): the same values,
/// computed the same way, as measuring the axis at every query.
#[derive(Debug, Clone, Copy)]
struct CylinderAxis {
    /// Centre of the first cap.
    a: Vec3,
    /// Unit axis from `a` to the second cap (+z when degenerate).
    u: Vec3,
    /// Length of the axis.
    h: f64,
    /// Midpoint of the axis.
    center: Vec3,
    /// Radius.
    radius: f64,
}

impl CylinderAxis {
    fn of(c: &Cylinder) -> Self {
        let axis = c.b - c.a;
        let h = axis.norm();
        let u = if h > 1e-15 { axis / h } else { Vec3::z() };
        Self {
            a: c.a,
            u,
            h,
            center: (c.a + c.b) * 0.5,
            radius: c.radius,
        }
    }

    fn point_distance_and_gradient(&self, p: &Vec3) -> (f64, Vec3) {
        let (u, h) = (self.u, self.h);
        let w = p - self.a;
        let t = w.dot(&u);
        let radial = w - u * t;
        let rho = radial.norm();
        let e_rho = if rho > 1e-15 {
            radial / rho
        } else {
            // On the axis: any direction perpendicular to it.
            let any = if u.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            (any - u * any.dot(&u)).normalize()
        };
        let dx = rho - self.radius;
        let (dy, gy) = if -t > t - h { (-t, -u) } else { (t - h, u) };
        if dx <= 0.0 && dy <= 0.0 {
            if dx > dy { (dx, e_rho) } else { (dy, gy) }
        } else if dx > 0.0 && dy > 0.0 {
            let n = (dx * dx + dy * dy).sqrt();
            (n, (e_rho * dx + gy * dy) / n)
        } else if dx > 0.0 {
            (dx, e_rho)
        } else {
            (dy, gy)
        }
    }
}

impl SignedDistance for Cylinder {
    fn point_distance(&self, p: &Vec3) -> f64 {
        let axis = self.b - self.a;
        let h = axis.norm();
        let u = if h > 1e-15 { axis / h } else { Vec3::z() };
        let w = p - self.a;
        let t = w.dot(&u);
        let radial = (w - u * t).norm();
        let dx = radial - self.radius;
        let dy = (-t).max(t - h);
        if dx <= 0.0 && dy <= 0.0 {
            dx.max(dy)
        } else {
            let (x, y) = (dx.max(0.0), dy.max(0.0));
            (x * x + y * y).sqrt()
        }
    }

    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64 {
        self.segment_distance_below(a, b, f64::INFINITY)
    }

    fn segment_distance_below(&self, a: &Vec3, b: &Vec3, bound: f64) -> f64 {
        match self.segment_distance_first(a, b, bound) {
            First::Exact(d) => d,
            First::Bounds { lower, .. } => self.segment_distance_beyond(a, b, bound, lower),
        }
    }

    fn segment_within(&self, a: &Vec3, b: &Vec3, margin: f64) -> bool {
        let pair = segment_segment(a, b, &self.a, &self.b);
        let d = pair.distance();
        if d - self.radius >= margin {
            return false;
        }
        if pair.t > 0.0 && pair.t < 1.0 && d >= self.radius {
            return true; // exact, and below the margin
        }
        // A point of the segment closer than the margin settles it.
        if self.point_distance(&(a + (b - a) * pair.s)) < margin {
            return true;
        }
        let axis = CylinderAxis::of(self);
        let (lower, upper) = convex_segment_bounds(
            |x| axis.point_distance_and_gradient(x),
            a,
            b,
            |lo, up| lo >= margin || up < margin,
        );
        upper < margin || lower.max(d - self.radius) < margin
    }

    fn aabb(&self) -> Aabb {
        // Exact box of a cylinder: per axis, r·sqrt(1 − u_i²) around the caps.
        let axis = self.b - self.a;
        let h2 = axis.norm_squared();
        let e = if h2 > 1e-30 {
            Vec3::from_fn(|i, _| self.radius * (1.0 - axis[i] * axis[i] / h2).max(0.0).sqrt())
        } else {
            Vec3::repeat(self.radius)
        };
        Aabb::new(self.a.inf(&self.b) - e, self.a.sup(&self.b) + e)
    }
}

/// A solid axis-aligned box `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Aabb {
    /// Box from its corners (the caller ensures `min ≤ max` componentwise).
    #[inline]
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// The empty box (union identity).
    pub fn empty() -> Self {
        Self::new(Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY))
    }

    /// Smallest box containing both.
    #[inline]
    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb::new(self.min.inf(&o.min), self.max.sup(&o.max))
    }

    /// Box grown by `m` on every side.
    #[inline]
    pub fn expanded(&self, m: f64) -> Aabb {
        let v = Vec3::repeat(m);
        Aabb::new(self.min - v, self.max + v)
    }

    /// Centre point.
    #[inline]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Euclidean distance between two boxes (0 when they overlap).
    #[inline]
    pub fn box_distance(&self, o: &Aabb) -> f64 {
        let gap = (o.min - self.max)
            .sup(&(self.min - o.max))
            .sup(&Vec3::zeros());
        gap.norm()
    }

    /// The eight corners.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }

    /// The twelve edges, as pairs of corners.
    pub fn edges(&self) -> [(Vec3, Vec3); 12] {
        box_edges(&self.corners())
    }
}

/// The 12 edges of a box given its corners in the bit order of [`Aabb::corners`]
/// (bit 0: x, bit 1: y, bit 2: z).
fn box_edges(c: &[Vec3; 8]) -> [(Vec3, Vec3); 12] {
    const E: [(usize, usize); 12] = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];
    E.map(|(i, j)| (c[i], c[j]))
}

impl SignedDistance for Aabb {
    #[inline]
    fn point_distance(&self, p: &Vec3) -> f64 {
        let half = (self.max - self.min) * 0.5;
        let q = (p - self.center()).abs() - half;
        let outside = q.sup(&Vec3::zeros()).norm();
        let inside = q.max().min(0.0);
        outside + inside
    }

    /// Exact when the segment misses the box (see [`segment_box_gap`]). A
    /// segment that enters the box gets the certified convex search (≤ 0).
    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64 {
        let c = self.center();
        let h = (self.max - self.min) * 0.5;
        match segment_box_gap(&(a - c), &(b - c), &h) {
            Some(d) => d,
            None => convex_segment_min(|x| self.point_distance(x), a, b).min(0.0),
        }
    }

    fn aabb(&self) -> Aabb {
        *self
    }
}

/// Distance from the segment `[a, b]` to the box `[−h, h]` (box-centred
/// coordinates), exact, or `None` when the segment meets the box.
///
/// The segment parameters where it crosses a slab plane split it into at most
/// seven pieces; on each, every coordinate is below, inside or above its slab
/// throughout, so the squared distance is one quadratic in the parameter,
/// minimised in closed form. About 50 ns, against ~250 ns for the vertex and
/// twelve-edge enumeration it replaces (kept as a cross-check in the tests).
pub fn segment_box_gap(a: &Vec3, b: &Vec3, h: &Vec3) -> Option<f64> {
    segment_box_gap_at(a, b, h).map(|(d, _)| d)
}

/// [`segment_box_gap`] and a segment parameter `t ∈ [0, 1]` where it is
/// attained (the point `a + t (b − a)` is a closest point of the segment).
pub fn segment_box_gap_at(a: &Vec3, b: &Vec3, h: &Vec3) -> Option<(f64, f64)> {
    let d = b - a;
    let mut ts = [0.0_f64; 8];
    let mut n = 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for bound in [-h[i], h[i]] {
                let t = (bound - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    ts[n] = t;
                    n += 1;
                }
            }
        }
    }
    ts[n] = 1.0;
    n += 1;
    // The few interior breakpoints in order (each in (0, 1): finite, no −0,
    // so `<` orders them as `total_cmp` would; ts[0] = 0 and the last 1 stay
    // in place).
    insertion_sort_by(&mut ts[1..n - 1], |a, b| a < b);
    let mut best = f64::INFINITY;
    let mut best_t = 0.0;
    let mut best_terms = 0.0;
    for w in ts[..n].windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let tm = 0.5 * (t0 + t1);
        // Squared excess over the slabs as A·t² + B·t + C on this piece.
        let (mut qa, mut qb, mut qc) = (0.0, 0.0, 0.0);
        let mut outside = false;
        for i in 0..3 {
            let pm = a[i] + d[i] * tm;
            let bound = if pm > h[i] {
                h[i]
            } else if pm < -h[i] {
                -h[i]
            } else {
                continue;
            };
            outside = true;
            let e = a[i] - bound;
            qa += d[i] * d[i];
            qb += 2.0 * d[i] * e;
            qc += e * e;
        }
        if !outside {
            return None;
        }
        let t = if qa > 0.0 {
            (-qb / (2.0 * qa)).clamp(t0, t1)
        } else if qb > 0.0 {
            t0
        } else {
            t1
        };
        let v = (qa * t + qb) * t + qc;
        if v < best {
            best = v;
            best_t = t;
            // What rounding may cost the expanded quadratic: ε per term.
            best_terms = (qa * t * t).abs() + (qb * t).abs() + qc;
        }
    }
    // The expanded quadratic cancels near contact: its error in v is some
    // ε·(|A t²| + |B t| + C), so in the distance that over 2√v, up to √ε of
    // the box's size at a touch (some 50 nm for metre-sized coordinates).
    // Where that bound exceeds 1e-13 m, the distance is measured at the
    // point found instead, from its excess over each slab (only rounding).
    let d_v = best.max(0.0).sqrt();
    if 4.0 * f64::EPSILON * best_terms <= 2e-13 * d_v {
        return Some((d_v, best_t));
    }
    let p = a + d * best_t;
    let excess = Vec3::from_fn(|i, _| (p[i].abs() - h[i]).max(0.0));
    Some((excess.norm(), best_t))
}

/// A solid oriented box: `center`, the rotation whose columns are the box axes
/// in the world frame, and the half extents along those axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obb {
    /// Centre in the world frame.
    pub center: Vec3,
    /// Rotation from box frame to world frame (orthonormal columns).
    pub rotation: Mat3,
    /// Half extents along the box's own x, y, z axes.
    pub half_extents: Vec3,
}

impl Obb {
    #[inline]
    fn world_to_local(&self, p: &Vec3) -> Vec3 {
        self.rotation.tr_mul(&(p - self.center))
    }

    #[inline]
    fn local_box(&self) -> Aabb {
        Aabb::new(-self.half_extents, self.half_extents)
    }

    /// The eight corners in the world frame, in the bit order of [`Aabb::corners`].
    pub fn corners(&self) -> [Vec3; 8] {
        self.local_box()
            .corners()
            .map(|c| self.center + self.rotation * c)
    }

    /// The twelve edges in the world frame.
    pub fn edges(&self) -> [(Vec3, Vec3); 12] {
        box_edges(&self.corners())
    }
}

impl Obb {
    /// The point of the (solid) box nearest `p`; `p` itself inside.
    pub fn closest_point(&self, p: &Vec3) -> Vec3 {
        let local = self.world_to_local(p);
        let h = &self.half_extents;
        let clamped = Vec3::new(
            local.x.clamp(-h.x, h.x),
            local.y.clamp(-h.y, h.y),
            local.z.clamp(-h.z, h.z),
        );
        self.center + self.rotation * clamped
    }

    /// Distance from the segment `[a, b]` to the box and a segment parameter
    /// `t ∈ [0, 1]` of a closest point; `t` is NaN when the segment enters
    /// the box (the distance is then ≤ 0, as [`SignedDistance::segment_distance`]).
    pub fn segment_distance_at(&self, a: &Vec3, b: &Vec3) -> (f64, f64) {
        let (la, lb) = (self.world_to_local(a), self.world_to_local(b));
        match segment_box_gap_at(&la, &lb, &self.half_extents) {
            Some(dt) => dt,
            None => (self.local_box().segment_distance(&la, &lb), f64::NAN),
        }
    }
}

impl SignedDistance for Obb {
    #[inline]
    fn point_distance(&self, p: &Vec3) -> f64 {
        self.local_box().point_distance(&self.world_to_local(p))
    }
    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64 {
        self.local_box()
            .segment_distance(&self.world_to_local(a), &self.world_to_local(b))
    }
    fn aabb(&self) -> Aabb {
        let e = self.rotation.abs() * self.half_extents;
        Aabb::new(self.center - e, self.center + e)
    }
}

/// Signed distance between two oriented boxes, exact.
///
/// Separating-axis test over the 15 candidate axes. When the boxes are disjoint,
/// the distance is the minimum over vertex–box and edge–edge pairs (for convex
/// polytopes the closest pair always includes a vertex or two edges). When they
/// overlap, the value is minus the penetration depth (the smallest overlap over
/// the separating axes).
pub fn obb_obb_distance(p: &Obb, q: &Obb) -> f64 {
    let mut axes: Vec<Vec3> = Vec::with_capacity(15);
    for i in 0..3 {
        axes.push(p.rotation.column(i).into_owned());
        axes.push(q.rotation.column(i).into_owned());
    }
    for i in 0..3 {
        for j in 0..3 {
            let c = p.rotation.column(i).cross(&q.rotation.column(j));
            let n = c.norm();
            if n > 1e-9 {
                axes.push(c / n);
            }
        }
    }
    let t = q.center - p.center;
    let radius = |b: &Obb, l: &Vec3| (b.rotation.tr_mul(l)).abs().dot(&b.half_extents);
    let mut max_sep = f64::NEG_INFINITY;
    for l in &axes {
        let sep = t.dot(l).abs() - radius(p, l) - radius(q, l);
        max_sep = max_sep.max(sep);
    }
    if max_sep <= 0.0 {
        return max_sep;
    }
    let mut best = f64::INFINITY;
    for c in p.corners() {
        best = best.min(q.point_distance(&c));
    }
    for c in q.corners() {
        best = best.min(p.point_distance(&c));
    }
    let qe = q.edges();
    for (a0, a1) in p.edges() {
        for (b0, b1) in &qe {
            best = best.min(segment_segment(&a0, &a1, b0, b1).distance());
        }
    }
    best
}

/// The workspace: an axis-aligned box whose *inside* is free and whose six walls
/// are obstacles.
///
/// The signed distance is the minimum over the six walls of the signed distance
/// to the wall's plane: inside it is the exact distance to the nearest wall;
/// outside it is negative (a bound on the depth, not the Euclidean distance).
/// That function is concave, so over a segment (or any convex hull) its minimum
/// is attained at a vertex; segment and box queries are therefore exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceBox {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl WorkspaceBox {
    /// Is `p` inside the box by at least `margin`?
    pub fn contains(&self, p: &Vec3, margin: f64) -> bool {
        self.point_distance(p) >= margin
    }
}

impl SignedDistance for WorkspaceBox {
    #[inline]
    fn point_distance(&self, p: &Vec3) -> f64 {
        (p - self.min).min().min((self.max - p).min())
    }
    #[inline]
    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64 {
        self.point_distance(a).min(self.point_distance(b))
    }
    fn aabb(&self) -> Aabb {
        Aabb::new(self.min, self.max)
    }
}

/// An obstacle shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere(Sphere),
    /// A capsule.
    Capsule(Capsule),
    /// A finite cylinder.
    Cylinder(Cylinder),
    /// An axis-aligned box.
    Aabb(Aabb),
    /// An oriented box.
    Obb(Obb),
}

macro_rules! dispatch {
    ($s:expr, $v:ident => $e:expr) => {
        match $s {
            Shape::Sphere($v) => $e,
            Shape::Capsule($v) => $e,
            Shape::Cylinder($v) => $e,
            Shape::Aabb($v) => $e,
            Shape::Obb($v) => $e,
        }
    };
}

impl SignedDistance for Shape {
    #[inline]
    fn point_distance(&self, p: &Vec3) -> f64 {
        dispatch!(self, s => s.point_distance(p))
    }
    #[inline]
    fn segment_distance(&self, a: &Vec3, b: &Vec3) -> f64 {
        dispatch!(self, s => s.segment_distance(a, b))
    }
    #[inline]
    fn segment_distance_below(&self, a: &Vec3, b: &Vec3, bound: f64) -> f64 {
        dispatch!(self, s => s.segment_distance_below(a, b, bound))
    }
    #[inline]
    fn segment_within(&self, a: &Vec3, b: &Vec3, margin: f64) -> bool {
        dispatch!(self, s => s.segment_within(a, b, margin))
    }
    fn aabb(&self) -> Aabb {
        dispatch!(self, s => s.aabb())
    }
}

impl Shape {
    /// Signed distance between an oriented box and this shape.
    ///
    /// Exact for spheres, capsules and boxes; for a cylinder a certified
    /// lower bound within 1e-10 m when they are apart (see
    /// [`Shape::obb_cylinder_distance_below`]), in overlap a certified bound
    /// on the (negative) depth.
    pub fn obb_distance(&self, b: &Obb) -> f64 {
        self.obb_distance_below(b, f64::INFINITY)
    }

    /// [`Self::obb_distance`] when it is below `bound`; otherwise some value
    /// ≥ `bound` (from a bounding-sphere test of the box, which is cheap).
    pub fn obb_distance_below(&self, b: &Obb, bound: f64) -> f64 {
        match (self.obb_distance_first(b, bound), self) {
            (First::Exact(d), _) => d,
            (First::Bounds { lower, .. }, Shape::Cylinder(c)) if lower < bound => {
                Shape::obb_cylinder_distance_below(b, c, bound).max(lower)
            }
            (First::Bounds { lower, .. }, _) => lower,
        }
    }

    /// The closed-form first step of [`Self::obb_distance_below`]: exact for
    /// spheres, capsules and boxes; for a cylinder the distance to its
    /// bounding capsule, exact when the box is apart from it and nearest to
    /// the inside of the axis, bounds otherwise (the upper one the
    /// cylinder's distance from the box point nearest the axis point nearest
    /// the box). Bounds with a lower bound ≥ `bound` may come from a
    /// bounding-sphere test of the box (upper bound +∞); bounds with a lower
    /// bound below `bound` are only ever a cylinder's.
    pub fn obb_distance_first(&self, b: &Obb, bound: f64) -> First {
        let reach = b.half_extents.norm();
        let coarse = match self {
            Shape::Sphere(s) => (b.center - s.center).norm() - s.radius - reach,
            Shape::Capsule(Capsule { a, b: e, radius })
            | Shape::Cylinder(Cylinder { a, b: e, radius }) => {
                point_segment_distance(&b.center, a, e) - radius - reach
            }
            _ => f64::NEG_INFINITY,
        };
        if coarse >= bound {
            return First::Bounds {
                lower: coarse,
                upper: f64::INFINITY,
            };
        }
        First::Exact(match self {
            Shape::Sphere(s) => b.point_distance(&s.center) - s.radius,
            Shape::Capsule(c) => b.segment_distance(&c.a, &c.b) - c.radius,
            Shape::Cylinder(c) => {
                // The bounding capsule is a lower bound; exact work only when
                // it could matter. It is the exact distance when the box is
                // apart from it and nearest to the inside of the axis: the
                // nearest capsule point then lies on the cylinder's side
                // (the direction to the box is perpendicular to the axis
                // there), a point of the cylinder at that distance.
                let (to_axis, t) = b.segment_distance_at(&c.a, &c.b);
                let capsule = to_axis - c.radius;
                if capsule > 0.0 && capsule < bound && t > 1e-9 && t < 1.0 - 1e-9 {
                    capsule
                } else {
                    let upper = if t.is_nan() || capsule >= bound {
                        // The axis enters the box (no cheap upper bound), or
                        // the lower bound already settles the query.
                        f64::INFINITY
                    } else {
                        let axis = c.a + (c.b - c.a) * t;
                        c.point_distance(&b.closest_point(&axis))
                    };
                    return First::Bounds {
                        lower: capsule,
                        upper,
                    };
                }
            }
            Shape::Aabb(a) => obb_obb_distance(
                b,
                &Obb {
                    center: a.center(),
                    rotation: Mat3::identity(),
                    half_extents: (a.max - a.min) * 0.5,
                },
            ),
            Shape::Obb(o) => obb_obb_distance(b, o),
        })
    }

    /// The closed-form first step of the segment distance: exact for every
    /// shape but the cylinder (see [`Cylinder::segment_distance_first`]).
    pub fn segment_distance_first(&self, a: &Vec3, b: &Vec3, bound: f64) -> First {
        match self {
            Shape::Cylinder(c) => c.segment_distance_first(a, b, bound),
            other => First::Exact(other.segment_distance(a, b)),
        }
    }
}

/// Where the distance between a moving body and a shape is attained, for
/// its gradient: `point` is the body's nearest point (on a capsule's axis
/// segment, or on a box), `normal` the unit direction from the shape's
/// nearest point towards it. Moving the body rigidly so that `point` moves
/// by v changes the distance at the rate `normal · v` (the nearest points
/// are unique there, and the distance is differentiable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Witness {
    /// The body's nearest point, m.
    pub point: Vec3,
    /// Unit normal from the shape towards `point`.
    pub normal: Vec3,
}

impl Witness {
    /// The witness of nearest points `on_body` and `on_shape`, if they are
    /// apart (by more than 1e-9 m, so that the normal is well defined).
    pub fn between(on_body: Vec3, on_shape: Vec3) -> Option<Self> {
        let gap = on_body - on_shape;
        let n = gap.norm();
        (n > 1e-9).then(|| Self {
            point: on_body,
            normal: gap / n,
        })
    }

    /// The witness of a segment `[a, b]` against a box: the segment's point
    /// nearest the box and the box's point nearest it (`None` where the
    /// segment enters the box).
    pub fn segment_box(a: &Vec3, b: &Vec3, o: &Obb) -> Option<Self> {
        let (_, t) = o.segment_distance_at(a, b);
        if t.is_nan() {
            return None;
        }
        let p = a + (b - a) * t;
        Self::between(p, o.closest_point(&p))
    }
}

impl Shape {
    /// The witness of the segment `[a, b]` (a capsule's axis) against this
    /// shape, where a closed form gives the nearest points: every shape but
    /// a cylinder whose nearest point is on a cap or its rim (the case
    /// [`Cylinder::segment_distance_first`] leaves to a search); `None` there
    /// and where the segment meets the shape.
    pub fn segment_witness(&self, a: &Vec3, b: &Vec3) -> Option<Witness> {
        match self {
            Shape::Sphere(s) => {
                let t = closest_param_on_segment(&s.center, a, b);
                Witness::between(a + (b - a) * t, s.center)
            }
            Shape::Capsule(c) => {
                let pair = segment_segment(a, b, &c.a, &c.b);
                Witness::between(a + (b - a) * pair.s, c.a + (c.b - c.a) * pair.t)
            }
            Shape::Cylinder(c) => {
                let pair = segment_segment(a, b, &c.a, &c.b);
                if !(pair.t > 0.0 && pair.t < 1.0 && pair.distance() >= c.radius) {
                    return None;
                }
                Witness::between(a + (b - a) * pair.s, c.a + (c.b - c.a) * pair.t)
            }
            Shape::Aabb(x) => Witness::segment_box(
                a,
                b,
                &Obb {
                    center: x.center(),
                    rotation: Mat3::identity(),
                    half_extents: (x.max - x.min) * 0.5,
                },
            ),
            Shape::Obb(o) => Witness::segment_box(a, b, o),
        }
    }

    /// The witness of the box `b` against this shape, where a closed form
    /// gives the nearest points: a sphere, a capsule, or a cylinder whose
    /// nearest point is on its side (the exact case of
    /// [`Self::obb_distance_first`]); `None` for boxes, a cylinder's caps
    /// and rims, and where the box meets the shape.
    pub fn obb_witness(&self, b: &Obb) -> Option<Witness> {
        let axis_witness = |a: &Vec3, e: &Vec3, radius: f64, side: bool| {
            let (to_axis, t) = b.segment_distance_at(a, e);
            if t.is_nan() || to_axis <= radius || (side && !(t > 1e-9 && t < 1.0 - 1e-9)) {
                return None;
            }
            let axis = a + (e - a) * t;
            Witness::between(b.closest_point(&axis), axis)
        };
        match self {
            Shape::Sphere(s) => Witness::between(b.closest_point(&s.center), s.center),
            Shape::Capsule(c) => axis_witness(&c.a, &c.b, c.radius, false),
            Shape::Cylinder(c) => axis_witness(&c.a, &c.b, c.radius, true),
            Shape::Aabb(_) | Shape::Obb(_) => None,
        }
    }
}

impl Support for Obb {
    fn support_point(&self, d: &Vec3) -> Vec3 {
        let local = self.rotation.tr_mul(d);
        let corner = Vec3::from_fn(|i, _| {
            if local[i] >= 0.0 {
                self.half_extents[i]
            } else {
                -self.half_extents[i]
            }
        });
        self.center + self.rotation * corner
    }
    fn support_value(&self, d: &Vec3) -> f64 {
        d.dot(&self.center) + self.rotation.tr_mul(d).abs().dot(&self.half_extents)
    }
    fn inner_point(&self) -> Vec3 {
        self.center
    }
}

impl Support for CylinderAxis {
    fn support_point(&self, d: &Vec3) -> Vec3 {
        let (u, half) = (self.u, self.h * 0.5);
        let du = d.dot(&u);
        // The part of d across the axis, orthogonalised twice: for a d
        // (nearly) along the axis, one subtraction leaves a rounding residue
        // of ε|d| in any direction, along the axis too, and normalised to
        // the radius that residue would put the point up to a radius off the
        // cap's plane, outside the cylinder (a GJK iterate along a branch's
        // axis met one 15 mm off, and stopped 1.8 mm short of the distance).
        // The second pass leaves ε of the residue's own length along the
        // axis; the point is then on the cap's rim, a support point in every
        // direction this close to the axis.
        let mut perp = d - u * du;
        perp -= u * perp.dot(&u);
        let pn = perp.norm();
        let rim = if pn > 1e-300 {
            perp * (self.radius / pn)
        } else {
            Vec3::zeros()
        };
        self.center + u * (half * du.signum()) + rim
    }
    fn support_value(&self, d: &Vec3) -> f64 {
        let (u, half) = (self.u, self.h * 0.5);
        let du = d.dot(&u);
        d.dot(&self.center) + half * du.abs() + self.radius * (d - u * du).norm()
    }
    fn inner_point(&self) -> Vec3 {
        self.center
    }
}

impl Support for Cylinder {
    fn support_point(&self, d: &Vec3) -> Vec3 {
        CylinderAxis::of(self).support_point(d)
    }
    fn support_value(&self, d: &Vec3) -> f64 {
        CylinderAxis::of(self).support_value(d)
    }
    fn inner_point(&self) -> Vec3 {
        (self.a + self.b) * 0.5
    }
}

impl Shape {
    /// Certified signed distance between an oriented box and a cylinder:
    /// GJK with exact support functions ([`crate::gjk`]), a lower bound
    /// within [`crate::gjk::GJK_TOLERANCE`] of the exact distance when
    /// separated, and in overlap a lower bound from the separating-axis
    /// candidates (the box's axes, the cylinder's axis and their cross
    /// products). Stops early once the distance is known to be ≥ `bound`.
    pub fn obb_cylinder_distance_below(b: &Obb, c: &Cylinder, bound: f64) -> f64 {
        let c = CylinderAxis::of(c);
        let u = c.u;
        let mut axes = [Vec3::zeros(); 7];
        for i in 0..3 {
            let bi = b.rotation.column(i).into_owned();
            axes[i] = bi;
            let x = bi.cross(&u);
            let n = x.norm();
            axes[3 + i] = if n > 1e-9 { x / n } else { bi };
        }
        axes[6] = u;
        distance_bounds(b, &c, &axes, bound).lower
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_point_cases() {
        let c = Cylinder {
            a: Vec3::zeros(),
            b: Vec3::new(0.0, 0.0, 2.0),
            radius: 1.0,
        };
        assert!((c.point_distance(&Vec3::new(3.0, 0.0, 1.0)) - 2.0).abs() < 1e-15);
        assert!((c.point_distance(&Vec3::new(0.0, 0.0, 5.0)) - 3.0).abs() < 1e-15);
        assert!((c.point_distance(&Vec3::new(4.0, 0.0, 6.0)) - 5.0).abs() < 1e-15);
        assert!((c.point_distance(&Vec3::new(0.0, 0.0, 0.5)) + 0.5).abs() < 1e-15);
        assert!((c.point_distance(&Vec3::new(0.8, 0.0, 1.0)) + 0.2).abs() < 1e-15);
    }

    /// For directions along the axis to rounding, the support point is on
    /// the cylinder (it lay up to a radius off the cap's plane when the
    /// rounding residue across the axis was normalised to the radius).
    #[test]
    fn cylinder_support_along_its_axis_is_on_the_cylinder() {
        use crate::gjk::Support;
        let c = Cylinder {
            a: Vec3::new(-0.9091251060667428, 1.0423550985969314, 0.7175798756624308),
            b: Vec3::new(0.6380571721360189, 2.61178546791224, 0.8274117714598487),
            radius: 0.6197920170204876,
        };
        let u = (c.b - c.a).normalize();
        for k in 0..400 {
            let f = k as f64;
            let tilt = Vec3::new((f * 1.7).sin(), (f * 2.3).cos(), (f * 0.7).sin()) * 1e-17 * f;
            for s in [-0.47, 1.3, -2.0e3] {
                let d = u * s + tilt;
                let p = c.support_point(&d);
                assert!(
                    c.point_distance(&p).abs() < 1e-12,
                    "{k}: {}",
                    c.point_distance(&p)
                );
                assert!((p.dot(&d) - c.support_value(&d)).abs() < 1e-12 * s.abs().max(1.0));
            }
        }
    }

    #[test]
    fn cylinder_segment_at_the_rim() {
        let c = Cylinder {
            a: Vec3::zeros(),
            b: Vec3::new(0.0, 0.0, 2.0),
            radius: 1.0,
        };
        // Segment above the top cap, parallel to it, offset past the rim.
        let d = c.segment_distance(&Vec3::new(-5.0, 2.0, 3.0), &Vec3::new(5.0, 2.0, 3.0));
        assert!(d <= 2f64.sqrt() && d > 2f64.sqrt() - 1e-9, "{d}");
    }

    #[test]
    fn workspace_walls() {
        let w = WorkspaceBox {
            min: Vec3::zeros(),
            max: Vec3::new(10.0, 10.0, 2.0),
        };
        assert_eq!(w.point_distance(&Vec3::new(5.0, 5.0, 1.5)), 0.5);
        assert!(w.point_distance(&Vec3::new(5.0, 5.0, 3.0)) < 0.0);
        assert_eq!(
            w.segment_distance(&Vec3::new(1.0, 5.0, 1.0), &Vec3::new(9.0, 5.0, 1.0)),
            1.0
        );
    }

    #[test]
    fn separated_boxes() {
        let a = Obb {
            center: Vec3::zeros(),
            rotation: Mat3::identity(),
            half_extents: Vec3::repeat(1.0),
        };
        let b = Obb {
            center: Vec3::new(4.0, 0.0, 0.0),
            ..a
        };
        assert!((obb_obb_distance(&a, &b) - 2.0).abs() < 1e-12);
        let c = Obb {
            center: Vec3::new(1.5, 0.0, 0.0),
            ..a
        };
        assert!((obb_obb_distance(&a, &c) + 0.5).abs() < 1e-12);
    }
}
