//! Obstacle sets: shapes plus optional workspace walls, behind a BVH.

use crate::Vec3;
use crate::arc::Arc3;
use crate::bvh::{Bvh, SegmentQuery};
use crate::shapes::{Capsule, First, Obb, Shape, SignedDistance, WorkspaceBox};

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
/// pass: (lower bound, part, shape). A full buffer refines at once instead
/// (the same value, only less pruning).
struct Deferred {
    items: [(f64, usize, usize); 32],
    len: usize,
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

    /// The nearest approach of several parts to the obstacles each is
    /// measured against, if below `upper` (otherwise `upper` with no
    /// obstacle): the minimum over parts `0..count`, where `part(k)` gives
    /// part `k` (or `None` to skip it) and what it is measured against.
    ///
    /// The same minimum as one query per part, found with fewer iterative
    /// searches: every pair first gets its closed-form step (see
    /// [`First`]), the exact values lower the best distance, and only the
    /// pairs whose lower bounds are still below it are refined, nearest
    /// bound first, while their bounds are below the best so far. Parts
    /// are visited in index order (put those likely nearest first).
    pub fn parts_clearance_below<'a>(
        &self,
        count: usize,
        part: impl Fn(usize) -> Option<(Part<'a>, Against)>,
        upper: f64,
    ) -> PartsNearest {
        let mut best = PartsNearest {
            distance: upper,
            part: 0,
            obstacle: None,
        };
        let keep = |best: &mut PartsNearest, d: f64, k: usize, id: ObstacleId| {
            if d < best.distance {
                *best = PartsNearest {
                    distance: d,
                    part: k,
                    obstacle: Some(id),
                };
            }
        };
        let mut deferred = Deferred {
            items: [(0.0, 0, 0); 32],
            len: 0,
        };
        // The smallest upper bound over the deferred pairs: the minimum is
        // at most this, so it prunes like an exact value (the pair that set
        // it is refined in the second pass, its lower bound being below).
        let mut prune = upper;
        for k in 0..count {
            let Some((p, against)) = part(k) else {
                continue;
            };
            // A capsule's queries are its axis': its radius nearer.
            let grow = p.radius();
            // The first step of shape i against the part: an exact value is
            // kept, bounds deferred; returns the new pruning bound, in the
            // units of the query.
            let mut first = |i: usize, bound: f64, best: &mut PartsNearest| -> f64 {
                let f = match p {
                    Part::Capsule(c) => self.shapes[i].segment_distance_first(&c.a, &c.b, bound),
                    Part::Obb(b) => self.shapes[i].obb_distance_first(b, bound),
                };
                match f {
                    First::Exact(d) => {
                        keep(best, d - grow, k, ObstacleId::Shape(i));
                        d
                    }
                    First::Bounds { lower, .. } if lower >= bound => bound,
                    First::Bounds { lower, upper } if deferred.len < deferred.items.len() => {
                        deferred.items[deferred.len] = (lower - grow, k, i);
                        deferred.len += 1;
                        upper.min(bound)
                    }
                    First::Bounds { .. } => {
                        let d = self.refine(i, p, bound - grow);
                        keep(best, d, k, ObstacleId::Shape(i));
                        (d + grow).min(bound)
                    }
                }
            };
            let bound = best.distance.min(prune);
            match against {
                Against::AllBut(except) => {
                    if let Some(w) = &self.walls {
                        let d = match p {
                            Part::Capsule(c) => w.segment_distance(&c.a, &c.b) - c.radius,
                            Part::Obb(b) => b
                                .corners()
                                .iter()
                                .map(|c| w.point_distance(c))
                                .fold(f64::INFINITY, f64::min),
                        };
                        keep(&mut best, d, k, ObstacleId::Walls);
                    }
                    let start = bound.min(best.distance) + grow;
                    let scan = |i, bound| {
                        if Some(i) == except {
                            f64::INFINITY
                        } else {
                            first(i, bound, &mut best)
                        }
                    };
                    let (d, _) = match p {
                        Part::Capsule(c) => {
                            self.bvh.nearest(&SegmentQuery::new(c.a, c.b), scan, start)
                        }
                        Part::Obb(b) => self.bvh.nearest(&b.aabb(), scan, start),
                    };
                    prune = prune.min(d - grow);
                }
                Against::Only(i) => {
                    let d = first(i, bound + grow, &mut best);
                    prune = prune.min(d - grow);
                }
            }
        }
        let items = &mut deferred.items[..deferred.len];
        items.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
        for &(lower, k, i) in items.iter() {
            if lower >= best.distance {
                break;
            }
            let Some((p, _)) = part(k) else { continue };
            let d = self.refine(i, p, best.distance);
            keep(&mut best, d, k, ObstacleId::Shape(i));
        }
        best
    }

    /// The exact distance of shape `i` to the part when below `bound`
    /// (otherwise some value ≥ `bound`), m.
    fn refine(&self, i: usize, p: Part<'_>, bound: f64) -> f64 {
        match p {
            Part::Capsule(c) => {
                self.shapes[i].segment_distance_below(&c.a, &c.b, bound + c.radius) - c.radius
            }
            Part::Obb(b) => self.shapes[i].obb_distance_below(b, bound),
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
