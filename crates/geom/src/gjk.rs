//! Certified distance between two convex shapes given by their support
//! mappings: GJK (Gilbert–Johnson–Keerthi) on the Minkowski difference, with
//! a certified lower bound from the support functions at every iteration.
//!
//! For convex A and B and any unit direction n, the signed distance obeys
//!
//! sd(A, B) ≥ −h_A(−n) − h_B(n)
//!
//! (h the support function, h_S(n) = max over x ∈ S of n·x): the gap between
//! the two shapes' extents along n. Equality holds for the best n, in
//! overlap as well (then −sd is the penetration depth). GJK walks the
//! Minkowski difference towards its point nearest the origin; each iterate v
//! gives the lower bound above with n = v/|v| (computed from the exact support
//! *values*, not from support points) and the upper bound |v| (a realised pair
//! of points). It stops when they agree to a tolerance, or as soon as the lower
//! bound reaches a threshold the caller gives (a threshold query needs no
//! more). In overlap the lower bound is the best gap over a caller-supplied
//! set of candidate axes (for two boxes, or a box and a cylinder: the
//! separating-axis candidates), a certified bound on the (negative) signed
//! distance that may be deeper than the true penetration.

use crate::Vec3;

/// A convex shape described by its support mapping.
pub trait Support {
    /// A point of the shape extreme in direction `d` (`d ≠ 0`, any length).
    fn support_point(&self, d: &Vec3) -> Vec3;
    /// The support value max over the shape of `d·x`, exactly (to rounding).
    fn support_value(&self, d: &Vec3) -> f64;
    /// A point inside the shape.
    fn inner_point(&self) -> Vec3;
}

/// Certified bounds on a signed distance: `lower ≤ sd ≤ upper`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceBounds {
    /// A lower bound, never above the true signed distance.
    pub lower: f64,
    /// An upper bound (a realised pair of points; 0 in overlap).
    pub upper: f64,
}

/// Absolute tolerance at which GJK stops, m.
pub const GJK_TOLERANCE: f64 = 1e-10;

/// The gap between `a` and `b` along unit direction `n`: a lower bound on
/// their signed distance.
#[inline]
pub fn gap_along<A: Support, B: Support>(a: &A, b: &B, n: &Vec3) -> f64 {
    -a.support_value(&-n) - b.support_value(n)
}

/// Certified bounds on the signed distance between convex `a` and `b`.
///
/// Stops early, with `lower ≥ stop_above`, once the shapes are known to be
/// at least `stop_above` apart. `axes` are unit candidate directions used
/// for the lower bound when the shapes overlap (each is tried both ways).
pub fn distance_bounds<A: Support, B: Support>(
    a: &A,
    b: &B,
    axes: &[Vec3],
    stop_above: f64,
) -> DistanceBounds {
    let mut v = a.inner_point() - b.inner_point();
    if v.norm_squared() < 1e-30 {
        v = Vec3::x();
    }
    let mut simplex = Simplex::default();
    let mut lower = f64::NEG_INFINITY;
    let mut upper = f64::INFINITY;
    let mut simplex_v = false;
    let mut restarts = 0;
    for _ in 0..128 {
        let vn = v.norm();
        if vn < 1e-14 {
            break; // the origin is in the Minkowski difference: overlap
        }
        let n = v / vn;
        lower = lower.max(gap_along(a, b, &n));
        if simplex_v {
            upper = upper.min(vn);
        }
        if lower >= stop_above || upper - lower <= GJK_TOLERANCE {
            return DistanceBounds { lower, upper };
        }
        let w = a.support_point(&-v) - b.support_point(&v);
        // No progress possible along v: v is (numerically) the nearest point.
        if vn * vn - v.dot(&w) <= 1e-14 * vn * vn.max(1.0) {
            return DistanceBounds { lower, upper };
        }
        if !simplex.push(w) {
            return DistanceBounds { lower, upper };
        }
        match simplex.closest_to_origin() {
            // The first v (between inner points) is not of the simplex; later
            // ones must decrease. When rounding stalls the descent on a curved
            // surface, restart from the newest support point alone (the
            // bounds found so far stay certified).
            Some(next) if simplex_v && next.norm() >= vn => {
                restarts += 1;
                if restarts > 8 {
                    return DistanceBounds { lower, upper };
                }
                simplex = Simplex::default();
                simplex.push(w);
                v = w;
            }
            Some(next) => v = next,
            None => break, // the tetrahedron encloses the origin
        }
        simplex_v = true;
    }
    if upper > 1e-14 && lower > 0.0 {
        // Ran out of iterations while separated: what is known is certified.
        return DistanceBounds { lower, upper };
    }
    // Overlap: the best gap over the candidate axes (all negative or zero).
    let mut best = lower;
    for n in axes {
        best = best.max(gap_along(a, b, n)).max(gap_along(a, b, &-n));
    }
    let d = a.inner_point() - b.inner_point();
    if d.norm() > 1e-14 {
        best = best.max(gap_along(a, b, &(d / d.norm())));
    }
    DistanceBounds {
        lower: best.min(0.0),
        upper: 0.0,
    }
}

/// The GJK simplex: up to four points of the Minkowski difference.
#[derive(Debug, Default)]
struct Simplex {
    p: [Vec3; 4],
    n: usize,
}

impl Simplex {
    /// Add a point; false when it duplicates one already there (no progress).
    fn push(&mut self, w: Vec3) -> bool {
        if self.p[..self.n]
            .iter()
            .any(|q| (q - w).norm_squared() <= 1e-24 * w.norm_squared().max(1.0))
        {
            return false;
        }
        self.p[self.n] = w;
        self.n += 1;
        true
    }

    /// Keep the points `idx[..n]`, in that order.
    fn keep(&mut self, idx: &[usize; 4], n: usize) {
        let q = self.p;
        for k in 0..n {
            self.p[k] = q[idx[k]];
        }
        self.n = n;
    }

    /// The point of the simplex nearest the origin, reducing the simplex to
    /// the smallest face that holds it; `None` when a tetrahedron encloses
    /// the origin.
    fn closest_to_origin(&mut self) -> Option<Vec3> {
        match self.n {
            1 => Some(self.p[0]),
            2 => {
                let (c, used) = closest_on_segment(&self.p[0], &self.p[1]);
                self.reduce(&used);
                Some(c)
            }
            3 => {
                let (c, used) = closest_on_triangle(&self.p[0], &self.p[1], &self.p[2]);
                self.reduce(&used);
                Some(c)
            }
            _ => {
                let [a, b, c, d] = self.p;
                // Faces whose outer side holds the origin.
                let faces = [[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]];
                let mut best: Option<(f64, Vec3, [usize; 4], usize)> = None;
                let pts = [a, b, c, d];
                let mut outside_any = false;
                for f in faces {
                    let (p0, p1, p2, opp) = (pts[f[0]], pts[f[1]], pts[f[2]], pts[f[3]]);
                    let normal = (p1 - p0).cross(&(p2 - p0));
                    let side_origin = normal.dot(&-p0);
                    let side_opp = normal.dot(&(opp - p0));
                    // Degenerate (flat) tetrahedra count every face.
                    if side_origin * side_opp > 0.0 && side_opp.abs() > 1e-18 {
                        continue; // origin on the same side as the fourth point
                    }
                    outside_any = true;
                    let (c, used) = closest_on_triangle(&p0, &p1, &p2);
                    let d2 = c.norm_squared();
                    if best.as_ref().is_none_or(|(bd, ..)| d2 < *bd) {
                        let mut idx = [0; 4];
                        let mut n = 0;
                        for (k, _) in used.iter().enumerate().filter(|(_, u)| **u) {
                            idx[n] = f[k];
                            n += 1;
                        }
                        best = Some((d2, c, idx, n));
                    }
                }
                if !outside_any {
                    return None;
                }
                let (_, c, idx, n) = best.expect("some face");
                self.keep(&idx, n);
                Some(c)
            }
        }
    }

    fn reduce(&mut self, used: &[bool]) {
        let mut idx = [0; 4];
        let mut n = 0;
        for i in (0..self.n).filter(|&i| used[i]) {
            idx[n] = i;
            n += 1;
        }
        self.keep(&idx, n);
    }
}

/// Nearest point of segment `[a, b]` to the origin, and which end points
/// it depends on.
fn closest_on_segment(a: &Vec3, b: &Vec3) -> (Vec3, [bool; 2]) {
    let ab = b - a;
    let l2 = ab.norm_squared();
    if l2 <= 0.0 {
        return (*a, [true, false]);
    }
    let t = (-a.dot(&ab) / l2).clamp(0.0, 1.0);
    if t <= 0.0 {
        (*a, [true, false])
    } else if t >= 1.0 {
        (*b, [false, true])
    } else {
        (a + ab * t, [true, true])
    }
}

/// Nearest point of triangle `abc` to the origin (Ericson, *Real-Time
/// Collision Detection*, 5.1.5), and which vertices it depends on.
fn closest_on_triangle(a: &Vec3, b: &Vec3, c: &Vec3) -> (Vec3, [bool; 3]) {
    let p = Vec3::zeros();
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, [true, false, false]);
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, [false, true, false]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [true, true, false]);
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, [false, false, true]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [true, false, true]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [false, true, true]);
    }
    let denom = va + vb + vc;
    if denom.abs() <= 1e-300 {
        // Degenerate triangle: the best of its edges.
        let cands = [
            (closest_on_segment(a, b), [0, 1]),
            (closest_on_segment(a, c), [0, 2]),
            (closest_on_segment(b, c), [1, 2]),
        ];
        let ((pt, used), idx) = cands
            .into_iter()
            .min_by(|x, y| x.0.0.norm_squared().total_cmp(&y.0.0.norm_squared()))
            .expect("three edges");
        let mut u = [false; 3];
        u[idx[0]] = used[0];
        u[idx[1]] = used[1];
        return (pt, u);
    }
    let v = vb / denom;
    let w = vc / denom;
    (a + ab * v + ac * w, [true, true, true])
}
