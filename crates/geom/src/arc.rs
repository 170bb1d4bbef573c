//! Circular arcs in 3D and their distances: exact to points (hence to
//! spheres) and to the workspace walls, certified within a stated tolerance
//! to every other shape.
//!
//! An arc is a piece of a circle: centre `c`, radius `R`, an orthonormal pair
//! `u`, `v` spanning its plane, and a sweep `σ` in radians. Its point at
//! angle `s ∈ [0, σ]` is `c + R (u cos s + v sin s)`; it starts at `c + R u`
//! travelling along `v`.

use crate::shapes::{Shape, SignedDistance};
use crate::{Aabb, Vec3, WorkspaceBox};

/// A circular arc (see the module documentation). Lengths in metres (or the
/// caller's unit), angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc3 {
    /// Centre of the circle.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f64,
    /// Unit vector from the centre to the arc's first point.
    pub u: Vec3,
    /// Unit vector orthogonal to `u` in the arc's plane: the direction of
    /// travel at the first point.
    pub v: Vec3,
    /// Swept angle, radians, in `[0, 2π]`.
    pub sweep: f64,
}

/// `max over s ∈ [0, σ] of a cos s + b sin s`, exactly.
pub fn max_sinusoid(a: f64, b: f64, sweep: f64) -> f64 {
    let ends = a.max(a * sweep.cos() + b * sweep.sin());
    let rho = a.hypot(b);
    if rho == 0.0 {
        return ends;
    }
    // The maximum of ρ cos(s − φ) is at s = φ (mod 2π), if the arc reaches it.
    let phi = b.atan2(a).rem_euclid(std::f64::consts::TAU);
    if phi <= sweep { rho } else { ends }
}

impl Arc3 {
    /// The point at angle `s`.
    pub fn point(&self, s: f64) -> Vec3 {
        self.center + self.radius * (self.u * s.cos() + self.v * s.sin())
    }

    /// The unit tangent (direction of travel) at angle `s`.
    pub fn tangent(&self, s: f64) -> Vec3 {
        self.v * s.cos() - self.u * s.sin()
    }

    /// The first point.
    pub fn start(&self) -> Vec3 {
        self.point(0.0)
    }

    /// The last point.
    pub fn end(&self) -> Vec3 {
        self.point(self.sweep)
    }

    /// Arc length.
    pub fn length(&self) -> f64 {
        self.radius * self.sweep
    }

    /// Unit normal of the arc's plane, `u × v` (the turn is counter-clockwise
    /// about it).
    pub fn normal(&self) -> Vec3 {
        self.u.cross(&self.v)
    }

    /// Exact distance from `p` to the arc.
    ///
    /// With `w = p − c` split into in-plane coordinates `(a, b)` and height
    /// `h`, the squared distance to the point at angle `s` is
    /// `|w|² + R² − 2R (a cos s + b sin s)`: the nearest point maximises the
    /// sinusoid, which [`max_sinusoid`] does in closed form.
    pub fn point_distance(&self, p: &Vec3) -> f64 {
        let w = p - self.center;
        let a = w.dot(&self.u);
        let b = w.dot(&self.v);
        let m = max_sinusoid(a, b, self.sweep);
        let d2 = w.norm_squared() + self.radius * self.radius - 2.0 * self.radius * m;
        d2.max(0.0).sqrt()
    }

    /// Exact signed distance from the arc to the workspace walls: the least,
    /// over the arc and the six faces, of the coordinate margin, each a
    /// sinusoid in `s` minimised in closed form.
    pub fn walls_distance(&self, walls: &WorkspaceBox) -> f64 {
        let mut d = f64::INFINITY;
        for k in 0..3 {
            let (c, ru, rv) = (
                self.center[k],
                self.radius * self.u[k],
                self.radius * self.v[k],
            );
            // x_k(s) = c + ru cos s + rv sin s.
            let hi = c + max_sinusoid(ru, rv, self.sweep);
            let lo = c - max_sinusoid(-ru, -rv, self.sweep);
            d = d.min(lo - walls.min[k]).min(walls.max[k] - hi);
        }
        d
    }

    /// The chord subdivision used for shapes without a closed form: the
    /// number of equal pieces whose sagitta `R (1 − cos(σ/2n))` is at most
    /// `tolerance`, and that sagitta.
    pub fn pieces(&self, tolerance: f64) -> (usize, f64) {
        let mut n = 1usize;
        loop {
            let half = self.sweep / (2 * n) as f64;
            let sagitta = self.radius * (1.0 - half.cos());
            if sagitta <= tolerance || n >= 1 << 20 {
                return (n, sagitta);
            }
            // Sagitta ≈ R h²/2: jump close to the answer, then step.
            let want = (self.sweep / (2.0 * (2.0 * tolerance / self.radius).sqrt())).ceil();
            n = if want.is_finite() && want as usize > n {
                want as usize
            } else {
                n + 1
            };
        }
    }

    /// A box containing the arc: its chord pieces' box grown by their
    /// sagitta.
    pub fn aabb(&self) -> Aabb {
        let (n, sagitta) = self.pieces(self.radius * 0.01);
        let mut b = Aabb::new(self.start(), self.start());
        for k in 1..=n {
            let p = self.point(self.sweep * k as f64 / n as f64);
            b = b.union(&Aabb::new(p, p));
        }
        b.expanded(sagitta)
    }

    /// A certified lower bound on the signed distance from the arc to `shape`,
    /// below the exact value by at most `tolerance` (exact for a sphere).
    ///
    /// The arc lies within its sagitta of the chord of each of its pieces, so
    /// the least over the pieces of (chord distance − sagitta) cannot exceed
    /// the true distance; the pieces are fine enough for the sagitta to be at
    /// most `tolerance`. Returns any value ≥ `bound` once the answer is known
    /// to be at least `bound`.
    pub fn shape_distance_below(&self, shape: &Shape, tolerance: f64, bound: f64) -> f64 {
        if let Shape::Sphere(s) = shape {
            return self.point_distance(&s.center) - s.radius;
        }
        let (n, sagitta) = self.pieces(tolerance);
        let mut best = bound;
        let mut a = self.start();
        for k in 1..=n {
            let b = self.point(self.sweep * k as f64 / n as f64);
            let d = shape.segment_distance_below(&a, &b, best + sagitta) - sagitta;
            best = best.min(d);
            a = b;
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Capsule, Sphere};

    fn quarter() -> Arc3 {
        Arc3 {
            center: Vec3::zeros(),
            radius: 10.0,
            u: Vec3::x(),
            v: Vec3::y(),
            sweep: std::f64::consts::FRAC_PI_2,
        }
    }

    /// Dense sampling of the arc: an upper bound on its distance to `f`.
    fn sampled<F: Fn(&Vec3) -> f64>(arc: &Arc3, f: F) -> f64 {
        (0..=20_000)
            .map(|k| f(&arc.point(arc.sweep * k as f64 / 20_000.0)))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn point_distance_inside_and_beyond_the_sweep() {
        let a = quarter();
        // Over the middle of the arc, above its plane.
        let p = Vec3::new(1.0, 1.0, 3.0);
        let d = ((10.0 - 2f64.sqrt()).powi(2) + 9.0).sqrt();
        assert!((a.point_distance(&p) - d).abs() < 1e-12);
        // Opposite the arc: the nearest points are its ends.
        let q = Vec3::new(-5.0, -5.0, 0.0);
        let end = (q - a.start()).norm().min((q - a.end()).norm());
        assert!((a.point_distance(&q) - end).abs() < 1e-12);
        assert!((a.point_distance(&Vec3::zeros()) - 10.0).abs() < 1e-12);
        assert!((a.length() - 5.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((a.tangent(0.0) - Vec3::y()).norm() < 1e-15);
    }

    #[test]
    fn distances_agree_with_dense_sampling() {
        // A tilted arc through a field of shapes.
        let u = Vec3::new(1.0, 0.0, 0.2).normalize();
        let v = Vec3::new(0.0, 1.0, 0.1);
        let v = (v - u * u.dot(&v)).normalize();
        let arc = Arc3 {
            center: Vec3::new(3.0, -2.0, 1.0),
            radius: 7.0,
            u,
            v,
            sweep: 2.3,
        };
        let shapes = [
            Shape::Sphere(Sphere {
                center: Vec3::new(2.0, 6.0, 0.0),
                radius: 1.0,
            }),
            Shape::Capsule(Capsule {
                a: Vec3::new(-4.0, 4.0, -3.0),
                b: Vec3::new(4.0, 9.0, 5.0),
                radius: 0.5,
            }),
            Shape::Aabb(Aabb::new(
                Vec3::new(9.0, 0.0, -1.0),
                Vec3::new(11.0, 3.0, 2.0),
            )),
        ];
        for s in &shapes {
            let lower = arc.shape_distance_below(s, 1e-6, f64::INFINITY);
            let upper = sampled(&arc, |p| s.point_distance(p));
            assert!(lower <= upper + 1e-12, "{s:?}: {lower} > {upper}");
            assert!(upper - lower < 1e-3, "{s:?}: {lower} vs {upper}");
        }
        let walls = WorkspaceBox {
            min: Vec3::new(-10.0, -12.0, -3.0),
            max: Vec3::new(12.0, 8.0, 6.0),
        };
        let exact = arc.walls_distance(&walls);
        let upper = sampled(&arc, |p| walls.point_distance(p));
        assert!(
            exact <= upper + 1e-12 && upper - exact < 1e-6,
            "{exact} {upper}"
        );
        let b = arc.aabb();
        for k in 0..=100 {
            let p = arc.point(arc.sweep * k as f64 / 100.0);
            assert!(b.point_distance(&p) <= 0.0);
        }
    }

    #[test]
    fn sinusoid_maximum() {
        assert_eq!(max_sinusoid(1.0, 0.0, 1.0), 1.0);
        // cos s + sin s peaks at π/4 with √2.
        assert!((max_sinusoid(1.0, 1.0, 1.0) - 2f64.sqrt()).abs() < 1e-15);
        // ... which a sweep of 0.5 does not reach.
        let e = 0.5f64.cos() + 0.5f64.sin();
        assert!((max_sinusoid(1.0, 1.0, 0.5) - e).abs() < 1e-15);
        // −cos s peaks at π, beyond a sweep of 3 (ends: −1 and −cos 3).
        assert!((max_sinusoid(-1.0, 0.0, 3.0) + 3f64.cos()).abs() < 1e-15);
    }
}
