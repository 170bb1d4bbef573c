//! Uniform sampling, from the caller's seeded generator.

use kinoplan_geom::{Aabb, Vec3};
use rand::{Rng, RngExt};

/// A point uniform in the box `b`: x, y, then z drawn in that order, each
/// `min + u·(max − min)` with `u` uniform in [0, 1).
pub fn uniform_in_box<R: Rng + ?Sized>(b: &Aabb, rng: &mut R) -> Vec3 {
    Vec3::new(
        b.min.x + rng.random::<f64>() * (b.max.x - b.min.x),
        b.min.y + rng.random::<f64>() * (b.max.y - b.min.y),
        b.min.z + rng.random::<f64>() * (b.max.z - b.min.z),
    )
}

/// A configuration uniform in the joint-space box `lo ..= hi`, joint 1 first.
pub fn uniform_in_joint_box<R: Rng + ?Sized, const N: usize>(
    lo: &[f64; N],
    hi: &[f64; N],
    rng: &mut R,
) -> [f64; N] {
    std::array::from_fn(|j| lo[j] + rng.random::<f64>() * (hi[j] - lo[j]))
}
