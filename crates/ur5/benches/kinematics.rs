//! IK throughput and full-arm clearance against the paper's tree.
//!
//! Run: `cargo bench -p kinoplan-ur5 --bench kinematics`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

use kinoplan_ur5::collision::ArmGeometry;
use kinoplan_ur5::{Joints, Robot};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let r = Robot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/ur5e.toml"))
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // Configurations near home (where the planner works), and arbitrary ones.
    let near: Vec<Joints> = (0..1024)
        .map(|_| std::array::from_fn(|i| r.home[i] + rng.random_range(-0.6..0.6)))
        .collect();
    let any: Vec<Joints> = (0..1024)
        .map(|_| std::array::from_fn(|_| rng.random_range(-3.1..3.1)))
        .collect();
    let poses: Vec<_> = any.iter().map(|q| r.flange(q)).collect();
    let set = common::paper_tree();

    let mut g = c.benchmark_group("ur5e");
    g.throughput(Throughput::Elements(poses.len() as u64));
    g.bench_function("ik_all_solutions", |b| {
        b.iter(|| {
            poses
                .iter()
                .map(|p| {
                    r.ik_flange(black_box(p), 0.0)
                        .branches
                        .iter()
                        .filter(|b| b.is_ok())
                        .count()
                })
                .sum::<usize>()
        })
    });
    // The solution nearest a configuration 0.05 rad away per joint (the
    // RRT's step), from all eight branches and by branch and bound.
    let solved: Vec<(Joints, kinoplan_ur5::Pose)> = any
        .iter()
        .map(|q| (std::array::from_fn(|i| q[i] + 0.05), r.flange(q)))
        .collect();
    g.bench_function("ik_all_then_nearest", |b| {
        b.iter(|| {
            solved
                .iter()
                .filter_map(|(near, p)| r.ik_flange(black_box(p), near[5]).nearest(near, &r.limits))
                .count()
        })
    });
    g.bench_function("ik_nearest", |b| {
        b.iter(|| {
            solved
                .iter()
                .filter_map(|(near, p)| r.ik_flange_nearest(black_box(p), near[5], near))
                .count()
        })
    });
    g.bench_function("fk_flange", |b| {
        b.iter(|| {
            any.iter()
                .map(|q| r.flange(black_box(q)).translation.x)
                .sum::<f64>()
        })
    });
    // The TCP position two ways: the full pose's translation, and the
    // position-only chain the planners measure TCP paths with.
    g.bench_function("tcp_pose_translation", |b| {
        b.iter(|| {
            any.iter()
                .map(|q| r.tcp_pose(black_box(q)).translation.x)
                .sum::<f64>()
        })
    });
    g.bench_function("tcp_position", |b| {
        b.iter(|| {
            any.iter()
                .map(|q| r.tcp_position(black_box(q)).x)
                .sum::<f64>()
        })
    });
    let mut geom = ArmGeometry::default();
    for (label, qs) in [("near_home", &near), ("random", &any)] {
        g.bench_function(format!("arm_clearance_13_obstacles_{label}"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for q in qs.iter() {
                    r.collision
                        .geometry_into(&r.dh.frames(black_box(q)), &mut geom);
                    acc += r.collision.clearance(&geom, &set, None).distance;
                }
                acc
            })
        });
        g.bench_function(format!("arm_is_clear_60mm_{label}"), |b| {
            b.iter(|| {
                qs.iter()
                    .filter(|q| {
                        r.collision
                            .geometry_into(&r.dh.frames(black_box(q)), &mut geom);
                        r.collision.is_clear(&geom, &set, 0.06, None)
                    })
                    .count()
            })
        });
    }
    // The joint axes' speed bounds of a motion (the motion validator's
    // second bound, from each end of every motion it proves).
    let moves: Vec<(kinoplan_ur5::robot::Axes, Joints)> = near
        .iter()
        .zip(any.iter())
        .map(|(q, p)| {
            let dq: Joints = std::array::from_fn(|i| (p[i] - q[i]) * 0.05);
            (r.axes_at(&r.dh.frames(q)), dq)
        })
        .collect();
    g.bench_function("motion_bounds_at", |b| {
        b.iter(|| {
            moves
                .iter()
                .map(|(axes, dq)| r.motion_bounds_at(black_box(axes), dq)[0])
                .sum::<f64>()
        })
    });
    g.bench_function("self_clearance", |b| {
        b.iter(|| {
            any.iter()
                .map(|q| {
                    r.collision
                        .geometry_into(&r.dh.frames(black_box(q)), &mut geom);
                    r.collision.self_clearance(&geom).distance
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
