//! The optimiser's two solvers on the shipped tree, through the study as
//! `planarm prune --method optimize` runs them: the SQP pushes the smoothed
//! RRT path out to the 60 mm clearance on most seeds of the branches where
//! COBYLA rarely can (3, 7, 9: COBYLA's result there mostly comes from the
//! RRT-Connect restoration), and where both optimise the smoothed path the
//! SQP's is as short.

mod common;

use common::World;
use kinoplan_plan::arm::optimize::Solver;
use kinoplan_study::prune::{
    Method, MethodOutcome, OptimizeStart, StudyOptions, prepare_branch, run_trials,
};

/// The optimiser's outcomes on branch `id`, seeds 1..=seeds, with `solver`.
fn outcomes(w: &mut World, id: u32, solver: Solver, seeds: usize) -> Vec<MethodOutcome> {
    w.scene.planner.optimize_solver = solver;
    // Count budgets only, so that the machine's load cannot change a result.
    w.scene.planner.time_limit = std::time::Duration::from_secs(1_000_000);
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    let prepared = prepare_branch(&w.scene, &w.robot, id, &options);
    let s = run_trials(
        &w.scene,
        &w.robot,
        &prepared,
        &[Method::Optimize],
        seeds,
        1,
        &options,
    );
    s.trials.into_iter().flatten().collect()
}

fn from_smoothed(o: &[MethodOutcome]) -> usize {
    o.iter()
        .filter(|m| m.success && m.optimize_start == Some(OptimizeStart::Smoothed))
        .count()
}

/// On branches 3, 7 and 9 the smoothed RRT path passes within 60 mm of
/// other branches; over seeds 1–6 COBYLA pushes it out in 2 of the 18 trials
/// (`planarm prune --branches 3,7,9 --method optimize` with `optimize_solver
/// = "cobyla"`, seed by seed), the SQP in 11. Every trial succeeds either
/// way (the RRT-Connect restoration), so the test asks for the start.
#[test]
fn sqp_reaches_the_clearance_from_the_smoothed_path_on_most_seeds() {
    let mut w = World::new();
    let mut smoothed = 0;
    for id in [3, 7, 9] {
        let sqp = outcomes(&mut w, id, Solver::Sqp, 6);
        assert!(sqp.iter().all(|m| m.success), "branch {id}: the SQP failed");
        smoothed += from_smoothed(&sqp);
    }
    assert!(smoothed >= 9, "from the smoothed path in {smoothed} of 18");
}

#[test]
fn sqp_is_as_short_as_cobyla_where_both_optimise_the_smoothed_path() {
    let mut w = World::new();
    for id in [2, 6] {
        let sqp = outcomes(&mut w, id, Solver::Sqp, 3);
        let cobyla = outcomes(&mut w, id, Solver::Cobyla, 3);
        for (s, c) in sqp.iter().zip(&cobyla) {
            assert!(s.success && c.success);
            assert_eq!(s.optimize_start, Some(OptimizeStart::Smoothed));
            assert_eq!(c.optimize_start, Some(OptimizeStart::Smoothed));
            assert!(
                s.path_length_mm <= c.path_length_mm * 1.005,
                "branch {id}: SQP {:.1} mm against COBYLA {:.1} mm",
                s.path_length_mm,
                c.path_length_mm
            );
        }
    }
}

/// The restoration (RRT-Connect in the 60 mm space, then shortcuts) ends in
/// a few long motions whose joint steps break the optimiser's
/// `max_joint_step`, so the optimiser starts infeasible and shortens it by
/// about a third (9.56 → 6.24 m over branches 8 and 11, seeds 1–4, with the
/// scene's greedy shortcutting; 9.34 → 6.60 m with random shortcuts). The
/// study hands it the same motions through more waypoints (`densify`), a
/// start that meets every constraint: by more than half (→ 4.49 m; 4.32 m).
#[test]
fn the_restoration_path_is_shortened_once_densified() {
    use kinoplan_plan::Termination;
    use kinoplan_plan::arm::optimize::optimize;
    use kinoplan_plan::arm::rrtconnect;
    use kinoplan_plan::arm::smooth::densify;
    use kinoplan_study::cut::Approach;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    let w = World::new();
    let cfg = &w.scene.planner;
    let settings = cfg.optimize();
    let term = Termination::none();
    let (mut as_is, mut dense, mut restored) = (0.0, 0.0, 0.0);
    for id in [8, 11] {
        let space = w.clear_space(id);
        let goals: Vec<_> = w
            .pose(id)
            .approaches
            .iter()
            .filter_map(Approach::clear_pre_cut)
            .collect();
        for seed in 1..=4 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let r = rrtconnect::solve(&space, &w.home, &goals, &cfg.rrt_connect(), &mut rng, &term)
                .expect("RRT-Connect at 60 mm");
            let path = cfg
                .shortcut
                .apply(&space, &r.path, &mut rng, &term)
                .unwrap();
            let length = space.tcp_length(&path);
            let optimised = |start: &[kinoplan_ur5::Joints]| {
                optimize(&space, start, &settings, &term)
                    .map_or(length, |o| space.tcp_length(&o.path).min(length))
            };
            let steps = path
                .windows(2)
                .any(|m| (0..6).any(|j| (m[1][j] - m[0][j]).abs() > settings.max_joint_step));
            assert!(
                steps,
                "branch {id} seed {seed}: no joint step over the bound"
            );
            restored += length;
            as_is += optimised(&path);
            dense += optimised(&densify(&path, settings.max_joint_step));
        }
    }
    eprintln!("restored {restored:.3} m, optimised as is {as_is:.3} m, densified {dense:.3} m");
    assert!(
        dense < 0.6 * restored && dense < 0.75 * as_is,
        "densified {dense:.3} m, as is {as_is:.3} m, restored {restored:.3} m"
    );
}

/// The SQP keeps a bundle of linearisations per sample, some taken at
/// other points; since the clearance is not convex, such a cut can claim
/// more violation at the iterate than it has, and the model's promise is
/// then negative there. The SQP used to stop on that as if converged (four
/// steps into branch 9's first trial from seed 200, 87 mm short of the
/// clearance, so the restoration's longer path was taken); it now drops the
/// cuts taken elsewhere and goes on. Over seeds 1–8 of branches 3, 9 and 11
/// the 24 paths total 17.8 m (19.3 m when it stopped; 16 against 14 of
/// them from the smoothed path).
#[test]
fn the_sqp_does_not_stop_on_cuts_that_disagree_with_its_iterate() {
    let mut w = World::new();
    let mut total = 0.0;
    let mut smoothed = 0;
    for id in [3, 9, 11] {
        let sqp = outcomes(&mut w, id, Solver::Sqp, 8);
        assert!(sqp.iter().all(|m| m.success), "branch {id}: the SQP failed");
        total += sqp.iter().map(|m| m.path_length_mm).sum::<f64>();
        smoothed += from_smoothed(&sqp);
    }
    assert!(
        total <= 18_500.0,
        "24 paths total {total:.0} mm, {smoothed} of them from the smoothed path"
    );
}
