//! Property tests of the arm simplifiers, the optimiser and the timing, on
//! the shipped tree, over random seeds.

mod common;

use std::cell::Cell;

use common::World;
use kinoplan_plan::arm::optimize::optimize;
use kinoplan_plan::arm::rrt;
use kinoplan_plan::arm::smooth::{
    GREEDY_PASSES, MeasuredPath, densify, greedy_shortcut, node_elimination,
    node_elimination_measured, shortcut,
};
use kinoplan_plan::arm::space::Contact;
use kinoplan_plan::arm::trajectory::{state_at, time_path};
use kinoplan_plan::arm::{ArmSpace, lerp};
use kinoplan_plan::{PlanResult, Termination};
use kinoplan_testkit::check_counting;
use kinoplan_ur5::Joints;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A raw path home → branch `id`'s pre-cut pose from the paper's RRT or
/// from RRT-Connect.
fn raw_path(w: &World, space: &ArmSpace, id: u32, seed: u64, connect: bool) -> Option<Vec<Joints>> {
    if connect {
        return w.connect(space, id, seed);
    }
    rrt_path(w, space, id, seed).map(|(r, _)| r.path)
}

/// The paper's RRT home → branch `id`'s pre-cut pose, with the path as it
/// measured it.
fn rrt_path(
    w: &World,
    space: &ArmSpace,
    id: u32,
    seed: u64,
) -> Option<(PlanResult<Joints>, MeasuredPath)> {
    let goals = w.goals(id);
    let pre_cut = w.robot.tcp_pose(&goals[0]);
    let target = pre_cut.translation.vector;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let settings = rrt::RrtSettings {
        max_iterations: 3000,
        ..w.scene.planner.rrt(&space.tcp(&w.home), &target)
    };
    rrt::solve(
        space,
        &w.home,
        &pre_cut.rotation,
        &target,
        &goals,
        &settings,
        &mut rng,
        &Termination::none(),
    )
    .ok()
}

/// Dense re-check: `ok` holds at states every ≤ 1 mm of arm motion.
fn densely(space: &ArmSpace, path: &[Joints], ok: impl Fn(&Joints) -> bool) -> bool {
    path.windows(2).all(|w| {
        let n = ((space.robot.motion_bound(&w[0], &w[1]) / 0.001).ceil() as usize).max(1);
        (0..=n).all(|k| ok(&lerp(&w[0], &w[1], k as f64 / n as f64)))
    })
}

/// Over `cases` motions drawn by `motion` (a space and two configurations),
/// those between valid ends that the motion validator proves valid are valid
/// at states every ≤ 1 mm of arm motion, both verdicts occur at least 8
/// times, each end's certificate has the state checker's slack, and a
/// chain's step (`certify_step`, from a certificate with another cap)
/// gives the same verdict.
fn assert_validator_is_sound<'w, S: Strategy>(
    cases: u32,
    strategy: S,
    motion: impl Fn(S::Value) -> (ArmSpace<'w>, Joints, Joints),
) {
    let (valid, invalid) = (Cell::new(0), Cell::new(0));
    check_counting(file!(), cases, strategy, |v| {
        let (space, a, b) = motion(v);
        for q in [&a, &b] {
            for cap in [0.01, 0.1, f64::INFINITY] {
                prop_assert_eq!(
                    space.certificate(q, cap).slack,
                    space.certificate_value(q, cap)
                );
            }
        }
        if !space.is_valid(&a) || !space.is_valid(&b) {
            return Ok(false);
        }
        // A chain's step, from a certificate capped elsewhere, agrees.
        let stepped = space.certify_step(&a, &space.certificate(&a, 0.05), &b);
        prop_assert_eq!(stepped.is_some(), space.edge_is_valid(&a, &b));
        if let Some(c) = stepped {
            prop_assert_eq!(
                c.slack,
                space
                    .certificate(&b, space.robot.motion_bound(&a, &b))
                    .slack
            );
        }
        if space.edge_is_valid(&a, &b) {
            valid.set(valid.get() + 1);
            prop_assert!(densely(&space, &[a, b], |q| space
                .certificate_value(q, f64::INFINITY)
                >= 0.0));
        } else {
            invalid.set(invalid.get() + 1);
        }
        Ok(true)
    });
    assert!(
        valid.get() >= 8 && invalid.get() >= 8,
        "{} valid, {} not",
        valid.get(),
        invalid.get()
    );
}

/// The motion validator is sound where it matters, next to the branch being
/// cut: random motions between configurations near a pre-cut pose (motions
/// between valid ends that pass through an obstacle included).
#[test]
fn motion_validator_is_sound_next_to_the_target() {
    let w = World::new();
    assert_validator_is_sound(
        128,
        (
            prop::sample::select(vec![2u32, 3, 6, 7, 8]),
            prop::array::uniform6(-0.2..0.2f64),
            prop::array::uniform6(-0.8..0.8f64),
        ),
        |(id, da, db)| {
            let goal = w.goals(id)[0];
            let a: Joints = std::array::from_fn(|j| goal[j] + da[j]);
            let b: Joints = std::array::from_fn(|j| goal[j] + db[j]);
            (w.space(id), a, b)
        },
    );
}

/// The shortcutter's cheap length test never rejects a motion the measure
/// would keep: whenever it says a motion's TCP length exceeds a bound, the
/// measured length does; and it does say so for most bounds below the
/// measure (the test is not vacuous).
#[test]
fn length_probe_is_a_lower_bound_of_the_measure() {
    let w = World::new();
    let space = w.space(8);
    let said = check_counting(
        file!(),
        256,
        (
            prop::array::uniform6(-1.5..1.5f64),
            prop::array::uniform6(-1.5..1.5f64),
            0.9..1.0f64,
        ),
        |(da, db, f)| {
            let a: Joints = std::array::from_fn(|j| w.home[j] + da[j]);
            let b: Joints = std::array::from_fn(|j| w.home[j] + db[j]);
            let measured = space.tcp_edge_length(&a, &b);
            // Bounds just below and just above the measure.
            for bound in [measured * f, measured - 1e-6, measured, measured + 1e-9] {
                let exceeds = space.tcp_edge_length_exceeds(&a, &b, bound);
                prop_assert!(!exceeds || measured > bound, "{measured} vs {bound}");
            }
            Ok(space.tcp_edge_length_exceeds(&a, &b, measured * f))
        },
    );
    assert!(
        said >= 200,
        "the probe rejected only {said} of 256 bounds 0-10% below the measure"
    );
}

/// The TCP length measure is the arc length: on motions from near home by
/// up to 3 rad per joint (wide enough that the top pieces' half steps
/// exceed π/3 and their midpoints take the trigonometry directly), within
/// 3e-5 relative plus 5 µm of the chords over 20 000 equal pieces placed by
/// the full pose's forward kinematics (which approach the arc from below;
/// each of the measure's last pieces may fall ~1 µm short of its arc: the
/// worst of these cases is 2.3e-5 m on a 1.13 m motion, 1.9 µm on a 19 mm
/// one), and never above them by more than rounding.
#[test]
fn tcp_measure_is_the_arc_length() {
    let w = World::new();
    let space = w.space(8);
    check_counting(
        file!(),
        64,
        (
            prop::array::uniform6(-0.5..0.5f64),
            prop::array::uniform6(-1.0..1.0f64),
            prop::sample::select(vec![0.01, 0.3, 1.0, 3.0]),
        ),
        |(da, dir, scale)| {
            let a: Joints = std::array::from_fn(|j| w.home[j] + da[j]);
            let b: Joints = std::array::from_fn(|j| a[j] + dir[j] * scale);
            let measured = space.tcp_edge_length(&a, &b);
            let n = 20_000;
            let at = |k: usize| {
                w.robot
                    .tcp_pose(&lerp(&a, &b, k as f64 / n as f64))
                    .translation
                    .vector
            };
            let dense: f64 = (1..=n).map(|k| (at(k) - at(k - 1)).norm()).sum();
            prop_assert!(
                measured <= dense + 1e-12,
                "{measured} above the dense chords {dense}"
            );
            prop_assert!(
                dense - measured <= 3e-5 * dense + 5e-6,
                "{measured} vs {dense}"
            );
            Ok(true)
        },
    );
}

/// The smallest `g` over the reports' samples of `path` (every 2 mm of arm
/// motion by the motion bound, as `ArmSpace::min_clearance_along` places
/// them), each measured in full.
fn every_sample_min(space: &ArmSpace, path: &[Joints], g: impl Fn(&Joints) -> f64) -> f64 {
    let mut m = g(&path[0]);
    for e in path.windows(2) {
        let n = ((space.robot.motion_bound(&e[0], &e[1]) / 0.002).ceil() as usize).clamp(1, 20_000);
        for k in 1..=n {
            m = m.min(g(&lerp(&e[0], &e[1], k as f64 / n as f64)));
        }
    }
    m
}

/// `ArmSpace::min_clearances_along` gives the two sampled minima it walks
/// together, to everything and to the others, exactly as their own walks
/// do, with the target met either way (an obstacle for every part, or
/// through the jaws' slot).
fn both_minima_in_one_walk(w: &World, id: u32, path: &[Joints]) -> Result<(), TestCaseError> {
    for space in [w.space(id), w.space(id).with_contact(Contact::Slot)] {
        let alone = (
            space.min_clearance_along(path),
            space.min_clearance_to_others_along(path),
        );
        prop_assert_eq!(space.min_clearances_along(path), alone);
    }
    Ok(())
}

/// The skip where it matters most: on paths out and back (from near a
/// pre-cut pose, out by up to 1.2 rad, back near it), visited from the end
/// back, the clearance rises towards the far waypoint (long skips) and
/// falls again into the first dip, which a skip longer than the arm's
/// motion allows can jump into (this fails with the joint axes' skip ten
/// times too long; the test above only with the global one fifty times).
#[test]
fn sampled_minima_find_the_first_dip_of_an_out_and_back_path() {
    let w = World::new();
    check_counting(
        file!(),
        48,
        (
            prop::sample::select(vec![2u32, 3, 6, 8]),
            prop::array::uniform6(-0.1..0.1f64),
            prop::array::uniform6(-1.2..1.2f64),
            prop::array::uniform6(-0.1..0.1f64),
        ),
        |(id, da, far, db)| {
            let space = w.space(id);
            let goal = w.goals(id)[0];
            let path: Vec<Joints> = [da, far, db]
                .iter()
                .map(|d| std::array::from_fn(|j| goal[j] + d[j]))
                .collect();
            let every = every_sample_min(&space, &path, |q| {
                space.obstacle_clearance(q, f64::INFINITY)
            });
            prop_assert_eq!(space.min_clearance_along(&path), every);
            both_minima_in_one_walk(&w, id, &path)?;
            Ok(every > 0.0)
        },
    );
}

/// The reports' sampled minima skip samples that cannot go below the
/// smallest value so far; they equal the minimum over every sample, each
/// measured in full, on straight motions through configurations near the
/// pre-cut poses (the nearest approach often inside a motion, where the
/// skipping could pass it).
#[test]
fn sampled_minima_equal_the_minimum_over_every_sample() {
    let w = World::new();
    let separated = check_counting(
        file!(),
        64,
        (
            prop::sample::select(vec![2u32, 3, 6, 8]),
            prop::array::uniform6(-0.6..0.6f64),
            prop::array::uniform6(-0.6..0.6f64),
        ),
        |(id, da, db)| {
            let space = w.space(id);
            let goal = w.goals(id)[0];
            let path: Vec<Joints> = [da, db]
                .iter()
                .map(|d| std::array::from_fn(|j| goal[j] + d[j]))
                .collect();
            let every = |g: &dyn Fn(&Joints) -> f64| every_sample_min(&space, &path, g);
            let clearance = every(&|q| space.obstacle_clearance(q, f64::INFINITY));
            prop_assert_eq!(space.min_clearance_along(&path), clearance);
            let others = every(&|q| space.clearance_to_others(q, f64::INFINITY));
            prop_assert_eq!(space.min_clearance_to_others_along(&path), others);
            both_minima_in_one_walk(&w, id, &path)?;
            Ok(clearance > 0.0)
        },
    );
    assert!(
        separated >= 16,
        "only {separated} of 64 motions kept clear: little skipped"
    );
}

/// The same for the arm alone (no obstacles): random motions of the elbow
/// and the wrist from configurations near the pre-cut poses, where the
/// forearm and the cutter are a few centimetres apart (the self-collision
/// pairs' bounds).
#[test]
fn motion_validator_is_sound_for_self_collision() {
    let w = World::new();
    let empty = kinoplan_geom::ObstacleSet::new(Vec::new(), None);
    assert_validator_is_sound(
        128,
        (
            prop::sample::select(vec![2u32, 3, 6, 7, 8]),
            prop::array::uniform6(-0.3..0.3f64),
            prop::array::uniform4(-3.0..3.0f64),
        ),
        |(id, da, dw)| {
            let goal = w.goals(id)[0];
            let a: Joints = std::array::from_fn(|j| goal[j] + da[j]);
            let mut b = a;
            for k in 0..4 {
                b[2 + k] += dw[k];
            }
            let space = ArmSpace::new(&w.robot, &empty, None, w.scene.planner.contact_margin);
            (space, a, b)
        },
    );
}

/// Node elimination and both shortcutters never lengthen a path and never make
/// it collide; their output starts and ends where the input does.
#[test]
fn simplifiers_never_lengthen_or_collide() {
    let w = World::new();
    let cases = 24;
    let planned = check_counting(
        file!(),
        cases,
        (
            0u64..10_000,
            prop::sample::select(vec![3u32, 4, 7, 8]),
            any::<bool>(),
        ),
        |(seed, id, connect)| {
            let space = w.space(id);
            let Some(path) = raw_path(&w, &space, id, seed, connect) else {
                return Ok(false);
            };
            prop_assert!(space.path_is_valid(&path));
            let before = space.tcp_length(&path);
            let term = Termination::none();
            let smoothed = node_elimination(&space, &path, &term).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
            let short = shortcut(&space, &path, 100, &mut rng, &term).unwrap();
            let greedy = greedy_shortcut(&space, &path, &term).unwrap();
            for p in [&smoothed, &short, &greedy] {
                prop_assert_eq!(p.first(), path.first());
                prop_assert_eq!(p.last(), path.last());
                prop_assert!(
                    space.tcp_length(p) <= before + 1e-9,
                    "{} > {}",
                    space.tcp_length(p),
                    before
                );
                prop_assert!(space.path_is_valid(p));
                prop_assert!(densely(&space, p, |q| space
                    .certificate_value(q, f64::INFINITY)
                    >= 0.0));
            }
            Ok(true)
        },
    );
    assert!(planned >= 16, "only {planned} of {cases} planned");
}

/// The paper's node elimination written plainly, every length measured
/// where it is needed and no early rejection: the reference the simplifier
/// must agree with waypoint for waypoint (its shortcuts only skip work).
fn paper_node_elimination(space: &ArmSpace, path: &[Joints]) -> Vec<Joints> {
    if path.len() < 3 {
        return path.to_vec();
    }
    let mut out = vec![path[0]];
    let mut to_next = space.tcp_edge_length(&path[0], &path[1]);
    for k in 1..path.len() - 1 {
        let n = *out.last().unwrap();
        let (a, b) = (path[k], path[k + 1]);
        let onward = space.tcp_edge_length(&a, &b);
        let direct = space.tcp_edge_length(&n, &b);
        if direct < to_next + onward && space.edge_is_valid(&n, &b) {
            to_next = direct;
        } else {
            out.push(a);
            to_next = onward;
        }
    }
    out.push(path[path.len() - 1]);
    out
}

/// OMPL-style shortcutting written plainly (each span's length summed
/// afresh, no early rejection, no memory of tried spans), then the paper's
/// node elimination: the reference [`shortcut`] must agree with.
fn plain_shortcut(space: &ArmSpace, path: &[Joints], attempts: usize, seed: u64) -> Vec<Joints> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = densify(path, 0.1);
    for _ in 0..attempts {
        if p.len() < 3 {
            break;
        }
        let i = rng.random_range(0..p.len() - 2);
        let j = rng.random_range(i + 2..p.len());
        plain_join(space, &mut p, i, j);
    }
    paper_node_elimination(space, &p)
}

/// The shortcutters' test written plainly: waypoints `i` and `j` of `p`
/// joined directly when that motion is shorter in TCP length than the span
/// (each length measured afresh) and valid; whether they were.
fn plain_join(space: &ArmSpace, p: &mut Vec<Joints>, i: usize, j: usize) -> bool {
    let before: f64 = p[i..=j]
        .windows(2)
        .map(|w| space.tcp_edge_length(&w[0], &w[1]))
        .sum();
    let joined = space.tcp_edge_length(&p[i], &p[j]) < before && space.edge_is_valid(&p[i], &p[j]);
    if joined {
        p.drain(i + 1..j);
    }
    joined
}

/// Greedy shortcutting written plainly (each span's length summed afresh,
/// no early rejection): [`GREEDY_PASSES`] passes, each over the path
/// densified to 0.1 rad, joining each waypoint i to the first of last,
/// i + (last − i)/2, … that is shorter and valid; then the paper's node
/// elimination. The reference [`greedy_shortcut`] must agree with.
fn plain_greedy(space: &ArmSpace, path: &[Joints]) -> Vec<Joints> {
    let mut p = path.to_vec();
    for _ in 0..GREEDY_PASSES {
        p = densify(&p, 0.1);
        let mut i = 0;
        while i + 2 < p.len() {
            let mut j = p.len() - 1;
            while j >= i + 2 {
                if plain_join(space, &mut p, i, j) {
                    break;
                }
                j = i + (j - i) / 2;
            }
            i += 1;
        }
    }
    paper_node_elimination(space, &p)
}

/// Both shortcutters, with their cached measures, skipped repeats and
/// early rejections, shorten exactly as their plain versions do.
#[test]
fn shortcutters_agree_with_their_plain_rules() {
    let w = World::new();
    let cases = 8;
    let planned = check_counting(
        file!(),
        cases,
        (0u64..10_000, prop::sample::select(vec![3u32, 6, 8])),
        |(seed, id)| {
            let space = w.space(id);
            let Some(path) = w.connect(&space, id, seed) else {
                return Ok(false);
            };
            let none = Termination::none();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let short = shortcut(&space, &path, 200, &mut rng, &none).unwrap();
            prop_assert_eq!(short, plain_shortcut(&space, &path, 200, seed));
            let greedy = greedy_shortcut(&space, &path, &none).unwrap();
            prop_assert_eq!(greedy, plain_greedy(&space, &path));
            Ok(true)
        },
    );
    assert!(planned >= 6, "only {planned} of {cases} planned");
}

/// The RRT hands node elimination its path as measuring gives it: every
/// waypoint's TCP position and every motion's length bit for bit, the
/// path's cost their sum as `tcp_length` sums them, and node elimination
/// from those measures, or from the bare waypoints, the paper's rule's
/// path.
#[test]
fn a_measured_path_is_what_measuring_gives() {
    let w = World::new();
    let cases = 12;
    let planned = check_counting(
        file!(),
        cases,
        (0u64..10_000, prop::sample::select(vec![2u32, 3, 7, 9])),
        |(seed, id)| {
            let space = w.space(id);
            let Some((r, measured)) = rrt_path(&w, &space, id, seed) else {
                return Ok(false);
            };
            prop_assert_eq!(measured.path(), r.path.as_slice());
            let again = MeasuredPath::new(&space, r.path.clone());
            prop_assert_eq!(&measured, &again);
            for (k, q) in r.path.windows(2).enumerate() {
                prop_assert_eq!(measured.lengths()[k], space.tcp_edge_length(&q[0], &q[1]));
            }
            for (p, q) in measured.tcp().iter().zip(&r.path) {
                prop_assert_eq!(*p, space.tcp(q));
            }
            prop_assert_eq!(r.cost, space.tcp_length(&r.path));
            let term = Termination::none();
            let reference = paper_node_elimination(&space, &r.path);
            prop_assert_eq!(
                &node_elimination_measured(&space, &measured, &term).unwrap(),
                &reference
            );
            prop_assert_eq!(
                &node_elimination(&space, &r.path, &term).unwrap(),
                &reference
            );
            Ok(true)
        },
    );
    assert!(planned >= 8, "only {planned} of {cases} planned");
}

/// Wherever the optimiser claims success, every interior waypoint keeps
/// the 60 mm clearance and every motion is collision-free.
#[test]
fn optimizer_meets_the_clearance_when_it_succeeds() {
    let w = World::new();
    let cases = 24;
    let optimized = check_counting(
        file!(),
        cases,
        (0u64..10_000, prop::sample::select(vec![2u32, 6])),
        |(seed, id)| {
            let space = w.space(id);
            let Some(path) = raw_path(&w, &space, id, seed, false) else {
                return Ok(false);
            };
            let term = Termination::none();
            let smoothed = node_elimination(&space, &path, &term).unwrap();
            let clear = w.clear_space(id);
            let settings = w.scene.planner.optimize();
            let Ok(o) = optimize(&clear, &smoothed, &settings, &term) else {
                return Ok(false);
            };
            // 60 mm from every other obstacle, densely, along every motion;
            // the contact margin from the branch being cut.
            let kept = densely(&clear, &o.path, |q| {
                clear.clearance_to_others(q, f64::INFINITY) >= 0.06
                    && clear.certificate_value(q, f64::INFINITY) >= 0.0
            });
            prop_assert!(kept, "the clearance is kept densely");
            prop_assert!(o.min_sampled_clearance >= 0.06);
            prop_assert!(clear.path_is_valid(&o.path));
            prop_assert_eq!(o.path.first(), smoothed.first());
            prop_assert_eq!(o.path.last(), smoothed.last());
            Ok(true)
        },
    );
    assert!(optimized >= 8, "only {optimized} of {cases} optimised");
}

/// The timed trajectory respects the joint and tool speed limits and every
/// sample of it is collision-free.
#[test]
fn timed_trajectory_is_within_limits_and_clear() {
    let w = World::new();
    let cases = 24;
    let timed = check_counting(file!(), cases, 0u64..10_000, |seed| {
        let space = ArmSpace::new(
            &w.robot,
            w.scene.obstacles(),
            w.scene.obstacle_index(8),
            0.005,
        );
        let Some(path) = raw_path(&w, &space, 8, seed, true) else {
            return Ok(false);
        };
        let timing = time_path(&space, &path, 2.0);
        prop_assert!((timing.total - (2.0 * timing.out + 2.0)).abs() < 1e-12);
        let dt = 0.002;
        let steps = (timing.total / dt).ceil() as usize;
        let mut prev = state_at(&path, &timing, 0.0);
        prop_assert_eq!(prev, w.home);
        let mut prev_tcp = space.tcp(&prev);
        for k in 1..=steps {
            let t = (k as f64 * dt).min(timing.total);
            let q = state_at(&path, &timing, t);
            let h = t - (k - 1) as f64 * dt;
            for j in 0..6 {
                prop_assert!(
                    (q[j] - prev[j]).abs() / h <= w.robot.max_velocity[j] * 1.001,
                    "joint {j} too fast at t = {t}"
                );
            }
            let p = space.tcp(&q);
            prop_assert!(
                (p - prev_tcp).norm() / h <= w.robot.max_tcp_speed * 1.001,
                "tool too fast at t = {t}"
            );
            prop_assert!(
                space.certificate_value(&q, f64::INFINITY) >= 0.0,
                "collision at t = {t}"
            );
            prev = q;
            prev_tcp = p;
        }
        prop_assert_eq!(prev, w.home);
        Ok(true)
    });
    assert!(timed >= 22, "only {timed} of {cases} planned");
}

/// The TCP's peak speed along a motion, as the trajectory timing bounds it,
/// is never below the true peak (the analytic Jacobian's speed at 4 097
/// points of the motion) and within 1 % above it: for the UR5e's TCP and
/// for one far outside the cutter (0.3 m aside, 0.4 m ahead), on motions
/// from near home of up to 2 rad per joint; the motion back has the same
/// bound, to the bit (the way back of a trajectory is timed as the way
/// out). Fails with the starting pieces never halved (far above the peak).
#[test]
fn peak_tcp_speed_is_bounded_and_tight() {
    use kinoplan_plan::arm::trajectory::peak_tcp_speed;
    let w = World::new();
    let mut far = w.robot.clone();
    far.tcp = kinoplan_ur5::Pose::from_parts(
        nalgebra::Translation3::new(0.3, 0.0, 0.4),
        far.tcp.rotation,
    );
    let home = w.home;
    let strategy = (
        prop::array::uniform6(-0.6..0.6f64),
        prop::array::uniform6(-1.0..1.0f64),
        prop::sample::select(vec![0.05, 0.5, 2.0]),
        any::<bool>(),
    );
    let checked = check_counting(file!(), 64, strategy, |(off, dir, scale, use_far)| {
        let robot = if use_far { &far } else { &w.robot };
        let space = ArmSpace::new(robot, w.scene.obstacles(), None, 0.005);
        let a: Joints = std::array::from_fn(|j| home[j] + off[j]);
        let b: Joints = std::array::from_fn(|j| a[j] + dir[j] * scale);
        let n = 4096;
        let true_peak = (0..=n)
            .map(|k| {
                let (_, jac) = robot.tcp_jacobian(&lerp(&a, &b, k as f64 / n as f64));
                (0..6)
                    .fold(nalgebra::Vector3::zeros(), |v, j| {
                        v + jac[j] * (b[j] - a[j])
                    })
                    .norm()
            })
            .fold(0.0, f64::max);
        let peak = peak_tcp_speed(&space, &a, &b);
        prop_assert_eq!(peak, peak_tcp_speed(&space, &b, &a), "the way back differs");
        prop_assert!(
            peak >= true_peak * (1.0 - 1e-12),
            "{peak} below the peak {true_peak}"
        );
        prop_assert!(
            peak <= true_peak * 1.01 + 1e-9,
            "{peak} too far above the peak {true_peak}"
        );
        Ok(true)
    });
    assert!(checked >= 64, "only {checked} motions checked");
}

/// A clearance term's kind, for the tests that count them: a link against
/// an obstacle (0), the cutter's box or jaws against one (1), the blades
/// against the branch in the slot (2), a self-collision pair (3).
fn term_kind(t: kinoplan_ur5::ClearanceTerm) -> usize {
    use kinoplan_ur5::{Body, ClearanceTerm};
    match t {
        ClearanceTerm::Obstacle {
            body: Body::Jaws,
            slot: true,
            ..
        } => 2,
        ClearanceTerm::Obstacle {
            body: Body::Link(_),
            ..
        } => 0,
        ClearanceTerm::Obstacle { .. } => 1,
        ClearanceTerm::Pair(..) => 3,
    }
}

/// Counts one more case of kind `i`.
fn tally<const N: usize>(kinds: &Cell<[u32; N]>, i: usize) {
    let mut k = kinds.get();
    k[i] += 1;
    kinds.set(k);
}

/// The term a certificate names reproduces its value: measured alone by
/// [`ArmSpace::term_slack`], the part–obstacle distance or self-collision
/// pair that sets the certificate gives the certificate's value (what the
/// optimiser's forward differences of that term rely on), for
/// configurations near the pre-cut poses, the target met as an obstacle or
/// through the slot, with and without the 60 mm clearance. Obstacle terms,
/// blade terms and pair terms all occur.
#[test]
fn certificate_terms_reproduce_the_certificate() {
    use kinoplan_plan::arm::space::Contact;
    let w = World::new();
    let ids = [2u32, 3, 6, 7, 8];
    // Per branch: a pre-cut pose and its cut pose.
    let poses: Vec<(Joints, Joints)> = ids
        .iter()
        .map(|&id| {
            let a = &w.pose(id).approaches[0];
            (a.pre_cut(), a.cut)
        })
        .collect();
    let kinds = Cell::new([0u32; 4]);
    check_counting(
        file!(),
        512,
        (
            0..ids.len(),
            prop::array::uniform6(-0.3..0.3f64),
            any::<bool>(),
            any::<bool>(),
        ),
        |(i, d, slot, clear)| {
            let id = ids[i];
            let mut space = if clear {
                w.clear_space(id)
            } else {
                w.space(id)
            };
            if slot {
                space = space.with_contact(Contact::Slot);
            }
            // Through the slot, near the cut pose itself (the blades
            // against the branch).
            let (base, scale) = if slot {
                (poses[i].1, 0.1)
            } else {
                (poses[i].0, 1.0)
            };
            let q: Joints = std::array::from_fn(|j| base[j] + scale * d[j]);
            let (value, term) = space.certificate_term(&q, 0.05);
            prop_assert_eq!(value, space.certificate_value(&q, 0.05));
            let Some(term) = term else {
                prop_assert!(value >= 0.05 - 1e-12, "no term below the cap: {value}");
                return Ok(false);
            };
            let alone = space.term_slack(&q, &term);
            prop_assert!(
                (alone - value).abs() <= 1e-9,
                "{term:?}: alone {alone}, certificate {value}"
            );
            tally(&kinds, term_kind(term.term));
            Ok(true)
        },
    );
    let k = kinds.get();
    assert!(
        k[0] + k[1] >= 5 && k[2] >= 5 && k[3] >= 5,
        "link and box, blade and pair terms {k:?}: some kind hardly occurred"
    );
}

/// The pre-cut pose of each branch's first approach (its chosen pose), the
/// configurations the certificate tests sample near.
fn first_pre_cuts(w: &World, ids: &[u32]) -> Vec<Joints> {
    ids.iter()
        .map(|&id| w.pose(id).approaches[0].pre_cut())
        .collect()
}

/// `ArmSpace::valid_certificate`, which stops measuring once a slack is
/// negative, is the certificate itself where that is valid and `None`
/// exactly where it is not, for configurations near the pre-cut poses (and,
/// further out, beyond them) with and without the 60 mm clearance, at caps
/// from 1 cm to none: configurations invalid by an obstacle, invalid by a
/// self-collision pair only, and valid all occur.
#[test]
fn valid_certificates_are_the_certificates_of_valid_configurations() {
    let w = World::new();
    let ids = [2u32, 3, 6, 7, 8];
    let pre_cuts = first_pre_cuts(&w, &ids);
    let caps = [0.01, 0.05, 0.2, f64::INFINITY];
    // Valid; invalid by an obstacle; invalid by a pair only.
    let kinds = Cell::new([0u32; 3]);
    check_counting(
        file!(),
        512,
        (
            0..ids.len(),
            prop::array::uniform6(-1.0..1.0f64),
            0..caps.len(),
            any::<bool>(),
        ),
        |(i, d, c, clear)| {
            let space = if clear {
                w.clear_space(ids[i])
            } else {
                w.space(ids[i])
            };
            let q: Joints = std::array::from_fn(|j| pre_cuts[i][j] + d[j]);
            let full = space.certificate(&q, caps[c]);
            let valid = full.slack >= 0.0;
            prop_assert_eq!(space.valid_certificate(&q, caps[c]), valid.then_some(full));
            let kind = if valid {
                0
            } else if full.obstacles < 0.0 {
                1
            } else {
                2
            };
            tally(&kinds, kind);
            Ok(true)
        },
    );
    let k = kinds.get();
    assert!(
        k.iter().all(|&n| n >= 5),
        "valid, obstacle, pair {k:?}: some kind hardly occurred"
    );
}

/// The terms' gradients from their nearest points
/// (`ArmSpace::term_slack_gradient`, which the optimiser's linearisations
/// use) equal central differences of the term's slack, for configurations
/// near the pre-cut poses with and without the 60 mm clearance; link,
/// cutter-box and pair terms all get a closed form often, and where none
/// exists (`None`) the optimiser falls back to differences.
#[test]
fn term_gradients_match_central_differences() {
    let w = World::new();
    let ids = [2u32, 3, 6, 7, 8];
    let pre_cuts = first_pre_cuts(&w, &ids);
    // Terms with a closed form by `term_kind`; terms without one.
    let kinds = Cell::new([0u32; 5]);
    check_counting(
        file!(),
        512,
        (
            0..ids.len(),
            prop::array::uniform6(-0.3..0.3f64),
            any::<bool>(),
        ),
        |(i, d, clear)| {
            let id = ids[i];
            let space = if clear {
                w.clear_space(id)
            } else {
                w.space(id)
            };
            let q: Joints = std::array::from_fn(|j| pre_cuts[i][j] + d[j]);
            let (_, Some(term)) = space.certificate_term(&q, 0.05) else {
                return Ok(false);
            };
            let Some(grad) = space.term_slack_gradient(&q, &term) else {
                tally(&kinds, 4);
                return Ok(false);
            };
            let h = 1e-6;
            for j in 0..6 {
                let (mut up, mut down) = (q, q);
                up[j] += h;
                down[j] -= h;
                let cd =
                    (space.term_slack(&up, &term) - space.term_slack(&down, &term)) / (2.0 * h);
                prop_assert!(
                    (grad[j] - cd).abs() <= 1e-6 + 1e-4 * cd.abs(),
                    "{term:?} joint {j}: nearest points {}, differences {cd}",
                    grad[j]
                );
            }
            tally(&kinds, term_kind(term.term));
            Ok(true)
        },
    );
    let k = kinds.get();
    assert!(
        k[0] >= 5 && k[1] >= 5 && k[3] >= 5,
        "link, box, blade and pair terms, and terms without a closed form {k:?}: some kind hardly occurred"
    );
}
