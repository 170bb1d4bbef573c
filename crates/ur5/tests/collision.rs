//! The arm's collision model: against parry, against brute force, through a
//! branch, at home in the paper's tree, self-collision, and bad robot files.

mod common;

use std::f64::consts::PI;
use std::path::Path;

use kinoplan_geom::{
    Capsule, Cylinder, ObstacleId, ObstacleSet, Shape, SignedDistance, Sphere, Vec3, WorkspaceBox,
};
use kinoplan_ur5::Among;
use kinoplan_ur5::collision::{ArmGeometry, Body, ClearanceTerm};
use kinoplan_ur5::robot::travel_bound;
use kinoplan_ur5::{Joints, Robot};
use parry3d_f64::math::{Pose as PPose, Vector};
use parry3d_f64::shape as ps;
use proptest::prelude::*;

fn configs() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

fn robot() -> Robot {
    Robot::load(&configs().join("ur5e.toml")).unwrap()
}

#[test]
fn home_is_clear_of_the_paper_tree() {
    let r = robot();
    let c = r.clearance(&r.home, &common::paper_tree(), None);
    assert!(
        c.distance >= 0.06,
        "home clearance {} m ({:?})",
        c.distance,
        c
    );
    assert!(r.self_clearance(&r.home).distance > 0.0);
}

#[test]
fn a_configuration_through_a_branch_collides_with_it() {
    let r = robot();
    let tree = common::paper_tree();
    let q = r.home;
    let g = r.geometry(&q);
    for (i, _) in r.collision.capsules.iter().enumerate() {
        // A branch crossing capsule i's axis at its middle, perpendicular to it.
        let c = &g.capsules[i];
        let mid = (c.a + c.b) / 2.0;
        let axis = (c.b - c.a).normalize();
        let across = axis
            .cross(&Vec3::new(0.3, 0.5, 0.8).normalize())
            .normalize();
        let mut shapes = tree.shapes().to_vec();
        shapes.push(Shape::Cylinder(Cylinder {
            a: mid - across * 0.3,
            b: mid + across * 0.3,
            radius: 0.008,
        }));
        let set = ObstacleSet::new(shapes, None);
        let n = set.shapes().len() - 1;
        let cl = r.clearance(&q, &set, None);
        assert!(
            cl.distance < 0.0,
            "{}: {cl:?}",
            r.collision.capsules[i].name
        );
        assert_eq!(cl.obstacle, Some(ObstacleId::Shape(n)));
        assert!(!r.collision.is_clear(&g, &set, 0.0, None));
    }
    // And through the jaws: a branch across the slot (along the jaw x axis,
    // through the middle) collides with the jaws, unless it is the target,
    // which the slot may hold; a branch through the blades (along the jaw
    // y axis) collides even as the target.
    let jaws = g.jaws.unwrap();
    let mid = jaws.center;
    for (axis, in_slot) in [(0, true), (1, false)] {
        let dir = jaws.rotation.column(axis).into_owned();
        let mut shapes = tree.shapes().to_vec();
        shapes.push(Shape::Cylinder(Cylinder {
            a: mid - dir * 0.2,
            b: mid + dir * 0.2,
            radius: 0.009,
        }));
        let set = ObstacleSet::new(shapes, None);
        let n = set.shapes().len() - 1;
        let cl = r.clearance(&q, &set, None);
        assert_eq!(
            (cl.body, cl.obstacle),
            (Body::Jaws, Some(ObstacleId::Shape(n)))
        );
        assert!(cl.distance < 0.0);
        let as_target = r.clearance(&q, &set, Some(n));
        let to_target = r.collision.clearance_among_below(
            &g,
            &set,
            kinoplan_ur5::Among::Only {
                index: n,
                slot: true,
            },
            f64::INFINITY,
        );
        if in_slot {
            // 20 mm half-slot less the 9 mm radius.
            assert!((to_target.distance - 0.011).abs() < 1e-9, "{to_target:?}");
            assert!(as_target.obstacle != Some(ObstacleId::Shape(n)) || as_target.distance > 0.0);
        } else {
            assert!(to_target.distance < 0.0, "{to_target:?}");
            assert_eq!(as_target.obstacle, Some(ObstacleId::Shape(n)));
        }
    }
}

#[test]
fn folded_arm_self_collides() {
    let r = robot();
    // Elbow folded back fully: the forearm lies on the upper arm and shoulder.
    let q = [0.0, -1.0, 3.1, 0.0, 1.5, 0.0];
    let s = r.self_clearance(&q);
    assert!(s.distance < 0.0, "{s:?}");
    assert!(r.self_clearance(&r.home).distance > 0.0);
}

fn brute(r: &Robot, g: &ArmGeometry, set: &ObstacleSet) -> f64 {
    let mut best = f64::INFINITY;
    for c in &g.capsules {
        for s in set.shapes() {
            best = best.min(s.segment_distance(&c.a, &c.b) - c.radius);
        }
    }
    for b in [g.tool, g.jaws].into_iter().flatten() {
        for s in set.shapes() {
            best = best.min(s.obb_distance(&b));
        }
    }
    let _ = r;
    best
}

/// The clearance `among` selects, one pair at a time: every part against
/// every obstacle it is measured against, the walls for the parts measured
/// against all obstacles.
fn brute_among(g: &ArmGeometry, set: &ObstacleSet, among: Among) -> f64 {
    let n = set.shapes().len();
    let (others, slot): (Vec<usize>, Option<usize>) = match among {
        Among::All { slot } => ((0..n).collect(), slot),
        Among::AllBut(s) => ((0..n).filter(|&i| i != s).collect(), None),
        Among::Only { index, slot } => (vec![index], slot.then_some(index)),
    };
    let walls = !matches!(among, Among::Only { .. });
    let mut best = f64::INFINITY;
    let mut boxes: Vec<(kinoplan_geom::Obb, Vec<usize>)> = Vec::new();
    if let Some(t) = g.tool {
        boxes.push((t, others.clone()));
    }
    if let Some(j) = g.jaws {
        boxes.push((
            j,
            others
                .iter()
                .copied()
                .filter(|&i| Some(i) != slot)
                .collect(),
        ));
    }
    if let (Some(t), Some(blades)) = (slot, g.blades) {
        for b in blades {
            boxes.push((b, vec![t]));
        }
    }
    for c in &g.capsules {
        for &i in &others {
            best = best.min(set.shapes()[i].segment_distance(&c.a, &c.b) - c.radius);
        }
        if let (true, Some(w)) = (walls, set.walls()) {
            best = best.min(w.segment_distance(&c.a, &c.b) - c.radius);
        }
    }
    for (b, against) in &boxes {
        for &i in against {
            best = best.min(set.shapes()[i].obb_distance(b));
        }
        if let (true, Some(w)) = (walls, set.walls()) {
            let d = b
                .corners()
                .iter()
                .map(|c| w.point_distance(c))
                .fold(f64::INFINITY, f64::min);
            best = best.min(d);
        }
    }
    best
}

/// Random obstacles as the proptests draw them: (kind, centre, direction,
/// radius) → a sphere, a capsule or a cylinder (kind 2 and above).
fn shapes_of(obs: &[(u8, [f64; 3], [f64; 3], f64)]) -> Vec<Shape> {
    obs.iter()
        .map(|(k, c, d, rad)| {
            let c = Vec3::from(*c);
            let d = Vec3::from(*d);
            match k {
                0 => Shape::Sphere(Sphere {
                    center: c,
                    radius: *rad,
                }),
                1 => Shape::Capsule(Capsule {
                    a: c,
                    b: c + d,
                    radius: *rad,
                }),
                _ => Shape::Cylinder(Cylinder {
                    a: c,
                    b: c + d.add_scalar(0.01),
                    radius: *rad,
                }),
            }
        })
        .collect()
}

fn pv(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(256))]

    /// The arm's clearance is the minimum over parts and obstacles (the BVH
    /// and bounded queries skip nothing), and the threshold query agrees.
    #[test]
    fn arm_clearance_matches_brute_force(q in prop::array::uniform6(-PI..PI), obs in prop::collection::vec((0..3u8, prop::array::uniform3(-0.9..0.9f64), prop::array::uniform3(-0.3..0.3f64), 0.005..0.05f64), 1..30), margin in 0.0..0.1f64) {
        let r = robot();
        let shapes = shapes_of(&obs);
        let set = ObstacleSet::new(shapes, None);
        let g = r.geometry(&q);
        let want = brute(&r, &g, &set);
        let got = r.collision.clearance(&g, &set, None);
        prop_assert!((got.distance - want).abs() < 1e-12, "{} vs {}", got.distance, want);
        prop_assert_eq!(r.collision.is_clear(&g, &set, margin, None), want >= margin);
    }

    /// Every kind of query (all obstacles with or without a slot, all but
    /// one, one alone, bounded above or not) gives the minimum over the
    /// pairs it selects, and names a part and obstacle at that distance.
    /// Cylinders crossing near the arm make most pairs need the cap and
    /// GJK searches the query defers, so it fails if a deferred pair is
    /// skipped, an upper bound is reported, or a bound is in the wrong units.
    #[test]
    fn among_queries_match_brute_force(
        q in prop::array::uniform6(-PI..PI),
        obs in prop::collection::vec((0..4u8, prop::array::uniform3(-0.8..0.8f64), prop::array::uniform3(-0.4..0.4f64), 0.005..0.05f64), 1..40),
        pick in 0..40usize,
        kind in 0..5u8,
        walls in any::<bool>(),
        upper in prop::option::of(0.0..0.3f64),
    ) {
        let r = robot();
        let shapes = shapes_of(&obs);
        let t = pick % shapes.len();
        let walls = walls.then(|| WorkspaceBox { min: Vec3::new(-1.2, -1.2, -0.2), max: Vec3::new(1.2, 1.2, 1.3) });
        let set = ObstacleSet::new(shapes, walls);
        let among = match kind {
            0 => Among::All { slot: None },
            1 => Among::All { slot: Some(t) },
            2 => Among::AllBut(t),
            3 => Among::Only { index: t, slot: false },
            _ => Among::Only { index: t, slot: true },
        };
        let g = r.geometry(&q);
        let want = brute_among(&g, &set, among);
        let upper = upper.unwrap_or(f64::INFINITY);
        let got = r.collision.clearance_among_below(&g, &set, among, upper);
        if want < upper - 1e-9 {
            prop_assert!((got.distance - want).abs() < 1e-12, "{:?}: {} vs {}", among, got.distance, want);
            match got.obstacle {
                Some(ObstacleId::Shape(i)) => {
                    let slot = got.body == Body::Jaws && match among {
                        Among::All { slot } => slot == Some(i),
                        Among::Only { slot, .. } => slot,
                        Among::AllBut(_) => false,
                    };
                    let term = ClearanceTerm::Obstacle { body: got.body, obstacle: i, slot };
                    let d = r.collision.term_distance(&g, &set, term);
                    prop_assert!((d - got.distance).abs() < 1e-12, "{:?}: term {} vs {}", got, d, got.distance);
                }
                Some(ObstacleId::Walls) => {
                    let only = matches!(among, Among::Only { .. });
                    prop_assert!(!only, "walls named by a one-obstacle query");
                }
                None => prop_assert!(false, "no obstacle named at {}", got.distance),
            }
        } else if want > upper + 1e-9 {
            prop_assert_eq!(got.distance, upper);
            prop_assert_eq!(got.obstacle, None);
        }
    }

    /// The bounded self-clearance queries against every pair measured in
    /// full: the nearest pair's distance below the bound (the bound itself
    /// above it), overall and per lower frame, and the threshold test. The
    /// bounding-sphere tests that skip far pairs never skip a nearer one.
    #[test]
    fn self_clearance_queries_match_brute_force(
        q in prop::array::uniform6(-PI..PI),
        upper in prop::option::of(0.0..0.4f64),
        margin in 0.0..0.1f64,
    ) {
        let r = robot();
        let c = &r.collision;
        let g = r.geometry(&q);
        let none = ObstacleSet::new(Vec::new(), None);
        let pair = |a: Body, b: Body| c.term_distance(&g, &none, ClearanceTerm::Pair(a, b));
        let upper = upper.unwrap_or(f64::INFINITY);
        let mut want = f64::INFINITY;
        let mut by_frame = [f64::INFINITY; 7];
        for &(a, b) in &c.self_pairs {
            let d = pair(a, b);
            want = want.min(d);
            let f = c.body_frame(a).min(c.body_frame(b));
            by_frame[f] = by_frame[f].min(d);
        }
        prop_assert_eq!(c.self_clearance_below(&g, upper).distance, want.min(upper));
        let got = c.self_clearance_by_frame_below(&g, upper);
        for f in 0..7 {
            prop_assert_eq!(got[f], by_frame[f].min(upper), "frame {}", f);
        }
        prop_assert_eq!(c.self_is_clear(&g, margin), want >= margin);
    }

    /// Link capsules against spheres and capsules agree with parry (whose GJK
    /// stops within about 1e-5 m here; the geom crate's sampled checks are the
    /// precise ones).
    #[test]
    fn link_capsules_agree_with_parry(q in prop::array::uniform6(-PI..PI), c in prop::array::uniform3(-0.9..0.9f64), d in prop::array::uniform3(-0.3..0.3f64), rad in 0.005..0.05f64) {
        let r = robot();
        let g = r.geometry(&q);
        let (c, d) = (Vec3::from(c), Vec3::from(d));
        let id = PPose::IDENTITY;
        for cap in &g.capsules {
            let ours_sphere = Shape::Sphere(Sphere { center: c, radius: rad }).segment_distance(&cap.a, &cap.b) - cap.radius;
            let ours_capsule = Shape::Capsule(Capsule { a: c, b: c + d, radius: rad }).segment_distance(&cap.a, &cap.b) - cap.radius;
            let pc = ps::Capsule::new(pv(&cap.a), pv(&cap.b), cap.radius);
            let ball = parry3d_f64::query::distance(&id, &pc, &PPose::from_translation(pv(&c)), &ps::Ball::new(rad)).unwrap().distance;
            let other = parry3d_f64::query::distance(&id, &pc, &id, &ps::Capsule::new(pv(&c), pv(&(c + d)), rad)).unwrap().distance;
            if ours_sphere > 1e-6 { prop_assert!((ours_sphere - ball).abs() < 1e-6 * ours_sphere.max(1.0), "{ours_sphere} vs {ball}"); } else { prop_assert!(ball < 1e-6); }
            if ours_capsule > 5e-5 { prop_assert!((ours_capsule - other).abs() < 5e-5, "{ours_capsule} vs {other}"); } else { prop_assert!(other < 1e-4); }
            prop_assert!(ours_capsule <= other + 1e-9, "never above parry: {ours_capsule} vs {other}");
        }
    }

    /// The motion bounds hold: along the straight joint-space motion, no
    /// capsule end point or box corner moves farther than
    /// `motion_bound_from` (the configuration-dependent one, itself never above
    /// the global `motion_bound`).
    #[test]
    fn motion_bound_bounds_every_point(a in prop::array::uniform6(-PI..PI), b in prop::array::uniform6(-PI..PI), s in 0.0..1.0f64) {
        let r = robot();
        let q: Joints = std::array::from_fn(|i| a[i] + s * (b[i] - a[i]));
        let bound = r.motion_bound(&a, &q);
        let dq: Joints = std::array::from_fn(|i| q[i] - a[i]);
        let local = r.motion_bound_from(&r.reach_at(&r.dh.frames(&a), &r.geometry(&a)), &dq);
        prop_assert!(local <= bound + 1e-12);
        let bound = local;
        let (g0, g1) = (r.geometry(&a), r.geometry(&q));
        for (c0, c1) in g0.capsules.iter().zip(&g1.capsules) {
            prop_assert!((c0.a - c1.a).norm() <= bound + 1e-12);
            prop_assert!((c0.b - c1.b).norm() <= bound + 1e-12);
        }
        for (b0, b1) in [(g0.tool, g1.tool), (g0.jaws, g1.jaws)] {
            let (b0, b1) = (b0.unwrap(), b1.unwrap());
            for (p, q) in b0.corners().iter().zip(b1.corners()) {
                prop_assert!((p - q).norm() <= bound + 1e-12);
            }
        }
    }
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(256))]

    /// The per-frame bounds hold: along the straight joint-space motion, no
    /// capsule end point or box corner that moves with frame f or a later one
    /// moves farther *in frame f* (its coordinates relative to DH frame f)
    /// than `motion_bounds_from(…)[f]`;
    /// the bound in the base frame is `motion_bound_from`'s, the flange's 0,
    /// and a later frame's never exceeds an earlier one's.
    #[test]
    fn per_frame_motion_bounds_bound_every_point(a in prop::array::uniform6(-PI..PI), b in prop::array::uniform6(-PI..PI), s in 0.0..1.0f64) {
        let r = robot();
        let q: Joints = std::array::from_fn(|i| a[i] + s * (b[i] - a[i]));
        let dq: Joints = std::array::from_fn(|i| q[i] - a[i]);
        let reach = r.reach_at(&r.dh.frames(&a), &r.geometry(&a));
        let bounds = r.motion_bounds_from(&reach, &dq);
        prop_assert_eq!(bounds[0], r.motion_bound_from(&reach, &dq));
        prop_assert_eq!(bounds[6], 0.0);
        for f in 1..7 {
            prop_assert!(bounds[f] <= bounds[f - 1]);
        }
        let (fa, fq) = (r.dh.frames(&a), r.dh.frames(&q));
        let (g0, g1) = (r.geometry(&a), r.geometry(&q));
        // Each point with the frame it moves with.
        let mut points: Vec<(usize, Vec3, Vec3)> = Vec::new();
        for ((c0, c1), c) in g0.capsules.iter().zip(&g1.capsules).zip(&r.collision.capsules) {
            points.push((c.frame, c0.a, c1.a));
            points.push((c.frame, c0.b, c1.b));
        }
        for (b0, b1) in [(g0.tool, g1.tool), (g0.jaws, g1.jaws)] {
            let (b0, b1) = (b0.unwrap(), b1.unwrap());
            points.extend(b0.corners().into_iter().zip(b1.corners()).map(|(p, q)| (6, p, q)));
        }
        for f in 0..7 {
            for (_, p0, p1) in points.iter().filter(|p| p.0 >= f) {
                let l0 = fa[f].inverse_transform_point(&(*p0).into());
                let l1 = fq[f].inverse_transform_point(&(*p1).into());
                prop_assert!((l0 - l1).norm() <= bounds[f] + 1e-12, "frame {}: {} > {}", f, (l0 - l1).norm(), bounds[f]);
            }
        }
    }
}

/// Each point the speed tests follow, with the frame it moves with: the
/// capsules' ends and the points of their surfaces beside the ends (offset
/// along the axes of the capsule's frame, so fixed to it), the boxes'
/// corners.
fn moving_points(r: &Robot, q: &Joints) -> Vec<(usize, Vec3)> {
    let g = r.geometry(q);
    let frames = r.dh.frames(q);
    let mut out = Vec::new();
    for (cap, c) in g.capsules.iter().zip(&r.collision.capsules) {
        for e in [cap.a, cap.b] {
            out.push((c.frame, e));
            for k in 0..3 {
                let off = frames[c.frame].rotation.matrix().column(k) * cap.radius;
                out.push((c.frame, e + off));
                out.push((c.frame, e - off));
            }
        }
    }
    for b in [g.tool, g.jaws].into_iter().flatten() {
        out.extend(b.corners().into_iter().map(|p| (6, p)));
    }
    out
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(256))]

    /// The axes' bounds are speed bounds over the whole motion: along the
    /// straight joint-space motion from `a` by `dq` (small steps as a
    /// proof bisects to, and whole motions), no capsule end, point of a
    /// capsule's surface beside its ends, or box corner that moves with
    /// frame f or a later one moves faster *in frame f* than
    /// `motion_bounds_at(…)[f]` per unit of the motion, over any of 64
    /// equal pieces (the chord of a piece is at most its arc); the flange's
    /// bound is 0 and a later frame's never exceeds an earlier one's. It
    /// fails without the second-order term (on the long motions) or
    /// without the spheres' radii.
    #[test]
    fn axes_bounds_bound_every_speed(a in prop::array::uniform6(-PI..PI), dir in prop::array::uniform6(-1.0..1.0f64), scale in prop::sample::select(vec![0.002, 0.02, 0.2, 1.0, 3.0])) {
        let r = robot();
        let dq: Joints = std::array::from_fn(|i| dir[i] * scale);
        let bounds = r.motion_bounds_at(&r.axes_at(&r.dh.frames(&a)), &dq);
        prop_assert_eq!(bounds[6], 0.0);
        for f in 1..7 {
            prop_assert!(bounds[f] <= bounds[f - 1]);
        }
        let points = |q: &Joints| moving_points(&r, q);
        let n = 64;
        let at = |k: usize| -> Joints { std::array::from_fn(|i| a[i] + dq[i] * k as f64 / n as f64) };
        let mut prev = (r.dh.frames(&at(0)), points(&at(0)));
        for k in 1..=n {
            let q = at(k);
            let next = (r.dh.frames(&q), points(&q));
            for (f, bound) in bounds.iter().enumerate() {
                for ((frame, p0), (_, p1)) in prev.1.iter().zip(&next.1) {
                    if *frame < f {
                        continue;
                    }
                    let l0 = prev.0[f].inverse_transform_point(&(*p0).into());
                    let l1 = next.0[f].inverse_transform_point(&(*p1).into());
                    let step = (l0 - l1).norm();
                    prop_assert!(step <= bound / n as f64 + 1e-12, "frame {} piece {}: {} > {}", f, k, step * n as f64, bound);
                }
            }
            prev = next;
        }
    }
}

/// A robot file with one edit; the error must be one line naming the key.
fn expect_bad(edit: (&str, &str), key: &str) {
    let text = std::fs::read_to_string(configs().join("ur5e.toml")).unwrap();
    assert!(text.contains(edit.0), "fixture: {}", edit.0);
    let e = Robot::from_toml_str("bad.toml", &text.replacen(edit.0, edit.1, 1)).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("bad.toml: ") && msg.contains(key) && !msg.contains('\n'),
        "{msg}"
    );
}

#[test]
fn bad_robot_files() {
    expect_bad(
        (
            "d = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996]",
            "d = [0.1625, 0.0, 0.0, 0.1333, 0.0997]",
        ),
        "dh.d",
    );
    expect_bad(
        (
            "d = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996]",
            "d = [0.1625, 0.0, 0.0, nan, 0.0997, 0.0996]",
        ),
        "dh.d[3]",
    );
    expect_bad(
        (
            "alpha_deg = [90.0, 0.0, 0.0, 90.0, -90.0, 0.0]",
            "alpha_deg = [90.0, 0.0, 0.0, 90.0, 90.0, 0.0]",
        ),
        "dh.alpha_deg[4]",
    );
    expect_bad(("a = [0.0, -0.425,", "a = [0.1, -0.425,"), "dh.a[0]");
    expect_bad(("radius = 0.075", "radius = -0.075"), "capsules[0].radius");
    expect_bad(("frame = 0", "frame = 7"), "capsules[0].frame");
    expect_bad(
        ("[\"base\", \"forearm\"]", "[\"base\", \"tail\"]"),
        "self_collision.pairs[0][1]",
    );
    expect_bad(
        ("home_deg = [-124.7,", "home_deg = [-720.0,"),
        "joints.home_deg[0]",
    );
    expect_bad(("jaw_depth = 0.05", "jaw_depth = 0.5"), "tool.jaw_depth");
    expect_bad(
        (
            "max_tcp_speed = 0.25",
            "max_tcp_speed = 0.25\ncolour = \"blue\"",
        ),
        "tool.colour",
    );
    // The elbow folded onto the shoulder at home.
    expect_bad(
        (
            "home_deg = [-124.7, -159.5, 77.3,",
            "home_deg = [0.0, -60.0, 178.0,",
        ),
        "home is in self-collision",
    );
    let e = Robot::load(Path::new("/nonexistent/robot.toml")).unwrap_err();
    assert!(e.to_string().contains("cannot read"));
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(256))]

    /// The travel bound is the integral it states: never below the
    /// integral of min(r, va + a·s, vb + a·(1 − s)) by the midpoint rule
    /// over 4 096 pieces (the integrand is piecewise linear with at most
    /// three kinks, so the rule is within a/4096² of it), within 1e-6
    /// relative above it, and never above the uniform bound min(r, va + a,
    /// vb + a), which it is when a = 0.
    #[test]
    fn travel_bound_is_the_integral_of_the_speed_bound(r in 0.0..2.0f64, va in 0.0..2.0f64, vb in 0.0..2.0f64, a in prop::sample::select(vec![0.0, 1e-6, 0.01, 0.5, 3.0])) {
        let bound = travel_bound(r, va, vb, a);
        let uniform = r.min(va + a).min(vb + a);
        prop_assert!(bound <= uniform);
        if a == 0.0 {
            prop_assert_eq!(bound, uniform);
        }
        let n = 4096;
        let integral: f64 = (0..n)
            .map(|k| {
                let s = (k as f64 + 0.5) / n as f64;
                r.min(va + a * s).min(vb + a * (1.0 - s))
            })
            .sum::<f64>()
            / n as f64;
        // The rule is exact on each linear stretch; each of the (at most
        // three) kinks, a slope jump of at most 2a, costs at most 2a·h²/8.
        let rule = a / (n * n) as f64 + 1e-12;
        prop_assert!(bound >= integral - rule, "{} < {}", bound, integral);
        prop_assert!(bound <= integral * (1.0 + 1e-6) + rule, "{} > {}", bound, integral);
    }

    /// What lets a motion proof's halves take half of their whole's
    /// first-order bounds: `first_order_bounds` is even in the step and
    /// halving the step halves it exactly, and changing each joint's step by
    /// at most δ_j changes it, in every frame, by at most
    /// `first_order_step_sensitivity(δ)` (changes from 1e-12 to 0.3 rad, on
    /// steps from 0.002 to 3 rad). The sensitivity check fails with the
    /// bound scaled by 1/4 (checked; it passes at 1/2: the reach from an
    /// axis bounds the spheres' distances from it loosely).
    #[test]
    fn first_order_bounds_halve_and_move_within_their_sensitivity(
        a in prop::array::uniform6(-PI..PI),
        dir in prop::array::uniform6(-1.0..1.0f64),
        scale in prop::sample::select(vec![0.002, 0.02, 0.2, 1.0, 3.0]),
        change in prop::array::uniform6(-1.0..1.0f64),
        size in prop::sample::select(vec![1e-12, 1e-6, 1e-3, 0.3]),
    ) {
        let r = robot();
        let axes = r.axes_at(&r.dh.frames(&a));
        let dq: Joints = std::array::from_fn(|i| dir[i] * scale);
        let first = r.first_order_bounds(&axes, &dq);
        prop_assert_eq!(first, r.first_order_bounds(&axes, &dq.map(|v| -v)));
        prop_assert_eq!(first.map(|v| 0.5 * v), r.first_order_bounds(&axes, &dq.map(|v| 0.5 * v)));
        let moved: Joints = std::array::from_fn(|i| dq[i] + change[i] * size);
        let delta: Joints = std::array::from_fn(|i| (moved[i] - dq[i]).abs());
        let bound = r.first_order_step_sensitivity(&delta);
        let other = r.first_order_bounds(&axes, &moved);
        for f in 0..7 {
            // The two values' own rounding, far below the smallest change.
            let noise = 1e-15 * first[f].max(other[f]);
            prop_assert!((other[f] - first[f]).abs() <= bound + noise, "frame {}: {} → {}, bound {}", f, first[f], other[f], bound);
        }
    }

    /// What the motion validator's travel bound rests on, in every frame:
    /// along a straight joint-space motion a → b (small steps as a proof
    /// bisects to, and whole motions), every followed point's speed over
    /// each of 64 equal pieces is at most the first-order part of
    /// `motion_bounds_at` from a plus the second-order part A per unit of
    /// the parameter from a (and the same from b), and its whole path over
    /// the pieces is at most `travel_bound` of those and the reach sums.
    /// The path check fails with the travel bound scaled by 0.8, the speed
    /// checks with A scaled by 0.1 (they pass at 0.25: A is loose).
    #[test]
    fn travel_bounds_bound_every_path(a in prop::array::uniform6(-PI..PI), dir in prop::array::uniform6(-1.0..1.0f64), scale in prop::sample::select(vec![0.002, 0.02, 0.2, 1.0, 3.0])) {
        let r = robot();
        let dq: Joints = std::array::from_fn(|i| dir[i] * scale);
        let back: Joints = std::array::from_fn(|i| -dq[i]);
        let b: Joints = std::array::from_fn(|i| a[i] + dq[i]);
        let change = r.speed_change_bounds(&dq);
        let from_a = r.motion_bounds_at(&r.axes_at(&r.dh.frames(&a)), &dq);
        let from_b = r.motion_bounds_at(&r.axes_at(&r.dh.frames(&b)), &back);
        let reach_a = r.motion_bounds_from(&r.reach_at(&r.dh.frames(&a), &r.geometry(&a)), &dq);
        let reach_b = r.motion_bounds_from(&r.reach_at(&r.dh.frames(&b), &r.geometry(&b)), &back);
        let n = 64;
        let at = |k: usize| -> Joints { std::array::from_fn(|i| a[i] + dq[i] * k as f64 / n as f64) };
        let samples: Vec<_> = (0..=n).map(|k| (r.dh.frames(&at(k)), moving_points(&r, &at(k)))).collect();
        for f in 0..7 {
            let (va, vb) = (from_a[f] - change[f], from_b[f] - change[f]);
            let travel = travel_bound(reach_a[f].min(reach_b[f]), va, vb, change[f]);
            let count = samples[0].1.len();
            for i in (0..count).filter(|&i| samples[0].1[i].0 >= f) {
                let mut path = 0.0;
                for k in 1..=n {
                    let (f0, p0) = (&samples[k - 1].0[f], samples[k - 1].1[i].1);
                    let (f1, p1) = (&samples[k].0[f], samples[k].1[i].1);
                    let step = (f0.inverse_transform_point(&p0.into()) - f1.inverse_transform_point(&p1.into())).norm();
                    // The piece's speed at most the bound at its far end from
                    // either end of the motion.
                    let (s0, s1) = ((k - 1) as f64 / n as f64, k as f64 / n as f64);
                    let speed = step * n as f64;
                    prop_assert!(speed <= va + change[f] * s1 + 1e-9, "frame {} piece {}: {} > {} + {}·{}", f, k, speed, va, change[f], s1);
                    prop_assert!(speed <= vb + change[f] * (1.0 - s0) + 1e-9, "frame {} piece {} from b: {} > {} + {}·{}", f, k, speed, vb, change[f], 1.0 - s0);
                    path += step;
                }
                prop_assert!(path <= travel + 1e-9, "frame {}: path {} > travel {}", f, path, travel);
            }
        }
    }
}
