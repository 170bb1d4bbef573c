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
//! The crate knows no aircraft and no arm: it is used by `kinoplan-fixedwing`
//! and `kinoplan-ur5`.

pub mod bvh;
pub mod kernels;
pub mod obstacles;
pub mod shapes;

pub use obstacles::{Nearest, ObstacleId, ObstacleSet};
pub use shapes::{Aabb, Capsule, Cylinder, Obb, Shape, SignedDistance, Sphere, WorkspaceBox};

/// A point or vector in 3D, `f64` components.
pub type Vec3 = nalgebra::Vector3<f64>;

/// A 3×3 rotation matrix (columns are the rotated frame's axes).
pub type Mat3 = nalgebra::Matrix3<f64>;
