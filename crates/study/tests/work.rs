//! The planning's work (`MethodOutcome::configurations`) counts what each
//! method's planning evaluated, as its compute time does: smooth's is its
//! RRT's plus node elimination's, measured here by running node
//! elimination again on the RRT's path.

mod common;

use common::World;
use kinoplan_plan::Termination;
use kinoplan_plan::arm::configurations_evaluated;
use kinoplan_plan::arm::smooth::node_elimination;
use kinoplan_study::prune::{Method, StudyOptions, prepare_branch, run_trials};

#[test]
fn smooth_counts_its_rrt_and_its_node_elimination() {
    let w = World::new();
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    for id in [2, 6] {
        let prepared = prepare_branch(&w.scene, &w.robot, id, &options);
        let study = run_trials(
            &w.scene,
            &w.robot,
            &prepared,
            &[Method::Rrt, Method::Smooth],
            3,
            1,
            &options,
        );
        for (seed, trial) in study.trials.iter().enumerate() {
            let [rrt, smooth] = &trial[..] else {
                panic!("two methods")
            };
            assert!(rrt.success && smooth.success, "branch {id} seed {seed}");
            let to_pre_cut = &rrt.path[..=rrt.pre_cut_index.unwrap()];
            let space = w.space(id);
            let before = configurations_evaluated();
            let again = node_elimination(&space, to_pre_cut, &Termination::none()).unwrap();
            let elimination = configurations_evaluated() - before;
            assert_eq!(
                again,
                smooth.path[..=smooth.pre_cut_index.unwrap()],
                "branch {id} seed {seed}: the same smoothing"
            );
            assert!(rrt.configurations > 0 && elimination > 0);
            assert_eq!(
                smooth.configurations,
                rrt.configurations + elimination,
                "branch {id} seed {seed}"
            );
        }
    }
}
