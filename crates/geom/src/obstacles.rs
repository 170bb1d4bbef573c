//! Obstacle sets: shapes plus optional workspace walls, behind a BVH.

use crate::Vec3;
use crate::arc::Arc3;
use crate::bvh::{Bvh, SegmentQuery};
use crate::shapes::{Obb, Shape, SignedDistance, WorkspaceBox};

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

/// A fixed set of obstacle shapes and, optionally, workspace walls.
///
/// All queries are exact or certified lower bounds (see [`SignedDistance`]), and
/// cost far less than one exact test per shape thanks to the BVH: a query only
/// opens the boxes it could come within the best distance (or margin) of.
#[derive(Debug, Clone, Default)]
pub struct ObstacleSet {
    shapes: Vec<Shape>,
    walls: Option<WorkspaceBox>,
    bvh: Bvh,
}

impl ObstacleSet {
    /// A set of `shapes`, with the inside of `walls` (if any) free.
    pub fn new(shapes: Vec<Shape>, walls: Option<WorkspaceBox>) -> Self {
        let boxes: Vec<_> = shapes.iter().map(|s| s.aabb()).collect();
        let bvh = Bvh::build(&boxes);
        Self { shapes, walls, bvh }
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

    /// As [`Self::segment_is_clear`], ignoring the shape with index `except`.
    pub fn segment_is_clear_except(
        &self,
        a: &Vec3,
        b: &Vec3,
        margin: f64,
        except: Option<usize>,
    ) -> bool {
        if let Some(w) = &self.walls
            && w.segment_distance(a, b) < margin
        {
            return false;
        }
        let q = SegmentQuery::new(*a, *b);
        !self.bvh.any_within(
            &q,
            |i, m| Some(i) != except && self.shapes[i].segment_within(a, b, m),
            margin,
        )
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
