//! Closed-form point/segment kernels and the certified convex line search.
//!
//! These are the primitives every shape query is built from. All functions are
//! total: degenerate (zero-length) segments are treated as points and nothing
//! returns NaN for finite input.

use crate::Vec3;

/// Parameter `t ∈ [0, 1]` of the point of segment `[a, b]` closest to `p`.
///
/// A zero-length segment returns `0`.
#[inline]
pub fn closest_param_on_segment(p: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= f64::MIN_POSITIVE {
        return 0.0;
    }
    ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
}

/// Euclidean distance from point `p` to segment `[a, b]`.
#[inline]
pub fn point_segment_distance(p: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let t = closest_param_on_segment(p, a, b);
    (a + (b - a) * t - p).norm()
}

/// The closest pair of points of two segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentPair {
    /// Parameter on the first segment, in `[0, 1]`.
    pub s: f64,
    /// Parameter on the second segment, in `[0, 1]`.
    pub t: f64,
    /// Squared distance between the two closest points.
    pub distance_sq: f64,
}

impl SegmentPair {
    /// Distance between the two closest points.
    #[inline]
    pub fn distance(&self) -> f64 {
        self.distance_sq.sqrt()
    }
}

/// Closest points between segments `[p1, q1]` and `[p2, q2]`.
///
/// This is the clamped closed form of Ericson, *Real-Time Collision Detection*
/// §5.1.9, with a relative threshold for (near-)parallel segments, in which case
/// any pair on the overlap is returned. The pair returned is always a pair of
/// actual points of the two segments, and it is the exact minimiser up to
/// floating-point rounding.
#[inline]
pub fn segment_segment(p1: &Vec3, q1: &Vec3, p2: &Vec3, q2: &Vec3) -> SegmentPair {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    const TINY: f64 = 1e-300;
    let (s, t) = if a <= TINY && e <= TINY {
        (0.0, 0.0)
    } else if a <= TINY {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= TINY {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 1e-14 * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    SegmentPair {
        s,
        t,
        distance_sq: (c1 - c2).norm_squared(),
    }
}

/// Minimum over the segment `[a, b]` of a convex, 1-Lipschitz function `f`
/// (a signed distance to a convex set), returned as a certified lower bound.
///
/// Golden-section search keeps a bracket `[lo, hi]` that contains a minimiser
/// (valid for any convex function, plateaus included). Because `f` is
/// 1-Lipschitz in space, its value anywhere in the bracket is at most
/// `|b − a|·(hi − lo)` below the best value evaluated in it; that amount, plus
/// `1e-12` for rounding, is subtracted. The result is therefore never above
/// the true minimum and at most about `1e-10` below it.
pub fn convex_segment_min<F: Fn(&Vec3) -> f64>(f: F, a: &Vec3, b: &Vec3) -> f64 {
    let d = b - a;
    let len = d.norm();
    let fa = f(a);
    if len <= 1e-15 {
        return fa - 1e-12;
    }
    let fb = f(b);
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut c = hi - INV_PHI * (hi - lo);
    let mut e = lo + INV_PHI * (hi - lo);
    let mut fc = f(&(a + d * c));
    let mut fe = f(&(a + d * e));
    // 0.618^60 ≈ 3e-13: the bracket term is below 1e-12 for segments up to a few metres.
    for _ in 0..60 {
        if (hi - lo) * len < 1e-12 {
            break;
        }
        if fc <= fe {
            hi = e;
            e = c;
            fe = fc;
            c = hi - INV_PHI * (hi - lo);
            fc = f(&(a + d * c));
        } else {
            lo = c;
            c = e;
            fc = fe;
            e = lo + INV_PHI * (hi - lo);
            fe = f(&(a + d * e));
        }
    }
    let best_inside = fc.min(fe);
    (best_inside - len * (hi - lo)).min(fa).min(fb) - 1e-12
}

/// Bounds on the minimum over the segment `[a, b]` of a convex function `f`
/// given with a subgradient, `f(x) -> (value, subgradient)`.
///
/// Returns `(lower, upper)` with `lower ≤ min ≤ upper`, where `upper` is a value
/// actually attained on the segment. Convexity makes every tangent line a
/// lower bound; the two tangents at the ends of the bracket (derivative ≤ 0 on
/// the left, ≥ 0 on the right) meet at the bracket's certified lower bound, and
/// that meeting point is the next sample (a safeguarded secant step on the
/// derivative, which converges superlinearly on smooth pieces). Iterates until
/// `upper − lower ≤ 1e-12` or until `stop(lower, upper)` says the caller has
/// enough (for instance `lower ≥ margin` or `upper < margin`).
pub fn convex_segment_bounds<F, S>(f: F, a: &Vec3, b: &Vec3, stop: S) -> (f64, f64)
where
    F: Fn(&Vec3) -> (f64, Vec3),
    S: Fn(f64, f64) -> bool,
{
    let d = b - a;
    let eval = |s: f64| {
        let (v, g) = f(&(a + d * s));
        (v, g.dot(&d))
    };
    let (f0, g0) = eval(0.0);
    if g0 >= 0.0 {
        return (f0, f0);
    }
    let (f1, g1) = eval(1.0);
    if g1 <= 0.0 {
        return (f1, f1);
    }
    let (mut lo, mut flo, mut glo) = (0.0, f0, g0);
    let (mut hi, mut fhi, mut ghi) = (1.0, f1, g1);
    let mut upper = f0.min(f1);
    let mut lower = f64::NEG_INFINITY;
    for k in 0..100 {
        // Where the two tangents meet, and their value there.
        let sx = ((fhi - flo + glo * lo - ghi * hi) / (glo - ghi)).clamp(lo, hi);
        lower = (flo + glo * (sx - lo)).max(lower);
        if upper - lower <= 1e-12 || stop(lower, upper) || hi - lo <= 1e-15 {
            break;
        }
        // Safeguard: every third step bisects, so the bracket always shrinks.
        let w = hi - lo;
        let s = if k % 3 == 2 {
            lo + 0.5 * w
        } else {
            sx.clamp(lo + 1e-3 * w, hi - 1e-3 * w)
        };
        let (fs, gs) = eval(s);
        upper = upper.min(fs);
        if gs < 0.0 {
            (lo, flo, glo) = (s, fs, gs);
        } else if gs > 0.0 {
            (hi, fhi, ghi) = (s, fs, gs);
        } else {
            return (fs, fs);
        }
    }
    // Rounding in the tangent arithmetic: a margin far below the 1e-9 contract.
    (lower.min(upper) - 1e-12, upper)
}

/// Does segment `[a, b]` meet the closed axis-aligned box `[min, max]`?
///
/// Slab clipping (Kay–Kajiya). Segments parallel to a slab are tested by their
/// coordinate. Exact up to rounding in the clip parameters.
#[inline]
pub fn segment_hits_aabb(a: &Vec3, b: &Vec3, min: &Vec3, max: &Vec3) -> bool {
    let d = b - a;
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for i in 0..3 {
        if d[i].abs() < 1e-300 {
            if a[i] < min[i] || a[i] > max[i] {
                return false;
            }
        } else {
            let inv = 1.0 / d[i];
            let mut ta = (min[i] - a[i]) * inv;
            let mut tb = (max[i] - a[i]) * inv;
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Sort `v` by `less` (a strict order) in place, stably: an insertion sort,
/// for the few elements the distance queries order (a handful of segment
/// breakpoints, a few dozen candidate pairs), where it beats a general sort.
#[inline]
pub fn insertion_sort_by<T: Copy>(v: &mut [T], less: impl Fn(&T, &T) -> bool) {
    for j in 1..v.len() {
        let x = v[j];
        let mut k = j;
        while k > 0 && less(&x, &v[k - 1]) {
            v[k] = v[k - 1];
            k -= 1;
        }
        v[k] = x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_segments_report_their_gap() {
        let p = segment_segment(
            &Vec3::new(0.0, 0.0, 0.0),
            &Vec3::new(1.0, 0.0, 0.0),
            &Vec3::new(0.5, 1.0, 0.0),
            &Vec3::new(2.0, 1.0, 0.0),
        );
        assert!((p.distance() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn degenerate_segments_are_points() {
        let o = Vec3::zeros();
        let p = segment_segment(&o, &o, &Vec3::new(3.0, 4.0, 0.0), &Vec3::new(3.0, 4.0, 0.0));
        assert_eq!(p.distance(), 5.0);
        assert_eq!(
            point_segment_distance(&Vec3::new(0.0, 2.0, 0.0), &o, &o),
            2.0
        );
    }

    #[test]
    fn convex_search_is_a_tight_lower_bound() {
        // Distance to the unit ball at the origin along a line passing at height 2.
        let f = |x: &Vec3| x.norm() - 1.0;
        let v = convex_segment_min(f, &Vec3::new(-3.0, 2.0, 0.0), &Vec3::new(5.0, 2.0, 0.0));
        assert!(v <= 1.0 && v > 1.0 - 1e-9, "{v}");
    }

    #[test]
    fn slab_test() {
        let (mn, mx) = (Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0));
        assert!(segment_hits_aabb(
            &Vec3::new(-1.0, 0.5, 0.5),
            &Vec3::new(2.0, 0.5, 0.5),
            &mn,
            &mx
        ));
        assert!(!segment_hits_aabb(
            &Vec3::new(-1.0, 1.5, 0.5),
            &Vec3::new(2.0, 1.5, 0.5),
            &mn,
            &mx
        ));
        assert!(!segment_hits_aabb(
            &Vec3::new(-1.0, 0.0, 0.0),
            &Vec3::new(-0.5, 0.5, 0.5),
            &mn,
            &mx
        ));
    }
}
