//! A thousand planned trials re-checked densely: every branch of the shipped
//! tree, every method, seeds 1–25, each successful path re-checked every
//! millimetre of arm motion by `verify::check_cut` (the branch never in the
//! jaws before the insertion, only through the mouth during it, nothing in
//! collision, and for the optimiser 60 mm from the other obstacles along the
//! whole way to the pre-cut pose).

mod common;

use common::World;
use kinoplan_study::prune::{Method, MethodOutcome, StudyOptions, prepare_branch, run_trials};
use kinoplan_study::verify::check_cut;

const SEEDS: u64 = 25;

/// One seed's outcomes for every branch, `(branch, outcomes)`.
fn plan(
    w: &World,
    prepared: &[kinoplan_study::prune::PreparedBranch],
    seed: u64,
) -> Vec<(u32, Vec<MethodOutcome>)> {
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    prepared
        .iter()
        .filter(|p| p.pose.chosen.is_some())
        .map(|p| {
            let s = run_trials(&w.scene, &w.robot, p, &Method::ALL, 1, seed, &options);
            (p.id, s.trials.into_iter().next().unwrap())
        })
        .collect()
}

#[test]
fn a_thousand_trials_enter_only_through_the_mouth() {
    let mut w = World::new();
    // Count budgets only: the outcome must not depend on the machine's load
    // (the wall-clock limit is a safety net; this test runs unoptimised).
    w.scene.planner.time_limit = std::time::Duration::from_secs(1_000_000);
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    let prepared: Vec<_> = w
        .scene
        .branches
        .iter()
        .map(|b| prepare_branch(&w.scene, &w.robot, b.id, &options))
        .collect();
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(4);
    let runs: Vec<(u64, u32, MethodOutcome)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads as u64)
            .map(|t| {
                let (w, prepared) = (&w, &prepared);
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for seed in (1..=SEEDS).filter(|s| s % threads as u64 == t) {
                        for (id, outcomes) in plan(w, prepared, seed) {
                            for o in outcomes {
                                out.push((seed, id, o));
                            }
                        }
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert!(runs.len() >= 1000, "{} trials", runs.len());
    let mut checked = 0;
    let mut states = 0;
    for (seed, id, o) in &runs {
        if !o.success {
            continue;
        }
        let eval = prepared
            .iter()
            .find(|p| p.id == *id)
            .and_then(|p| p.pose.chosen.as_ref())
            .unwrap();
        let clearance = (o.method == Method::Optimize).then_some(w.scene.planner.clearance);
        let pre = o.pre_cut_index.unwrap();
        match check_cut(&w.robot, &w.scene, *id, &eval.pose, &o.path, pre, clearance) {
            Ok(n) => states += n,
            Err(e) => panic!("branch {id} {} seed {seed}: {e}", o.method.name()),
        }
        checked += 1;
    }
    // The bars, over these seeds: rrtconnect reaches every branch
    // with a feasible pose every time, and the optimiser succeeds in at least
    // 95% of the trials where the RRT does.
    let count = |m: Method, f: &dyn Fn(&(u64, u32, MethodOutcome)) -> bool| {
        runs.iter().filter(|r| r.2.method == m && f(r)).count()
    };
    let reachable = prepared.iter().filter(|p| p.pose.chosen.is_some()).count();
    assert_eq!(
        count(Method::RrtConnect, &|r| r.2.success),
        reachable * SEEDS as usize,
        "rrtconnect reaches every reachable branch with every seed"
    );
    let rrt_ok: Vec<(u64, u32)> = runs
        .iter()
        .filter(|r| r.2.method == Method::Rrt && r.2.success)
        .map(|r| (r.0, r.1))
        .collect();
    let opt_too = rrt_ok
        .iter()
        .filter(|k| {
            runs.iter()
                .any(|r| r.2.method == Method::Optimize && (r.0, r.1) == **k && r.2.success)
        })
        .count();
    assert!(
        opt_too as f64 >= 0.95 * rrt_ok.len() as f64,
        "optimize in {opt_too} of the {} trials where rrt succeeds",
        rrt_ok.len()
    );
    eprintln!(
        "{} trials, {checked} paths re-checked densely ({states} states), optimize in {opt_too}/{} \
         of the RRT's successes",
        runs.len(),
        rrt_ok.len()
    );
}
