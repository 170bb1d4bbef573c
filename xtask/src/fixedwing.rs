//! The fixed-wing Monte Carlo study: the paper's Tables 1 and 2.
//!
//! For each scenario and planner, run `i` plans with seed `i` through
//! `kinoplan_study::fw::run`, the same entry point as `planfw plan`, so
//! `planfw plan --config FILE --planner P --seed i` replays it exactly. Every
//! path, raw and shortcut, goes through the validator.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use indicatif::ProgressBar;
use kinoplan_fixedwing::validate;
use kinoplan_study::fw::{FwPlanner, FwScenario, run};
use kinoplan_study::jobs::map_in_order;
use kinoplan_study::stats::{mean, median, variance};

use crate::plots::histograms;
use crate::stats::{cell, csv_num};

/// One run of the study.
#[derive(Debug, Clone)]
pub struct FwRow {
    /// Scenario name.
    pub scenario: String,
    /// Planner.
    pub planner: FwPlanner,
    /// Seed (= run index).
    pub seed: u64,
    /// Was a path found?
    pub success: bool,
    /// Did the validator accept both the raw and the shortcut path?
    pub flyable: bool,
    /// Planning time, ms.
    pub plan_time_ms: f64,
    /// Path length, m.
    pub length_m: f64,
    /// Nodes created.
    pub nodes: usize,
    /// Re-runs (RRT*) or restarts (FPP).
    pub reruns: usize,
    /// Exact minimum clearance, m.
    pub min_clearance_m: f64,
    /// Largest yaw change, degrees.
    pub max_yaw_step_deg: f64,
    /// Largest pitch change, degrees.
    pub max_pitch_step_deg: f64,
    /// Length after shortcutting, m.
    pub shortcut_length_m: f64,
    /// Shortcutting time, ms.
    pub shortcut_time_ms: f64,
    /// Why not, when no path was found.
    pub reason: String,
}

/// The CSV header shared by both suites; a row leaves the other suite's
/// columns empty. `case` is the scenario (fixed wing) or `branch N` (arm);
/// `valid` is "flyable" or "collision-free"; the timing columns are
/// `plan_time_ms` and `shortcut_time_ms`; `configurations` (arm) is the
/// planning's work, deterministic (see the prune document's field).
pub const CSV_HEADER: &str = "suite,case,method,seed,success,valid,plan_time_ms,length_m,nodes,reruns,min_clearance_m,max_yaw_step_deg,max_pitch_step_deg,shortcut_length_m,shortcut_time_ms,move_time_s,configurations";

fn one(file: &FwScenario, planner: FwPlanner, seed: u64) -> FwRow {
    let s = &file.scenario;
    let mut row = FwRow {
        scenario: s.name.clone(),
        planner,
        seed,
        success: false,
        flyable: false,
        plan_time_ms: f64::NAN,
        length_m: f64::NAN,
        nodes: 0,
        reruns: 0,
        min_clearance_m: f64::NAN,
        max_yaw_step_deg: f64::NAN,
        max_pitch_step_deg: f64::NAN,
        shortcut_length_m: f64::NAN,
        shortcut_time_ms: f64::NAN,
        reason: String::new(),
    };
    match run(file, planner, seed, true) {
        Ok(out) => {
            let r = out.plan;
            let rep = validate(s, &r.path);
            let short = out.simplified.expect("shortcutting was requested");
            let srep = validate(s, &short.path);
            row.success = true;
            row.flyable = rep.flyable() && srep.flyable();
            row.plan_time_ms = r.stats.elapsed.as_secs_f64() * 1e3;
            row.length_m = rep.length;
            row.nodes = r.stats.nodes;
            row.reruns = r.stats.restarts;
            row.min_clearance_m = rep.min_clearance();
            row.max_yaw_step_deg = rep.max_yaw_step().to_degrees();
            row.max_pitch_step_deg = rep.max_pitch_step().to_degrees();
            row.shortcut_length_m = srep.length;
            row.shortcut_time_ms = short.elapsed.as_secs_f64() * 1e3;
        }
        Err(e) => {
            if let kinoplan_plan::PlanError::NoPath { stats, .. } = &e {
                row.plan_time_ms = stats.elapsed.as_secs_f64() * 1e3;
                row.nodes = stats.nodes;
                row.reruns = stats.restarts;
            }
            row.reason = e.to_string();
        }
    }
    row
}

/// Run every (scenario, planner, seed 1..=runs) on `threads` threads.
/// Rows come back sorted by scenario order, planner order, then seed.
pub fn study(
    scenarios: &[FwScenario],
    planners: &[FwPlanner],
    runs: u64,
    threads: usize,
    progress: &ProgressBar,
) -> Vec<FwRow> {
    let jobs: Vec<(usize, FwPlanner, u64)> = (0..scenarios.len())
        .flat_map(|i| {
            planners
                .iter()
                .flat_map(move |&p| (1..=runs).map(move |seed| (i, p, seed)))
        })
        .collect();
    map_in_order(&jobs, threads, |&(i, p, seed)| {
        let row = one(&scenarios[i], p, seed);
        progress.inc(1);
        row
    })
}

/// The rows as CSV lines (no header).
pub fn csv(rows: &[FwRow]) -> String {
    let mut out = String::new();
    for r in rows {
        let _ = writeln!(
            out,
            "fixedwing,{},{},{},{},{},{},{},{},{},{},{},{},{},{},,",
            r.scenario,
            r.planner.name(),
            r.seed,
            r.success,
            r.flyable,
            csv_num(r.plan_time_ms),
            csv_num(r.length_m),
            r.nodes,
            r.reruns,
            csv_num(r.min_clearance_m),
            csv_num(r.max_yaw_step_deg),
            csv_num(r.max_pitch_step_deg),
            csv_num(r.shortcut_length_m),
            csv_num(r.shortcut_time_ms),
        );
    }
    out
}

/// The Markdown tables, one per scenario (the paper's Tables 1 and 2).
pub fn summary(rows: &[FwRow], scenarios: &[FwScenario], planners: &[FwPlanner]) -> String {
    let mut md = String::new();
    for s in scenarios.iter().map(|f| &f.scenario) {
        // Only the shipped reconstructions are the paper's tables.
        let label = match s.name.as_str() {
            "scenario1" => " (the paper's Table 1)",
            "scenario2" => " (the paper's Table 2)",
            _ => "",
        };
        let _ = writeln!(md, "### {}{label}\n", s.name);
        md.push_str("| planner | runs | success | mean time (ms) | median time (ms) | mean L (m) | var L (m²) | mean re-runs | min clearance (m) | max yaw step (°) | flyable |\n");
        md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for &p in planners {
            let sel: Vec<&FwRow> = rows
                .iter()
                .filter(|r| r.scenario == s.name && r.planner == p)
                .collect();
            let ok: Vec<&FwRow> = sel.iter().copied().filter(|r| r.success).collect();
            let n = sel.len();
            let success = if n == 0 {
                0.0
            } else {
                ok.len() as f64 / n as f64
            };
            let flyable = ok.iter().filter(|r| r.flyable).count();
            let reruns: Vec<f64> = ok.iter().map(|r| r.reruns as f64).collect();
            let min_clear = ok
                .iter()
                .map(|r| r.min_clearance_m)
                .fold(f64::INFINITY, f64::min);
            let max_yaw = ok
                .iter()
                .map(|r| r.max_yaw_step_deg)
                .fold(f64::NEG_INFINITY, f64::max);
            for shortcut in [false, true] {
                let times: Vec<f64> = ok
                    .iter()
                    .map(|r| r.plan_time_ms + if shortcut { r.shortcut_time_ms } else { 0.0 })
                    .collect();
                let lens: Vec<f64> = ok
                    .iter()
                    .map(|r| {
                        if shortcut {
                            r.shortcut_length_m
                        } else {
                            r.length_m
                        }
                    })
                    .collect();
                let name = if shortcut {
                    format!("{} + shortcut", p.name())
                } else {
                    p.name().to_string()
                };
                let _ = writeln!(
                    md,
                    "| {name} | {n} | {:.0}% | {} | {} | {} | {} | {} | {} | {} | {flyable}/{} |",
                    success * 100.0,
                    cell(mean(&times), 3),
                    cell(median(&times), 3),
                    cell(mean(&lens), 1),
                    cell(variance(&lens), 1),
                    cell(mean(&reruns), 2),
                    cell(min_clear, 3),
                    cell(max_yaw, 3),
                    ok.len(),
                );
            }
        }
        md.push('\n');
    }
    md
}

/// Length and time histograms per scenario.
pub fn plots(
    rows: &[FwRow],
    scenarios: &[FwScenario],
    planners: &[FwPlanner],
    out: &Path,
) -> Result<Vec<String>> {
    let mut files = Vec::new();
    for s in scenarios.iter().map(|f| &f.scenario) {
        let mut lengths = Vec::new();
        let mut times = Vec::new();
        for &p in planners {
            let ok: Vec<&FwRow> = rows
                .iter()
                .filter(|r| r.scenario == s.name && r.planner == p && r.success)
                .collect();
            lengths.push((
                p.name().to_string(),
                ok.iter().map(|r| r.length_m).collect::<Vec<_>>(),
            ));
            lengths.push((
                format!("{} + shortcut", p.name()),
                ok.iter().map(|r| r.shortcut_length_m).collect(),
            ));
            times.push((
                p.name().to_string(),
                ok.iter().map(|r| r.plan_time_ms).collect::<Vec<_>>(),
            ));
        }
        let f = format!("fw_{}_length.svg", s.name);
        histograms(
            &out.join(&f),
            &format!("{}: path length per run", s.name),
            "path length (m)",
            &lengths,
            30,
            false,
        )?;
        files.push(f);
        let f = format!("fw_{}_time.svg", s.name);
        histograms(
            &out.join(&f),
            &format!("{}: planning time per run", s.name),
            "planning time (ms)",
            &times,
            30,
            true,
        )?;
        files.push(f);
    }
    Ok(files)
}
