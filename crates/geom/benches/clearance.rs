//! Clearance queries against 1 000 spheres, and the single kernels.
//!
//! Run: `cargo bench -p kinoplan-geom --bench clearance`.
//! "Effective segment–sphere tests per second" = 1 000 × queries per second:
//! what a brute-force loop would have to reach to match the BVH.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kinoplan_geom::kernels::segment_segment;
use kinoplan_geom::{Cylinder, ObstacleSet, Shape, SignedDistance, Sphere, Vec3, WorkspaceBox};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` spheres with radii in `radii` (m) placed uniformly in the fixed-wing
/// workspace.
fn field(n: usize, radii: std::ops::Range<f64>, rng: &mut ChaCha8Rng) -> Vec<Shape> {
    (0..n)
        .map(|_| {
            Shape::Sphere(Sphere {
                center: Vec3::new(
                    rng.random_range(0.0..1800.0),
                    rng.random_range(0.0..1800.0),
                    rng.random_range(0.0..200.0),
                ),
                radius: rng.random_range(radii.clone()),
            })
        })
        .collect()
}

/// 15 m segments (one FPP step) at random places and directions.
fn segments(n: usize, rng: &mut ChaCha8Rng) -> Vec<(Vec3, Vec3)> {
    (0..n)
        .map(|_| {
            let a = Vec3::new(
                rng.random_range(0.0..1800.0),
                rng.random_range(0.0..1800.0),
                rng.random_range(10.0..190.0),
            );
            let d = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-0.3..0.3),
            )
            .normalize();
            (a, a + d * 15.0)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let shapes = field(1000, 5.0..30.0, &mut rng);
    let walls = WorkspaceBox {
        min: Vec3::zeros(),
        max: Vec3::new(1800.0, 1800.0, 200.0),
    };
    let set = ObstacleSet::new(shapes.clone(), Some(walls));
    let segs = segments(1024, &mut rng);

    let mut g = c.benchmark_group("1000_spheres");
    // Throughput in segment–sphere tests: 1000 per query.
    g.throughput(Throughput::Elements(1000 * segs.len() as u64));
    g.bench_function("segment_clearance_bvh", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (a, e) in &segs {
                acc += set.segment_clearance(black_box(a), black_box(e)).distance;
            }
            acc
        })
    });
    g.bench_function("segment_is_clear_bvh", |b| {
        b.iter(|| {
            segs.iter()
                .filter(|(a, e)| set.segment_is_clear(black_box(a), black_box(e), 10.0))
                .count()
        })
    });
    g.bench_function("segment_clearance_brute_force", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (a, e) in &segs {
                acc += shapes
                    .iter()
                    .map(|s| s.segment_distance(black_box(a), black_box(e)))
                    .fold(f64::INFINITY, f64::min);
            }
            acc
        })
    });
    // The long segments FPP tests towards the destination.
    let long: Vec<(Vec3, Vec3)> = segs
        .iter()
        .map(|(a, _)| (*a, Vec3::new(1700.0, 1700.0, 30.0)))
        .collect();
    g.bench_function("long_segment_is_clear_bvh", |b| {
        b.iter(|| {
            long.iter()
                .filter(|(a, e)| set.segment_is_clear(black_box(a), black_box(e), 10.0))
                .count()
        })
    });
    g.finish();

    // A few large spheres, as in the fixed-wing scenarios (10 and 14): up
    // to FLAT_SPHERES the set tests a segment sphere by sphere, beyond it
    // through the BVH (17 and 32 show the other side of the threshold).
    // Steps near the spheres, where a box test rarely saves the exact one.
    let mut f = c.benchmark_group("few_spheres");
    for n in [8, 16, 17, 32] {
        let few = field(n, 30.0..110.0, &mut rng);
        // 15 m steps starting 10–25 m from a sphere's surface, as FPP's
        // greedy search takes them along the obstacles in its way.
        let near: Vec<(Vec3, Vec3)> = (0..1024)
            .map(|k| {
                let Shape::Sphere(s) = few[k % n] else {
                    unreachable!()
                };
                let unit = |rng: &mut ChaCha8Rng| {
                    Vec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                    .normalize()
                };
                let a = s.center + unit(&mut rng) * (s.radius + rng.random_range(10.0..25.0));
                (a, a + unit(&mut rng) * 15.0)
            })
            .collect();
        let set = ObstacleSet::new(few, Some(walls));
        f.throughput(Throughput::Elements(near.len() as u64));
        f.bench_function(format!("segment_is_clear_{n}"), |b| {
            b.iter(|| {
                near.iter()
                    .filter(|(a, e)| set.segment_is_clear(black_box(a), black_box(e), 10.0))
                    .count()
            })
        });
    }
    f.finish();

    let mut k = c.benchmark_group("kernels");
    let (p1, q1) = segs[0];
    let (p2, q2) = segs[1];
    k.bench_function("segment_segment", |b| {
        b.iter(|| {
            segment_segment(
                black_box(&p1),
                black_box(&q1),
                black_box(&p2),
                black_box(&q2),
            )
        })
    });
    let cyl = Cylinder {
        a: p2,
        b: q2,
        radius: 2.0,
    };
    k.bench_function("segment_cylinder", |b| {
        b.iter(|| black_box(&cyl).segment_distance(black_box(&p1), black_box(&q1)))
    });
    let sph = Sphere {
        center: p2,
        radius: 2.0,
    };
    k.bench_function("segment_sphere", |b| {
        b.iter(|| black_box(&sph).segment_distance(black_box(&p1), black_box(&q1)))
    });
    // The cutter's jaws (a 50 mm box) 20 mm beside a branch (Ø 16 mm,
    // 400 mm long), tilted: the certified GJK kernel, and parry's.
    let jaw = kinoplan_geom::Obb {
        center: Vec3::new(0.0, 0.053, 0.1),
        rotation: *nalgebra::Rotation3::from_euler_angles(0.3, 0.2, 0.1).matrix(),
        half_extents: Vec3::repeat(0.025),
    };
    let branch = Cylinder {
        a: Vec3::new(-0.2, 0.0, 0.0),
        b: Vec3::new(0.2, 0.0, 0.05),
        radius: 0.008,
    };
    k.bench_function("box_cylinder_gjk", |b| {
        b.iter(|| {
            kinoplan_geom::Shape::obb_cylinder_distance_below(
                black_box(&jaw),
                black_box(&branch),
                f64::INFINITY,
            )
        })
    });
    {
        use parry3d_f64::math::{Pose, Vector};
        let axis = branch.b - branch.a;
        let rot = parry3d_f64::math::Rot3::from_rotation_arc(
            Vector::Y,
            Vector::new(axis.x, axis.y, axis.z).normalize(),
        );
        let mid = (branch.a + branch.b) * 0.5;
        let cyl_pose = Pose::from_parts(Vector::new(mid.x, mid.y, mid.z), rot);
        let pcyl = parry3d_f64::shape::Cylinder::new(axis.norm() / 2.0, branch.radius);
        let m = jaw.rotation;
        let jaw_pose = Pose::from_parts(
            Vector::new(jaw.center.x, jaw.center.y, jaw.center.z),
            parry3d_f64::math::Rot3::from_mat3(&parry3d_f64::math::Mat3::from_cols(
                Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
                Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
                Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
            )),
        );
        let cub = parry3d_f64::shape::Cuboid::new(Vector::splat(0.025));
        k.bench_function("parry_box_cylinder", |b| {
            b.iter(|| {
                parry3d_f64::query::distance(
                    &jaw_pose,
                    black_box(&cub),
                    &cyl_pose,
                    black_box(&pcyl),
                )
                .unwrap()
                .distance
            })
        });
    }
    {
        use parry3d_f64::math::{Pose, Vector};
        use parry3d_f64::shape::Capsule as PCapsule;
        let v = |p: &Vec3| Vector::new(p.x, p.y, p.z);
        let c1 = PCapsule::new(v(&p1), v(&q1), 0.5);
        let c2 = PCapsule::new(v(&p2), v(&q2), 0.5);
        k.bench_function("parry_capsule_capsule", |b| {
            b.iter(|| {
                parry3d_f64::query::distance(
                    &Pose::IDENTITY,
                    black_box(&c1),
                    &Pose::IDENTITY,
                    black_box(&c2),
                )
                .unwrap()
                .distance
            })
        });
    }
    k.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
