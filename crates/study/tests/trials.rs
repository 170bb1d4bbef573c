//! A prepared branch's trials share what they measure for their reports
//! (the clearance along each insertion): every trial's outcome is the one
//! the same trial gives on a fresh copy of the branch, whether the trials
//! run one by one, several in one call, or on two threads at once.

mod common;

use common::World;
use kinoplan_study::prune::{
    Method, MethodFailure, MethodOutcome, StudyOptions, prepare_branch, run_trials,
};

/// What a trial's outcome says but its times.
fn facts(o: &MethodOutcome) -> (Method, bool, Vec<[u64; 6]>, u64, u64, u64) {
    (
        o.method,
        o.success,
        o.path.iter().map(|q| q.map(f64::to_bits)).collect(),
        o.min_clearance_mm.to_bits(),
        o.clearance_to_others_mm.to_bits(),
        o.path_length_mm.to_bits(),
    )
}

#[test]
fn trials_sharing_a_branch_report_what_they_report_alone() {
    let w = World::new();
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    let methods = [Method::Rrt, Method::RrtConnect];
    // Branch 7's RRT arrives on some seeds with a wrist turned by 2π (its
    // insertion is then another configuration path, the arm in the same
    // places); on 8 and 9 the trials end at pre-cut poses of several
    // approaches, whose insertions' clearances differ.
    for id in [6, 7, 8, 9] {
        let prepared = prepare_branch(&w.scene, &w.robot, id, &options);
        let alone: Vec<_> = (1..=4)
            .map(|seed| {
                let fresh = prepared.clone();
                run_trials(&w.scene, &w.robot, &fresh, &methods, 1, seed, &options).trials
            })
            .collect();
        let want: Vec<_> = alone.iter().flatten().flatten().map(facts).collect();
        let one_by_one: Vec<_> = (1..=4)
            .flat_map(|seed| {
                run_trials(&w.scene, &w.robot, &prepared, &methods, 1, seed, &options).trials
            })
            .collect();
        let at_once = run_trials(&w.scene, &w.robot, &prepared, &methods, 4, 1, &options).trials;
        let threads: Vec<_> = std::thread::scope(|s| {
            let run = |seeds: [u64; 2]| {
                let (w, prepared, options) = (&w, &prepared, &options);
                s.spawn(move || {
                    seeds.map(|seed| {
                        run_trials(&w.scene, &w.robot, prepared, &methods, 1, seed, options).trials
                    })
                })
            };
            let (a, b) = (run([1, 3]), run([2, 4]));
            let ([t1, t3], [t2, t4]) = (a.join().unwrap(), b.join().unwrap());
            [t1, t2, t3, t4].into_iter().flatten().collect()
        });
        for (how, got) in [
            ("one by one", one_by_one),
            ("at once", at_once),
            ("on two threads", threads),
        ] {
            let got: Vec<_> = got.iter().flatten().map(facts).collect();
            assert_eq!(got, want, "branch {id}, {how}");
        }
        // The trials succeed (RRT-Connect in every one), at one insertion
        // on branch 6 (a single goal) and at more than one on the others,
        // so the shared measurements were looked up, and told apart.
        let outcomes: Vec<&MethodOutcome> = alone.iter().flatten().flatten().collect();
        assert!(
            outcomes
                .iter()
                .all(|o| o.success || o.method == Method::Rrt)
        );
        let mut insertions: Vec<Vec<[u64; 6]>> = outcomes
            .iter()
            .filter(|o| o.success)
            .map(|o| {
                o.path[o.pre_cut_index.unwrap()..]
                    .iter()
                    .map(|q| q.map(f64::to_bits))
                    .collect()
            })
            .collect();
        insertions.sort();
        insertions.dedup();
        let expected = if id == 6 { 1..=1 } else { 2..=usize::MAX };
        assert!(
            expected.contains(&insertions.len()),
            "branch {id}: {} insertions",
            insertions.len()
        );
    }
}

/// A robot whose fourth joint stops at −10° (the UR5e's at −360°): on
/// branch 2 the paper's RRT, which follows IK continuously from home, would
/// reach the pre-cut pose with that wrist turned by a whole turn, where the
/// insertion turned alike leaves the limit (that panicked the study once).
/// It now meets a pre-cut pose only within the limits its insertion allows
/// (`Approach::representative_limits`): no method ends where its insertion
/// cannot follow, every path found keeps the joint limits, and the
/// optimiser (from its restoration) and RRT-Connect still cut.
#[test]
fn a_turned_pre_cut_pose_whose_insertion_leaves_the_limits_is_no_goal() {
    let w = World::new();
    let text = std::fs::read_to_string(kinoplan_testkit::config("ur5e.toml")).unwrap();
    let stock = "lower_deg = [-360.0, -360.0, -360.0, -360.0, -360.0, -360.0]";
    assert!(text.contains(stock));
    let text = text.replace(
        stock,
        "lower_deg = [-360.0, -360.0, -360.0, -10.0, -360.0, -360.0]",
    );
    let robot = kinoplan_ur5::Robot::from_toml_str("limited.toml", &text).unwrap();
    let options = StudyOptions::defaults(&w.scene, &robot);
    let prepared = prepare_branch(&w.scene, &robot, 2, &options);
    let methods = [
        Method::Rrt,
        Method::Smooth,
        Method::Optimize,
        Method::RrtConnect,
    ];
    let study = run_trials(&w.scene, &robot, &prepared, &methods, 3, 1, &options);
    for trial in &study.trials {
        for o in trial {
            assert!(
                !matches!(o.failure, Some(MethodFailure::InsertionOutsideLimits(_))),
                "{:?}",
                o.method
            );
            assert!(
                o.path.iter().all(|q| robot.within_limits(q)),
                "{:?}",
                o.method
            );
            if matches!(o.method, Method::Optimize | Method::RrtConnect) {
                assert!(o.success, "{:?}: {:?}", o.method, o.failure);
            }
        }
    }
}
