//! The parts query (`ObstacleSet::parts_clearance_below`) against brute
//! force: every part against every shape it is measured against, one pair at
//! a time. Sets of up to 16 shapes take the pairwise path (every pair's box
//! gap first, the pairs visited nearest first), larger ones the BVH path;
//! the sizes drawn here cover both.

use kinoplan_geom::{
    Aabb, Against, Capsule, Cylinder, Mat3, Obb, ObstacleId, ObstacleSet, Part, Shape,
    SignedDistance, Sphere, Vec3, WorkspaceBox,
};
use proptest::prelude::*;

fn v3(range: f64) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A random rotation from a random axis and angle.
fn rotation() -> impl Strategy<Value = Mat3> {
    (v3(1.0), 0.0..std::f64::consts::PI).prop_filter_map("axis", |(axis, angle)| {
        let n = axis.norm();
        (n > 1e-3).then(|| {
            *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
                .matrix()
        })
    })
}

/// A moving part: a capsule or an oriented box.
#[derive(Debug, Clone)]
enum Body {
    Capsule(Capsule),
    Obb(Obb),
}

impl Body {
    fn part(&self) -> Part<'_> {
        match self {
            Body::Capsule(c) => Part::Capsule(c),
            Body::Obb(b) => Part::Obb(b),
        }
    }

    /// The exact distance to shape `s`, as the brute force measures it.
    fn distance(&self, s: &Shape) -> f64 {
        match self {
            Body::Capsule(c) => s.segment_distance(&c.a, &c.b) - c.radius,
            Body::Obb(b) => s.obb_distance(b),
        }
    }

    /// The distance to the inside of the walls.
    fn walls_distance(&self, w: &WorkspaceBox) -> f64 {
        match self {
            Body::Capsule(c) => w.segment_distance(&c.a, &c.b) - c.radius,
            Body::Obb(b) => b
                .corners()
                .iter()
                .map(|c| w.point_distance(c))
                .fold(f64::INFINITY, f64::min),
        }
    }
}

fn shape() -> impl Strategy<Value = Shape> {
    (0..4u8, v3(1.0), v3(0.6), 0.005..0.08f64).prop_map(|(k, c, e, r)| match k {
        0 => Shape::Sphere(Sphere {
            center: c,
            radius: r,
        }),
        1 => Shape::Capsule(Capsule {
            a: c,
            b: c + e,
            radius: r,
        }),
        2 => Shape::Cylinder(Cylinder {
            a: c,
            b: c + e.add_scalar(0.01),
            radius: r,
        }),
        _ => Shape::Aabb(Aabb::new(c, c + e.abs().add_scalar(0.01))),
    })
}

fn body() -> impl Strategy<Value = Body> {
    (any::<bool>(), v3(1.0), v3(0.4), 0.005..0.06f64, rotation()).prop_map(
        |(capsule, c, e, r, rotation)| {
            if capsule {
                Body::Capsule(Capsule {
                    a: c,
                    b: c + e,
                    radius: r,
                })
            } else {
                Body::Obb(Obb {
                    center: c,
                    rotation,
                    half_extents: e.abs().add_scalar(0.005),
                })
            }
        },
    )
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(1024))]

    /// The query's value is the minimum over the pairs it selects (the
    /// walls for the parts measured against all shapes), the pair it names
    /// attains it, and nothing below `upper` is missed. Cylinders and boxes
    /// crossing near the parts make many pairs need the deferred searches.
    #[test]
    fn parts_query_matches_brute_force(
        shapes in prop::collection::vec(shape(), 1..32),
        bodies in prop::collection::vec((body(), 0..3u8, 0..32usize), 1..14),
        walls in any::<bool>(),
        upper in prop::option::of(0.0..0.5f64),
    ) {
        let n = shapes.len();
        let walls = walls.then(|| WorkspaceBox {
            min: Vec3::repeat(-1.3),
            max: Vec3::repeat(1.3),
        });
        let set = ObstacleSet::new(shapes.clone(), walls);
        let against: Vec<Against> = bodies
            .iter()
            .map(|(_, kind, i)| match kind {
                0 => Against::AllBut(None),
                1 => Against::AllBut(Some(i % n)),
                _ => Against::Only(i % n),
            })
            .collect();
        let mut want = f64::INFINITY;
        for ((b, _, _), a) in bodies.iter().zip(&against) {
            for (i, s) in shapes.iter().enumerate() {
                let measured = match a {
                    Against::AllBut(e) => *e != Some(i),
                    Against::Only(o) => *o == i,
                };
                if measured {
                    want = want.min(b.distance(s));
                }
            }
            if let (Against::AllBut(_), Some(w)) = (a, &walls) {
                want = want.min(b.walls_distance(w));
            }
        }
        let upper = upper.unwrap_or(f64::INFINITY);
        let got = set.parts_clearance_below(
            bodies.len(),
            |k| Some((bodies[k].0.part(), against[k])),
            upper,
        );
        if want < upper - 1e-9 {
            prop_assert!((got.distance - want).abs() < 1e-12, "{} vs {}", got.distance, want);
            let body = &bodies[got.part].0;
            let named = match got.obstacle {
                Some(ObstacleId::Shape(i)) => {
                    let ok = match against[got.part] {
                        Against::AllBut(e) => e != Some(i),
                        Against::Only(o) => o == i,
                    };
                    prop_assert!(ok, "shape {} is not measured against part {}", i, got.part);
                    body.distance(&shapes[i])
                }
                Some(ObstacleId::Walls) => {
                    prop_assert!(matches!(against[got.part], Against::AllBut(_)));
                    body.walls_distance(walls.as_ref().expect("walls named"))
                }
                None => f64::NAN,
            };
            prop_assert!((named - got.distance).abs() < 1e-12, "named {} vs {}", named, got.distance);
        } else if want > upper + 1e-9 {
            prop_assert_eq!(got.distance, upper);
            prop_assert_eq!(got.obstacle, None);
        }
    }
}
