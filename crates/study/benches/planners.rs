//! Planner benchmarks on the shipped scenarios and the shipped tree.
//!
//! Run: `cargo bench -p kinoplan-study --bench planners`. Each iteration plans
//! with the next seed of 1..=100 (the arm: 1..=50), so the figure is the mean
//! over seeds.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kinoplan_fixedwing::validate;
use kinoplan_plan::Termination;
use kinoplan_plan::fw::fpp;
use kinoplan_plan::fw::rrtstar;
use kinoplan_plan::fw::shortcut::{ShortcutSettings, shortcut};
use kinoplan_study::fw::{FwScenario, fly};
use kinoplan_testkit::config;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    for name in ["scenario1.toml", "scenario2.toml"] {
        let file = FwScenario::load(&config(name)).unwrap();
        let s = &file.scenario;
        let fpp_settings = file.fpp.settings(&s.vehicle);
        let mut g = c.benchmark_group(name.trim_end_matches(".toml"));
        for (label, set) in [
            ("fpp", fpp_settings.clone()),
            ("fpp_exact", fpp_settings.clone().paper_exact()),
        ] {
            let mut seed = 0u64;
            g.bench_function(label, |b| {
                b.iter(|| {
                    seed = seed % 100 + 1;
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    fpp::solve(black_box(s), &set, &mut rng, &Termination::none()).map(|r| r.cost)
                })
            });
        }
        // One RRT* attempt: grow the 1 000-node tree and extract the best path.
        let set = file.rrtstar.settings(&s.vehicle);
        let mut seed = 0u64;
        g.bench_function("rrtstar_attempt_1000_nodes", |b| {
            b.iter(|| {
                seed = seed % 100 + 1;
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let (tree, _) = rrtstar::grow(black_box(s), &set, &mut rng, &Termination::none());
                tree.best_path().map(|(_, c)| c)
            })
        });
        // Shortcutting an FPP path.
        let paths: Vec<_> = (1..=20)
            .map(|seed| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                fpp::solve(s, &fpp_settings, &mut rng, &Termination::none())
                    .unwrap()
                    .path
            })
            .collect();
        let mut k = 0usize;
        g.bench_function("shortcut_fpp_path", |b| {
            b.iter(|| {
                k = (k + 1) % paths.len();
                let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
                shortcut(
                    black_box(s),
                    &paths[k],
                    &ShortcutSettings::default(),
                    &mut rng,
                    &Termination::none(),
                )
                .len()
            })
        });
        // The flyable curve of a shortcut FPP path as `planfw plan
        // --simplify --thin 2 --curve` makes it (thinning, fitting the
        // grazing corners, the fillets with their certified clearances),
        // from the same 20 paths shortcut once.
        let short: Vec<_> = paths
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
                let q = shortcut(
                    s,
                    p,
                    &ShortcutSettings::default(),
                    &mut rng,
                    &Termination::none(),
                );
                let report = validate(s, &q);
                (q, report)
            })
            .collect();
        let mut k = 0usize;
        g.bench_function("curve_of_shortcut_fpp_path", |b| {
            b.iter(|| {
                k = (k + 1) % short.len();
                let (q, report) = &short[k];
                fly(black_box(s), q.clone(), report.clone(), Some(2.0), true)
                    .map(|f| f.fitted.map(|f| f.curve.length))
            })
        });
        g.finish();
    }
}

/// RRT* as its tree grows: one tree of 10 000 and one of 80 000 nodes in
/// scenario 1 (no goal bias, seed 1); per-sample cost = time / samples.
fn growth(c: &mut Criterion) {
    let file = FwScenario::load(&config("scenario1.toml")).unwrap();
    let s = &file.scenario;
    let mut g = c.benchmark_group("rrtstar_growth");
    g.sample_size(10);
    for n in [10_000usize, 80_000] {
        let set = rrtstar::RrtStarSettings {
            max_nodes: n,
            goal_bias: 0.0,
            max_reruns: 0,
            neighbor_radius: s.vehicle.step(),
            max_samples: 100 * n,
        };
        g.bench_function(format!("{n}_nodes"), |b| {
            b.iter(|| {
                let mut rng = ChaCha8Rng::seed_from_u64(1);
                rrtstar::grow(black_box(s), &set, &mut rng, &Termination::none()).1
            })
        });
    }
    g.finish();
}

/// FPP on the first 20 dense-field stress scenarios that it solves within
/// 20 000 nodes (60–250 spheres in a small field, `cargo xtask stress`'s
/// third family: the paper-like fields), seed 1, one scenario per
/// iteration in turn.
fn dense_fields(c: &mut Criterion) {
    use kinoplan_study::stress::{Family, scenario};
    let fields: Vec<_> = (0..)
        .map(scenario)
        .filter(|(f, _)| *f == Family::DenseField)
        .map(|(_, file)| {
            let mut set = file.fpp.settings(&file.scenario.vehicle);
            set.max_nodes = 20_000;
            (file.scenario, set)
        })
        .filter(|(s, set)| {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            fpp::solve(s, set, &mut rng, &Termination::none()).is_ok()
        })
        .take(20)
        .collect();
    let mut g = c.benchmark_group("dense_field");
    let mut k = 0usize;
    g.bench_function("fpp", |b| {
        b.iter(|| {
            k = (k + 1) % fields.len();
            let (s, set) = &fields[k];
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            fpp::solve(black_box(s), set, &mut rng, &Termination::none()).map(|r| r.cost)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_group!(growth_benches, growth);
criterion_group!(dense_benches, dense_fields);
criterion_main!(benches, growth_benches, dense_benches, arm_benches);

mod arm {
    use super::*;
    use kinoplan_study::orchard::Orchard;
    use kinoplan_study::prune::{Method, StudyOptions, prepare_branch, run_trials};
    use kinoplan_ur5::Robot;

    /// The pruning study, one trial per iteration, seeds cycling 1..=50, on
    /// the paper's branches 2 and 6 (their poses chosen once, outside the
    /// timing: the choice is deterministic).
    pub fn bench(c: &mut Criterion) {
        let scene = Orchard::load(&config("orchard.toml")).unwrap();
        let robot = Robot::load(&config("ur5e.toml")).unwrap();
        let options = StudyOptions::defaults(&scene, &robot);
        let mut g = c.benchmark_group("arm");
        g.sample_size(20);
        for (label, methods) in [
            ("rrt", vec![Method::Rrt]),
            ("rrt_smooth", vec![Method::Smooth]),
            ("optimize", vec![Method::Optimize]),
            ("rrtconnect_shortcut", vec![Method::RrtConnect]),
        ] {
            for id in [2u32, 6] {
                let prepared = prepare_branch(&scene, &robot, id, &options);
                let mut seed = 0u64;
                g.bench_function(format!("branch{id}_{label}"), |b| {
                    b.iter(|| {
                        seed = seed % 50 + 1;
                        run_trials(
                            black_box(&scene),
                            &robot,
                            &prepared,
                            &methods,
                            1,
                            seed,
                            &options,
                        )
                        .trials[0][0]
                            .success
                    })
                });
            }
        }
        g.finish();
    }

    /// The planning alone (what the documents report as `compute_time_ms`:
    /// the search, the simplifiers, the optimiser, every motion certified;
    /// not the reporting around it), one trial per iteration, seeds cycling
    /// 1..=50, on the paper's branches 2 and 6.
    pub fn planning(c: &mut Criterion) {
        let scene = Orchard::load(&config("orchard.toml")).unwrap();
        let robot = Robot::load(&config("ur5e.toml")).unwrap();
        let options = StudyOptions::defaults(&scene, &robot);
        let mut g = c.benchmark_group("arm_planning");
        // The reporting still runs around each measured trial (up to ~20× the
        // planning of the fast methods), so the measured time is kept short.
        g.sample_size(20)
            .warm_up_time(std::time::Duration::from_millis(500))
            .measurement_time(std::time::Duration::from_secs(1));
        for (label, method) in [
            ("rrt", Method::Rrt),
            ("rrt_smooth", Method::Smooth),
            ("optimize", Method::Optimize),
            ("rrtconnect_shortcut", Method::RrtConnect),
        ] {
            for id in [2u32, 6] {
                let prepared = prepare_branch(&scene, &robot, id, &options);
                let mut seed = 0u64;
                g.bench_function(format!("branch{id}_{label}"), |b| {
                    b.iter_custom(|iters| {
                        let mut planning = std::time::Duration::ZERO;
                        for _ in 0..iters {
                            seed = seed % 50 + 1;
                            let study = run_trials(
                                black_box(&scene),
                                &robot,
                                &prepared,
                                &[method],
                                1,
                                seed,
                                &options,
                            );
                            let outcome = &study.trials[0][0];
                            assert!(outcome.success, "branch {id} {label} seed {seed}");
                            planning +=
                                std::time::Duration::from_secs_f64(outcome.compute_time_ms / 1e3);
                        }
                        planning
                    })
                });
            }
        }
        g.finish();
    }
}

criterion_group!(arm_benches, arm::bench, arm::planning);
