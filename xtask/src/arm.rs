//! The arm Monte Carlo study: the pruning paper's Table 4 over every branch,
//! and the accessibility of every branch in the ideal pose and with the
//! cutting-pose search.
//!
//! Run `i` of a branch is `study_branch(…, seed = i, trials = 1)`, the entry
//! point of `planarm prune` (here with the branch's pose chosen once, which
//! is deterministic), so `planarm prune --branches B --trials 1 --seed i`
//! replays it exactly.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use indicatif::ProgressBar;
use kinoplan_cli::text::{pose_blockers, unreachable_reason};
use kinoplan_study::cut::{Feasibility, PoseMode};
use kinoplan_study::jobs::map_in_order;
use kinoplan_study::names::SceneNames;
use kinoplan_study::orchard::Orchard;
use kinoplan_study::paper::{Table4, table4};
use kinoplan_study::prune::{
    BranchStudy, Method, MethodOutcome, PreparedBranch, StudyOptions, prepare_branch, run_trials,
};
use kinoplan_study::stats::{mean, median, std_dev};
use kinoplan_study::verify::{PlannedCut, States, check_cut_with};
use kinoplan_ur5::Robot;

use crate::plots::histograms;
use crate::stats::{cell, csv_num};

/// One run: a branch, a seed, every method.
pub struct ArmRun {
    /// The study of that branch with that seed (one trial).
    pub study: BranchStudy,
    /// The seed.
    pub seed: u64,
    /// Its successful paths re-checked densely by `verify::check_cut_with`
    /// ([`States::Proved`]).
    pub rechecked: usize,
    /// What the re-check found wrong (`method: failure`); empty when sound.
    pub recheck_failures: Vec<String>,
}

/// Re-check every successful path of `study` densely (the optimiser's with
/// its clearance): (paths checked, failures).
fn recheck(scene: &Orchard, robot: &Robot, study: &BranchStudy) -> (usize, Vec<String>) {
    let Some(eval) = &study.pose.chosen else {
        return (0, Vec::new());
    };
    let mut checked = 0;
    let mut failures = Vec::new();
    for o in study.trials.iter().flatten().filter(|o| o.success) {
        let clearance = (o.method == Method::Optimize).then_some(scene.planner.clearance);
        let pre = o.pre_cut_index.unwrap_or(0);
        let cut = PlannedCut {
            id: study.branch,
            pose: &eval.pose,
            path: &o.path,
            pre_cut_index: pre,
            clearance,
        };
        if let Err(e) = check_cut_with(robot, scene, &cut, States::Proved) {
            failures.push(format!("{}: {e}", o.method.name()));
        }
        checked += 1;
    }
    (checked, failures)
}

/// Every branch's pose, chosen both ways: strictly the ideal pose, and by
/// the search (what the runs use).
pub struct Accessibility {
    /// Per branch, in scene order: the ideal-pose choice and the searched one.
    pub branches: Vec<(PreparedBranch, PreparedBranch)>,
}

impl Accessibility {
    /// The angles of the pose asked for (the ideal one) of branch `id`.
    pub fn ideal_angles(&self, id: u32) -> kinoplan_study::cut::PoseAngles {
        self.branches
            .iter()
            .find(|(i, _)| i.id == id)
            .map(|(i, _)| i.pose.requested.pose.angles)
            .expect("a branch of the scene")
    }
}

/// Choose every branch's pose, on `threads` threads.
pub fn accessibility(
    scene: &Orchard,
    robot: &Robot,
    options: &StudyOptions,
    threads: usize,
) -> Accessibility {
    let ideal = StudyOptions {
        pose: PoseMode::Ideal,
        ..options.clone()
    };
    let branches = map_in_order(&scene.branches, threads, |b| {
        (
            prepare_branch(scene, robot, b.id, &ideal),
            prepare_branch(scene, robot, b.id, options),
        )
    });
    Accessibility { branches }
}

/// Run every branch of the scene with the seeds `seeds`, on `threads` threads
/// (an unreachable branch costs nothing more, whatever the seed).
pub fn study(
    scene: &Orchard,
    robot: &Robot,
    access: &Accessibility,
    options: &StudyOptions,
    seeds: std::ops::RangeInclusive<u64>,
    threads: usize,
    progress: &ProgressBar,
) -> Vec<ArmRun> {
    let jobs: Vec<(&PreparedBranch, u64)> = access
        .branches
        .iter()
        .flat_map(|(_, searched)| seeds.clone().map(move |s| (searched, s)))
        .collect();
    map_in_order(&jobs, threads, |&(prepared, seed)| {
        let study = run_trials(scene, robot, prepared, &Method::ALL, 1, seed, options);
        let (rechecked, recheck_failures) = recheck(scene, robot, &study);
        progress.inc(1);
        ArmRun {
            study,
            seed,
            rechecked,
            recheck_failures,
        }
    })
}

/// The accessibility table: per branch, the ideal pose (feasible, or what
/// blocks it) and the pose the search uses (its angles, what it serves).
pub fn accessibility_table(access: &Accessibility, scene: &Orchard, robot: &Robot) -> String {
    let names = SceneNames {
        robot,
        orchard: scene,
    };
    let mut md = String::from(
        "| branch | ideal pose | what blocks the ideal pose | searched pose: elevation, roll | serves | poses tried |\n|---|---|---|---|---|---|\n",
    );
    for (ideal, searched) in &access.branches {
        let ideal_ok = ideal.pose.feasibility.map_or("unreachable", |f| match f {
            Feasibility::AllMethods => "feasible",
            Feasibility::Reachable => "reachable (no 60 mm pre-cut)",
        });
        let blocked = if ideal.pose.chosen.is_none() {
            pose_blockers(&ideal.pose.requested, &names)
        } else {
            String::new()
        };
        let (pose, serves) = match (&searched.pose.chosen, searched.pose.feasibility) {
            (Some(c), Some(f)) => (
                format!(
                    "{:.1}°, {:.1}°",
                    c.pose.angles.elevation.to_degrees(),
                    c.pose.angles.roll.to_degrees()
                ),
                match f {
                    Feasibility::AllMethods => "all methods",
                    Feasibility::Reachable => "reachable (no 60 mm pre-cut)",
                },
            ),
            _ => ("—".to_string(), "unreachable"),
        };
        let _ = writeln!(
            md,
            "| {} | {ideal_ok} | {blocked} | {pose} | {serves} | {} |",
            ideal.id,
            searched.pose.candidates.len()
        );
    }
    md
}

/// The paper's Table 2 under our model: in the ideal pose of branches 2, 6
/// and 8, the distance from the whole cutter box (fixed by the pose, whatever
/// the arm does) to the neighbouring branch the paper's story is about.
pub fn table2_section(access: &Accessibility, scene: &Orchard, robot: &Robot) -> String {
    let mut md = String::from(
        "| branch | neighbour | cutter box to the neighbour in the ideal pose (mm) | ideal pose |\n|---|---|---|---|\n",
    );
    for (id, neighbour) in [(2u32, 3u32), (6, 7), (8, 7)] {
        let (Some(b), Some(n)) = (scene.branch(id), scene.obstacle_index(neighbour)) else {
            continue;
        };
        let pose = scene.cutting_pose_at(b, access.ideal_angles(id));
        let d = scene.obstacles().shapes()[n].obb_distance(&pose.cutter_box(robot));
        let verdict = access
            .branches
            .iter()
            .find(|(i, _)| i.id == id)
            .map_or("—", |(i, _)| {
                if i.pose.chosen.is_some() {
                    "feasible"
                } else {
                    "blocked"
                }
            });
        let _ = writeln!(md, "| {id} | {neighbour} | {:.1} | {verdict} |", d * 1000.0);
    }
    md
}

/// CSV lines (no header) in the shared schema of `fixedwing::CSV_HEADER`.
pub fn csv(runs: &[ArmRun]) -> String {
    let mut out = String::new();
    for r in runs {
        for m in &r.study.trials[0] {
            let _ = writeln!(
                out,
                "arm,branch {},{},{},{},{},{},{},,,{},,,,,{},{},,,,,,,",
                r.study.branch,
                m.method.name(),
                r.seed,
                m.success,
                m.success,
                csv_num(m.compute_time_ms),
                csv_num(m.path_length_mm / 1000.0),
                csv_num(m.min_clearance_mm / 1000.0),
                csv_num(m.move_time_s),
                m.configurations,
            );
        }
    }
    out
}

/// The paper's Table 4 per branch and method (path mm / compute s / move s).
fn paper(branch: u32, m: Method) -> String {
    match table4(branch, m) {
        Some(Table4::Found {
            length_mm,
            compute_s,
            move_s,
            ..
        }) => format!("{length_mm} / {compute_s} s / {move_s} s"),
        Some(Table4::NoPath) => "no path".into(),
        None => String::new(),
    }
}

/// The Markdown tables.
pub fn summary(runs: &[ArmRun], scene: &Orchard, robot: &Robot) -> String {
    let names = SceneNames {
        robot,
        orchard: scene,
    };
    let mut md = String::new();
    md.push_str("| branch | method | runs | success | mean path (mm) | median path (mm) | std (mm) | cv | mean compute (ms) | median compute (ms) | mean move (s) | min others (mm) | paper: path / compute / move |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let mut unreachable = Vec::new();
    for b in &scene.branches {
        let sel: Vec<&ArmRun> = runs.iter().filter(|r| r.study.branch == b.id).collect();
        if let Some(r) = sel.first()
            && !r.study.reachable
        {
            unreachable.push(format!(
                "- branch {}: {}",
                b.id,
                unreachable_reason(&r.study, &names).unwrap_or_default()
            ));
            let _ = writeln!(
                md,
                "| {} | — | {} | unreachable | | | | | | | | | {} |",
                b.id,
                sel.len(),
                paper(b.id, Method::Rrt)
            );
            continue;
        }
        for m in Method::ALL {
            let outs: Vec<_> = sel
                .iter()
                .filter_map(|r| r.study.trials[0].iter().find(|o| o.method == m))
                .collect();
            let ok: Vec<_> = outs.iter().filter(|o| o.success).collect();
            let len: Vec<f64> = ok.iter().map(|o| o.path_length_mm).collect();
            let t: Vec<f64> = ok.iter().map(|o| o.compute_time_ms).collect();
            let mv: Vec<f64> = ok.iter().map(|o| o.move_time_s).collect();
            let others = ok
                .iter()
                .map(|o| o.clearance_to_others_mm)
                .fold(f64::INFINITY, f64::min);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.0}% | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                b.id,
                m.name(),
                outs.len(),
                100.0 * ok.len() as f64 / outs.len().max(1) as f64,
                cell(mean(&len), 0),
                cell(median(&len), 0),
                cell(std_dev(&len), 1),
                cell(std_dev(&len) / mean(&len), 3),
                cell(mean(&t), 2),
                cell(median(&t), 2),
                cell(mean(&mv), 2),
                cell(others, 1),
                paper(b.id, m),
            );
        }
    }
    if !unreachable.is_empty() {
        md.push_str("\nUnreachable, and why (from our collision model):\n\n");
        md.push_str(&unreachable.join("\n"));
        md.push('\n');
    }
    let checked: usize = runs.iter().map(|r| r.rechecked).sum();
    let failures: Vec<String> = runs
        .iter()
        .flat_map(|r| {
            r.recheck_failures
                .iter()
                .map(move |f| format!("- branch {} seed {} {f}", r.study.branch, r.seed))
        })
        .collect();
    let _ = writeln!(
        md,
        "\nEvery successful path ({checked}) was re-checked densely by `verify::check_cut_with` (a state \
         every 1 mm of arm motion, each measured or decided by the last measured one, `States::Proved`: \
         nothing in collision, the branch never in the jaws before the insertion and only through the \
         mouth during it, the optimiser's 60 mm from the other obstacles up to the pre-cut pose): {} failures.",
        failures.len()
    );
    for f in &failures {
        let _ = writeln!(md, "{f}");
    }
    md
}

/// The planning's work: configurations evaluated per successful run
/// (median, and the largest), per branch and method, and each method's
/// planning time per configuration over all its successful runs. The
/// counts are the same in every run of the study, whatever the machine.
pub fn work_table(runs: &[ArmRun], scene: &Orchard) -> String {
    let mut md =
        String::from("| branch | rrt | smooth | optimize | rrtconnect |\n|---|---|---|---|---|\n");
    let ok = |id: u32, m: Method| -> Vec<&MethodOutcome> {
        runs.iter()
            .filter(|r| r.study.branch == id)
            .filter_map(|r| {
                r.study.trials[0]
                    .iter()
                    .find(|o| o.method == m && o.success)
            })
            .collect()
    };
    for b in &scene.branches {
        let cells: Vec<String> = Method::ALL
            .iter()
            .map(|&m| {
                let n: Vec<f64> = ok(b.id, m)
                    .iter()
                    .map(|o| o.configurations as f64)
                    .collect();
                if n.is_empty() {
                    "—".to_string()
                } else {
                    let max = n.iter().fold(0.0, |a: f64, &x| a.max(x));
                    format!("{:.0} (max {max:.0})", median(&n))
                }
            })
            .collect();
        if cells.iter().any(|c| c != "—") {
            let _ = writeln!(md, "| {} | {} |", b.id, cells.join(" | "));
        }
    }
    let per: Vec<String> = Method::ALL
        .iter()
        .map(|&m| {
            let all: Vec<&MethodOutcome> =
                scene.branches.iter().flat_map(|b| ok(b.id, m)).collect();
            let ms: f64 = all.iter().map(|o| o.compute_time_ms).sum();
            let n: u64 = all.iter().map(|o| o.configurations).sum();
            format!("{} {}", m.name(), cell(ms * 1e3 / n as f64, 2))
        })
        .collect();
    let _ = writeln!(
        md,
        "\nPlanning time per configuration over every successful run (µs; this machine, this sitting): {}.",
        per.join(", ")
    );
    md
}

/// How many re-checks failed.
pub fn recheck_failures(runs: &[ArmRun]) -> usize {
    runs.iter().map(|r| r.recheck_failures.len()).sum()
}

/// Path-length and planning-time histograms per reachable branch.
pub fn plots(runs: &[ArmRun], scene: &Orchard, out: &Path) -> Result<Vec<String>> {
    let mut files = Vec::new();
    for b in &scene.branches {
        let sel: Vec<&ArmRun> = runs
            .iter()
            .filter(|r| r.study.branch == b.id && r.study.reachable)
            .collect();
        if sel.is_empty() {
            continue;
        }
        // One series per method: `value` of every successful run.
        let series = |value: fn(&MethodOutcome) -> f64| -> Vec<(String, Vec<f64>)> {
            Method::ALL
                .iter()
                .map(|&m| {
                    let v = sel
                        .iter()
                        .filter_map(|r| {
                            r.study.trials[0]
                                .iter()
                                .find(|o| o.method == m && o.success)
                        })
                        .map(value)
                        .collect();
                    (m.name().to_string(), v)
                })
                .collect()
        };
        for (tag, title, axis, value, log) in [
            (
                "length",
                "TCP path length per run",
                "path length (mm)",
                (|o: &MethodOutcome| o.path_length_mm) as fn(&MethodOutcome) -> f64,
                false,
            ),
            (
                "time",
                "planning time per run",
                "planning time (ms)",
                |o: &MethodOutcome| o.compute_time_ms,
                true,
            ),
        ] {
            let f = format!("arm_branch{}_{tag}.svg", b.id);
            histograms(
                &out.join(&f),
                &format!("branch {}: {title}", b.id),
                axis,
                &series(value),
                30,
                log,
            )?;
            files.push(f);
        }
    }
    Ok(files)
}
