//! The fixed-wing Monte Carlo study: the paper's Tables 1 and 2.
//!
//! For each scenario and planner, run `i` plans with seed `i` through
//! `kinoplan_study::fw::run`, the same entry point as `planfw plan`, so
//! `planfw plan --config FILE --planner P --seed i` replays it exactly. Every
//! path, raw and shortcut, goes through the validator. Each shortcut path is
//! then flown as `planfw plan --simplify --thin 2 --curve` flies it
//! (`kinoplan_study::fw::fly`: thinned within [`CURVE_THIN_M`], the corners
//! whose fillets would not clear moved, circular fillets), and the curve's
//! turn rates, radii, kept corners and certified clearance are reported.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use indicatif::ProgressBar;
use kinoplan_fixedwing::{PathReport, Scenario, Vec3, validate};
use kinoplan_study::fw::{FwPlanner, FwScenario, Rejected, fly, run};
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
    /// The curve flown through the shortcut path, when a path was found
    /// and every stage's path passed the validator.
    pub curve: Option<CurveRow>,
    /// Why not, when no path was found (or a stage's path was rejected).
    pub reason: String,
}

/// The thinning tolerance, m, of the curve each run flies (the README's
/// `planfw plan --simplify --thin 2 --curve`).
pub const CURVE_THIN_M: f64 = 2.0;

/// The flyable curve of one run's shortcut path
/// (`kinoplan_fixedwing::curve::Curve`'s figures).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveRow {
    /// Length, m.
    pub length_m: f64,
    /// Does every arc keep within the yaw and pitch rates (to 1e-9)?
    pub rates_ok: bool,
    /// Largest turn-rate ratio over the arcs (≤ 1 within the rates).
    pub max_turn_rate_ratio: f64,
    /// Smallest arc radius, m.
    pub min_radius_m: f64,
    /// Corners kept as polyline corners (a fillet would not clear).
    pub kept_corners: usize,
    /// Waypoints moved so that their fillets clear.
    pub moved_waypoints: usize,
    /// Certified minimum clearance over the curve, m.
    pub min_clearance_m: f64,
}

impl CurveRow {
    /// The curve `planfw plan --simplify --thin 2 --curve` flies through the
    /// flyable shortcut path `path` (its validator report `report`), by
    /// `kinoplan_study::fw::fly`; the Monte Carlo and stress studies both
    /// make their curves here.
    pub fn of_shortcut(
        s: &Scenario,
        path: Vec<Vec3>,
        report: PathReport,
    ) -> Result<Self, Rejected> {
        let f = fly(s, path, report, Some(CURVE_THIN_M), true)?
            .fitted
            .expect("the curve was requested");
        let c = &f.curve;
        Ok(Self {
            length_m: c.length,
            rates_ok: c.rates_ok(),
            max_turn_rate_ratio: c.max_turn_rate_ratio(),
            min_radius_m: c.min_radius,
            kept_corners: c.kept().count(),
            moved_waypoints: f.moved.len(),
            min_clearance_m: c.min_clearance,
        })
    }
}

/// The CSV header shared by both suites; a row leaves the other suite's
/// columns empty. `case` is the scenario (fixed wing) or `branch N` (arm);
/// `valid` is "flyable" or "collision-free"; the timing columns are
/// `plan_time_ms` and `shortcut_time_ms`; `configurations` (arm) is the
/// planning's work, deterministic (see the prune document's field).
/// The `curve_*` columns (fixed wing) are the curve flown through the shortcut
/// path ([`CurveRow`]).
pub const CSV_HEADER: &str = "suite,case,method,seed,success,valid,plan_time_ms,length_m,nodes,reruns,min_clearance_m,max_yaw_step_deg,max_pitch_step_deg,shortcut_length_m,shortcut_time_ms,move_time_s,configurations,curve_length_m,curve_rates_ok,curve_max_turn_rate_ratio,curve_min_radius_m,curve_kept_corners,curve_moved_waypoints,curve_min_clearance_m";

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
        curve: None,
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
            if row.flyable {
                match CurveRow::of_shortcut(s, short.path, srep) {
                    Ok(c) => row.curve = Some(c),
                    Err(e) => {
                        row.flyable = false;
                        row.reason = e.to_string();
                    }
                }
            }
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

/// Run every (scenario, planner, seed in `seeds`) on `threads` threads.
/// Rows come back sorted by scenario order, planner order, then seed.
pub fn study(
    scenarios: &[FwScenario],
    planners: &[FwPlanner],
    seeds: std::ops::RangeInclusive<u64>,
    threads: usize,
    progress: &ProgressBar,
) -> Vec<FwRow> {
    let mut jobs: Vec<(usize, FwPlanner, u64)> = Vec::new();
    for i in 0..scenarios.len() {
        for &p in planners {
            jobs.extend(seeds.clone().map(|seed| (i, p, seed)));
        }
    }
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
            "fixedwing,{},{},{},{},{},{},{},{},{},{},{},{},{},{},,,{}",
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
            r.curve.map_or(",,,,,,".to_string(), |c| format!(
                "{},{},{},{},{},{},{}",
                csv_num(c.length_m),
                c.rates_ok,
                csv_num(c.max_turn_rate_ratio),
                csv_num(c.min_radius_m),
                c.kept_corners,
                c.moved_waypoints,
                csv_num(c.min_clearance_m),
            )),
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
        md.push_str(&curve_table(rows, &s.name, planners));
    }
    md
}

/// The curves flown through a scenario's shortcut paths, per planner: how
/// many keep within the turn rates, their largest turn-rate ratio (median
/// and largest over the runs), smallest radius, kept corners, moved
/// waypoints, certified clearance and mean length.
fn curve_table(rows: &[FwRow], scenario: &str, planners: &[FwPlanner]) -> String {
    let mut md = format!(
        "The curve flown through each shortcut path (`planfw plan --simplify --thin {CURVE_THIN_M} --curve --seed i`):\n\n"
    );
    md.push_str("| planner | curves | within the rates | turn-rate ratio, median | turn-rate ratio, max | smallest radius (m) | corners kept | waypoints moved | min certified clearance (m) | mean length (m) |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    for &p in planners {
        let curves: Vec<&CurveRow> = rows
            .iter()
            .filter(|r| r.scenario == scenario && r.planner == p)
            .filter_map(|r| r.curve.as_ref())
            .collect();
        let ratios: Vec<f64> = curves.iter().map(|c| c.max_turn_rate_ratio).collect();
        let fold = |f: fn(&CurveRow) -> f64, init: f64, pick: fn(f64, f64) -> f64| {
            curves.iter().map(|c| f(c)).fold(init, pick)
        };
        let lengths: Vec<f64> = curves.iter().map(|c| c.length_m).collect();
        let _ = writeln!(
            md,
            "| {} + shortcut | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            p.name(),
            curves.len(),
            curves.iter().filter(|c| c.rates_ok).count(),
            cell(median(&ratios), 3),
            cell(
                fold(|c| c.max_turn_rate_ratio, f64::NEG_INFINITY, f64::max),
                3
            ),
            cell(fold(|c| c.min_radius_m, f64::INFINITY, f64::min), 2),
            curves.iter().map(|c| c.kept_corners).sum::<usize>(),
            curves.iter().map(|c| c.moved_waypoints).sum::<usize>(),
            cell(fold(|c| c.min_clearance_m, f64::INFINITY, f64::min), 3),
            cell(mean(&lengths), 1),
        );
    }
    md.push('\n');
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
