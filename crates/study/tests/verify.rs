//! The dense re-check (`kinoplan_study::verify`) fails where it must: a
//! planned path passes, and the same path with a state pushed into an
//! obstacle, into the arm itself, or nearer the other branches than the
//! optimiser's clearance fails with that reason. Its capped queries (it asks
//! each distance only below what decides the state) are the uncapped
//! queries below their caps.

mod common;

use common::World;
use kinoplan_plan::arm::ArmSpace;
use kinoplan_study::prune::{Method, StudyOptions, prepare_branch, run_trials};
use kinoplan_study::verify::{
    CheckFailure, Checked, PlannedCut, States, check_cut, check_cut_with,
};
use kinoplan_ur5::Joints;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Branch 2's path of seed 1 by `method` (home → pre-cut → cut), its cut
/// pose and its pre-cut index.
fn planned(w: &World, method: Method) -> (kinoplan_study::cut::CutPose, Vec<Joints>, usize) {
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    let p = prepare_branch(&w.scene, &w.robot, 2, &options);
    let s = run_trials(&w.scene, &w.robot, &p, &[method], 1, 1, &options);
    let o = s.trials[0][0].clone();
    assert!(o.success);
    let pose = p.pose.chosen.unwrap().pose;
    (pose, o.path, o.pre_cut_index.unwrap())
}

/// A configuration within the limits drawn from `rng` until `pred` holds.
fn find(w: &World, rng: &mut ChaCha8Rng, pred: impl Fn(&Joints) -> bool) -> Joints {
    loop {
        let q: Joints =
            std::array::from_fn(|j| rng.random_range(w.robot.limits[j].0..w.robot.limits[j].1));
        if pred(&q) {
            return q;
        }
    }
}

#[test]
fn a_planned_path_passes_and_a_doctored_one_fails_for_its_reason() {
    let w = World::new();
    let (pose, path, pre) = planned(&w, Method::Rrt);
    let check = |p: &[Joints], pre: usize, clearance| {
        check_cut(&w.robot, &w.scene, 2, &pose, p, pre, clearance)
    };
    assert!(check(&path, pre, None).unwrap() > 100);
    let t = w.scene.obstacle_index(2);
    let space = ArmSpace::new(&w.robot, w.scene.obstacles(), t, 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // A waypoint inside an obstacle, put after home, where the motion there
    // keeps the arm clear of itself and the branch out of the jaws: the
    // first motion must fail on the obstacle.
    let home = path[0];
    let inside = find(&w, &mut rng, |q| {
        space.obstacle_clearance(q, f64::INFINITY) < -0.01
            && (0..=200).all(|k| {
                let s = kinoplan_plan::arm::lerp(&home, q, k as f64 / 200.0);
                w.robot.self_clearance(&s).distance > 0.0
                    && kinoplan_study::verify::axis_faces(&w.robot, &w.scene, 2, &s).is_none()
            })
    });
    let mut doctored = path.clone();
    doctored.insert(1, inside);
    match check(&doctored, pre + 1, None) {
        Err(CheckFailure::Collision {
            index: 0, distance, ..
        }) => assert!(distance < 0.0, "{distance}"),
        other => panic!("{other:?}"),
    }
    // A waypoint where two of the arm's parts penetrate each other, the
    // motion there clear of the obstacles and the branch out of the jaws:
    // the first motion must fail on the arm itself.
    let folded = find(&w, &mut rng, |q| {
        w.robot.self_clearance(q).distance < -0.01
            && (0..=200).all(|k| {
                let s = kinoplan_plan::arm::lerp(&home, q, k as f64 / 200.0);
                space.obstacle_clearance(&s, f64::INFINITY) > 0.0
                    && kinoplan_study::verify::axis_faces(&w.robot, &w.scene, 2, &s).is_none()
            })
    });
    let mut doctored = path.clone();
    doctored.insert(1, folded);
    match check(&doctored, pre + 1, None) {
        Err(CheckFailure::SelfCollision(0)) => {}
        other => panic!("{other:?}"),
    }
    // The RRT keeps 5 mm, not the optimiser's 60: asked for 60 mm, its
    // path fails, and the clearance reported is below it.
    match check(&path, pre, Some(0.06)) {
        Err(CheckFailure::Clearance { clearance, .. }) => assert!(clearance < 0.06),
        other => panic!("{other:?}"),
    }
}

/// The capped distances the re-check asks for are the uncapped ones below
/// the cap, the cap above (random configurations, the cut space of every
/// branch, caps 0, 5, 50, 60, 100 and 110 mm: the every-state re-check's,
/// and the proved one's 50 mm beyond them).
#[test]
fn capped_queries_are_the_uncapped_below_their_cap() {
    let w = World::new();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut below = 0;
    for b in &w.scene.branches {
        let space = ArmSpace::new(
            &w.robot,
            w.scene.obstacles(),
            w.scene.obstacle_index(b.id),
            0.0,
        );
        for _ in 0..60 {
            let q = find(&w, &mut rng, |_| true);
            let g = w.robot.geometry(&q);
            let all = space.obstacle_clearance(&q, f64::INFINITY);
            let others = space.clearance_to_others(&q, f64::INFINITY);
            let own = w.robot.self_clearance(&q).distance;
            for cap in [0.0, 0.005, 0.05, 0.06, 0.1, 0.11] {
                assert_eq!(space.obstacle_clearance_of(&g, cap), all.min(cap));
                assert_eq!(space.clearance_to_others_of(&g, cap), others.min(cap));
                assert_eq!(
                    w.robot.collision.self_clearance_below(&g, cap).distance,
                    own.min(cap)
                );
                below += usize::from(all < cap);
            }
        }
    }
    assert!(below > 50, "{below}");
}

/// The proved re-check (`States::Proved`: a state's distances measured only
/// where the last measured state no longer decides them) is the every-state
/// one: the same count of states and the same verdict, the same failure
/// where there is one. On every method's path of seeds 1 and 2 to branches
/// 2, 6 and 8, as planned, asked for 60 mm, with the insertion declared to
/// start at its last motion (so the branch meets the cutter "before the
/// insertion"), and with a waypoint moved at random (seeded: into obstacles
/// and into the arm itself). It measures fewer states than there are.
#[test]
fn the_proved_recheck_is_the_every_state_recheck() {
    let w = World::new();
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    let methods = [
        Method::Rrt,
        Method::Smooth,
        Method::Optimize,
        Method::RrtConnect,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut passed, mut kinds) = (0, std::collections::BTreeSet::new());
    let (mut measured, mut all) = (0, 0);
    for id in [2, 6, 8] {
        let p = prepare_branch(&w.scene, &w.robot, id, &options);
        let pose = p.pose.chosen.clone().unwrap().pose;
        let s = run_trials(&w.scene, &w.robot, &p, &methods, 1, 2, &options);
        for o in s.trials.iter().flatten().filter(|o| o.success) {
            let pre = o.pre_cut_index.unwrap();
            let cut = o.path.len() - 1;
            let mut cases = vec![
                (o.path.clone(), pre, None),
                (o.path.clone(), pre, Some(0.06)),
                (o.path.clone(), cut - 1, None),
            ];
            for _ in 0..3 {
                let mut doctored = o.path.clone();
                let k = rng.random_range(1..pre.max(2));
                for x in doctored[k].iter_mut() {
                    *x += rng.random_range(-0.4..0.4);
                }
                cases.push((doctored, pre, None));
            }
            for (path, pre, clearance) in cases {
                let cut = PlannedCut {
                    id,
                    pose: &pose,
                    path: &path,
                    pre_cut_index: pre,
                    clearance,
                };
                let check = |states| check_cut_with(&w.robot, &w.scene, &cut, states);
                let every = check(States::Every);
                let proved = check(States::Proved);
                let states = |r: &Result<Checked, CheckFailure>| r.clone().map(|c| c.states);
                assert_eq!(
                    states(&proved),
                    states(&every),
                    "branch {id} {:?}",
                    o.method
                );
                match (every, proved) {
                    (Ok(e), Ok(p)) => {
                        assert_eq!(e.measured, e.states);
                        measured += p.measured;
                        all += p.states;
                        passed += 1;
                    }
                    (Ok(_), Err(e)) => panic!("{e}"),
                    (Err(e), _) => {
                        kinds.insert(
                            format!("{e:?}")
                                .split([' ', '('])
                                .next()
                                .unwrap()
                                .to_string(),
                        );
                    }
                }
            }
        }
    }
    // Both verdicts, and failures of several kinds, were compared.
    assert!(passed >= 24, "{passed}");
    for kind in ["Collision", "Clearance", "SelfCollision"] {
        assert!(kinds.contains(kind), "{kinds:?}");
    }
    eprintln!("measured {measured} of {all}");
    assert!(4 * measured < all, "{measured} of {all}");
}

/// A stub: the shipped tree with the trunk's foot moved 246 mm aside (so
/// that branch 2's start no longer lies in the trunk) and the target 22 mm
/// beyond that start, so that at the cut the branch's end lies between the
/// jaws. Found by the perturbed-orchard tour test on another seed: the
/// planners cut it (the shears cut a stub as well) and every method's path,
/// and the tour's leg, pass the dense re-check, whose axis at the cut
/// crosses one open side of the slot and ends inside it.
#[test]
fn a_stub_whose_end_lies_in_the_jaws_is_cut_and_passes_the_recheck() {
    use kinoplan_study::orchard::Orchard;
    use kinoplan_study::tour::plan_tour;
    use kinoplan_study::verify::{Face, axis_faces};
    let w = World::new();
    let text = std::fs::read_to_string(kinoplan_testkit::config("orchard.toml"))
        .unwrap()
        .replace(
            "start_mm = [-352.0, 406.0, 500.0]",
            "start_mm = [-105.6, 406.0, 500.0]",
        )
        .replace("target_offset_mm = 50.0", "target_offset_mm = 22.0");
    let scene = Orchard::from_toml_str("stub.toml", &text).unwrap();
    // The target: 22 mm from the branch's start, which the trunk left.
    let b = scene.branch(2).unwrap();
    assert!(((b.target - b.cylinder.a).norm() - 0.022).abs() < 1e-12);
    let options = StudyOptions::defaults(&scene, &w.robot);
    let p = prepare_branch(&scene, &w.robot, 2, &options);
    let pose = p.pose.chosen.clone().expect("a cutting pose").pose;
    let s = run_trials(&scene, &w.robot, &p, &Method::ALL, 1, 1, &options);
    let mut cut = None;
    let cut_by: Vec<_> = s.trials.iter().flatten().filter(|o| o.success).collect();
    assert_eq!(
        cut_by.len(),
        Method::ALL.len(),
        "every method cuts the stub"
    );
    for o in cut_by {
        let clearance = (o.method == Method::Optimize).then_some(scene.planner.clearance);
        let pre = o.pre_cut_index.unwrap();
        let checked = check_cut(&w.robot, &scene, 2, &pose, &o.path, pre, clearance);
        assert!(checked.is_ok(), "{}: {checked:?}", o.method.name());
        cut = o.path.last().copied();
    }
    let faces = axis_faces(&w.robot, &scene, 2, &cut.expect("a cut"));
    assert!(
        matches!(
            faces,
            Some([Face::Inside, Face::Side] | [Face::Side, Face::Inside])
        ),
        "{faces:?}"
    );
    let tour = plan_tour(&scene, &w.robot, &[p], 1, &options, 1).unwrap();
    let (leg, c) = (&tour.legs[0], &tour.cuts[0]);
    let mut path = leg.path.clone();
    path.extend(c.insertion.iter().skip(1));
    let checked = check_cut(
        &w.robot,
        &scene,
        2,
        &c.pose.pose,
        &path,
        leg.path.len() - 1,
        None,
    );
    assert!(checked.is_ok(), "the tour's leg: {checked:?}");
}
