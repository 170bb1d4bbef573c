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
use kinoplan_cli::text::{blockers, unreachable_reason};
use kinoplan_study::cut::{Feasibility, PoseMode};
use kinoplan_study::names::SceneNames;
use kinoplan_study::orchard::Orchard;
use kinoplan_study::paper::{Table4, table4};
use kinoplan_study::prune::{
    BranchStudy, Method, MethodOutcome, PreparedBranch, StudyOptions, prepare_branch, run_trials,
};
use kinoplan_study::stats::{mean, median, std_dev};
use kinoplan_ur5::Robot;
use rayon::prelude::*;

use crate::plots::histograms;
use crate::stats::{cell, csv_num};

/// One run: a branch, a seed, every method.
pub struct ArmRun {
    /// The study of that branch with that seed (one trial).
    pub study: BranchStudy,
    /// The seed.
    pub seed: u64,
}

/// Every branch's pose, chosen both ways: strictly the ideal pose, and by
/// the search (what the runs use).
pub struct Accessibility {
    /// Per branch, in scene order: the ideal-pose choice and the searched one.
    pub branches: Vec<(PreparedBranch, PreparedBranch)>,
}

/// Choose every branch's pose (in the current pool).
pub fn accessibility(scene: &Orchard, robot: &Robot, options: &StudyOptions) -> Accessibility {
    let ideal = StudyOptions {
        pose: PoseMode::Ideal,
        ..options.clone()
    };
    let branches = scene
        .branches
        .par_iter()
        .map(|b| {
            (
                prepare_branch(scene, robot, b.id, &ideal),
                prepare_branch(scene, robot, b.id, options),
            )
        })
        .collect();
    Accessibility { branches }
}

/// Run every branch of the scene with seeds 1..=runs, in the current pool
/// (an unreachable branch costs nothing more, whatever the seed).
pub fn study(
    scene: &Orchard,
    robot: &Robot,
    access: &Accessibility,
    options: &StudyOptions,
    runs: u64,
    progress: &ProgressBar,
) -> Vec<ArmRun> {
    let jobs: Vec<(&PreparedBranch, u64)> = access
        .branches
        .iter()
        .flat_map(|(_, searched)| (1..=runs).map(move |s| (searched, s)))
        .collect();
    jobs.par_iter()
        .map(|&(prepared, seed)| {
            let study = run_trials(scene, robot, prepared, &Method::ALL, 1, seed, options);
            progress.inc(1);
            ArmRun { study, seed }
        })
        .collect()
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
            blockers(&ideal.pose.requested.checks, &names)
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

/// CSV lines (no header) in the shared schema of `fixedwing::CSV_HEADER`.
pub fn csv(runs: &[ArmRun]) -> String {
    let mut out = String::new();
    for r in runs {
        for m in &r.study.trials[0] {
            let _ = writeln!(
                out,
                "arm,branch {},{},{},{},{},{},{},,,{},,,,,{}",
                r.study.branch,
                m.method.name(),
                r.seed,
                m.success,
                m.success,
                csv_num(m.compute_time_ms),
                csv_num(m.path_length_mm / 1000.0),
                csv_num(m.min_clearance_mm / 1000.0),
                csv_num(m.move_time_s),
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
    md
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
