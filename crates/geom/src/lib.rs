//! Exact geometry for kinoplan: shapes, closed-form distance kernels and
//! obstacle sets with a bounding-volume hierarchy.
//!
//! Every distance here is a *signed distance to a shape's boundary* in metres
//! (or whatever length unit the caller feeds in consistently): positive outside,
//! zero on the boundary, negative inside. Segment queries return the minimum of
//! that signed distance over every point of the segment, not over samples.
//!
//! Where a closed form exists it is used (spheres, capsules, boxes, the
//! workspace walls, and cylinders whenever the closest point falls on the
//! lateral surface). The remaining cases (a segment whose nearest approach to a
//! cylinder is at a cap rim, or a segment that enters a box) are solved by a
//! bracketing search on the convex signed-distance function, and the value
//! returned is a *certified lower bound* within 1e-9 of the exact minimum, so
//! clearance is never over-estimated.
//!
//! Architecture invariant: this crate is geometry only. It knows no
//! aircraft, no arm, no planner and no file format; `kinoplan-fixedwing` and
//! `kinoplan-ur5` build their models on it. Every kernel is cross-checked
//! against parry3d-f64 and against dense sampling in the tests, and none may
//! over-estimate a clearance.
//!
//! ```
//! use kinoplan_geom::{ObstacleSet, Shape, Sphere, Vec3};
//!
//! let set = ObstacleSet::new(
//!     vec![Shape::Sphere(Sphere { center: Vec3::new(5.0, 1.0, 0.0), radius: 0.5 })],
//!     None,
//! );
//! // The segment passes 1 m from the centre: 0.5 m from the boundary, exactly.
//! let n = set.segment_clearance(&Vec3::zeros(), &Vec3::new(10.0, 0.0, 0.0));
//! assert!((n.distance - 0.5).abs() < 1e-15);
//! assert!(set.segment_is_clear(&Vec3::zeros(), &Vec3::new(10.0, 0.0, 0.0), 0.4));
//! ```

pub mod arc;
pub mod bvh;
pub mod gjk;
pub mod kernels;
pub mod obstacles;
pub mod shapes;

pub use arc::Arc3;
pub use obstacles::{Against, Nearest, ObstacleId, ObstacleSet, Part, PartsNearest};
pub use shapes::{
    Aabb, Capsule, Cylinder, First, Obb, Shape, SignedDistance, Sphere, Witness, WorkspaceBox,
};

/// The unit vector along `v`, or `None` when `v` is zero or not finite.
///
/// Robust for any finite components: `v` is first divided by its largest
/// component's magnitude, so neither the squares of huge components (1e200)
/// overflow nor those of tiny ones (1e-200) underflow, as `v.normalize()`
/// would (giving a zero or NaN vector).
pub fn unit(v: &Vec3) -> Option<Vec3> {
    let m = v.amax();
    if !m.is_finite() || m == 0.0 {
        return None;
    }
    let w = v / m;
    Some(w / w.norm())
}

/// A point or vector in 3D, `f64` components.
pub type Vec3 = nalgebra::Vector3<f64>;

/// A 3×3 rotation matrix (columns are the rotated frame's axes).
pub type Mat3 = nalgebra::Matrix3<f64>;

#[cfg(test)]
mod unit_tests {
    use super::{Vec3, unit};

    #[test]
    fn unit_survives_extreme_components() {
        for v in [
            Vec3::new(0.0, 1e200, 0.0),
            Vec3::new(1e160, 1e160, 0.0),
            Vec3::new(1e-200, 0.0, -1e-200),
            Vec3::new(3.0, 4.0, 0.0),
        ] {
            let u = unit(&v).unwrap();
            assert!((u.norm() - 1.0).abs() < 1e-15, "{v:?}");
            assert!(u.dot(&(v / v.amax())) > 0.0, "along {v:?}");
            assert!(u.cross(&(v / v.amax())).norm() < 1e-15, "parallel to {v:?}");
        }
        assert!(unit(&Vec3::zeros()).is_none());
        assert!(unit(&Vec3::new(f64::NAN, 0.0, 0.0)).is_none());
        assert!(unit(&Vec3::new(f64::INFINITY, 0.0, 0.0)).is_none());
    }
}
