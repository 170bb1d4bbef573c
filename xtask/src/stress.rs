//! `cargo xtask stress`: FPP against RRT* on generated stress scenarios
//! (`kinoplan_study::stress`): where does the greedy search dead-end?
//!
//! Scenario `i` is `stress::scenario(i)`; each planner runs once with seed 1
//! (`--seed` picks another)
//! at its default count budgets, without the wall-clock limit (a safety net
//! that would make the counts depend on the machine and its load), and
//! every path found goes through the validator. Each path found is then
//! shortcut and flown as a curve, as `planfw plan --simplify --thin 2
//! --curve` flies it (`kinoplan_study::fw::fly`), and the report says how
//! many curves keep within the turn rates and how many keep a corner.

use std::fmt::Write as _;

use anyhow::{Result, bail};
use kinoplan_fixedwing::validate;
use kinoplan_study::fw::{FwPlanner, run};

use crate::fixedwing::{CURVE_THIN_M, CurveRow};
use kinoplan_study::jobs::map_in_order;
use kinoplan_study::stats::median;
use kinoplan_study::stress::{Family, scenario};

struct Row {
    index: u64,
    family: Family,
    ok: [bool; 2],
    ms: [f64; 2],
    why: [String; 2],
    /// The curve through each planner's shortcut path.
    curve: [Option<CurveRow>; 2],
}

/// FPP settings the command line overrides.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    /// `fpp.resample_closed`.
    pub resample: Option<usize>,
    /// `fpp.refine_merge_from`.
    pub refine: Option<usize>,
    /// The planners' seed (default 1).
    pub seed: Option<u64>,
}

impl Overrides {
    /// The command-line flags that reproduce these overrides.
    fn flags(self) -> String {
        let mut f = String::new();
        if let Some(k) = self.resample {
            f += &format!(" --fpp-resample {k}");
        }
        if let Some(k) = self.refine {
            f += &format!(" --fpp-refine {k}");
        }
        if let Some(k) = self.seed {
            f += &format!(" --seed {k}");
        }
        f
    }
}

/// Run `n` stress scenarios from `first`; print the report, and fail when a
/// path does not pass the validator.
pub fn stress(n: u64, first: u64, jobs: Option<usize>, over: Overrides) -> Result<()> {
    let threads = crate::worker_threads(jobs)?;
    let t0 = std::time::Instant::now();
    let indices: Vec<u64> = (first..first + n).collect();
    let rows: Vec<Row> = map_in_order(&indices, threads, |&index| {
        let (family, mut f) = scenario(index);
        // Count budgets only: a run the wall-clock safety net ended could
        // end otherwise on another machine, under load or with other
        // `--jobs`, and the report's counts would move with it.
        f.fpp.time_limit_s = None;
        f.rrtstar.time_limit_s = None;
        if let Some(k) = over.resample {
            f.fpp.resample_closed = k;
        }
        if let Some(k) = over.refine {
            f.fpp.refine_merge_from = k;
        }
        let mut row = Row {
            index,
            family,
            ok: [false; 2],
            ms: [f64::NAN; 2],
            why: [String::new(), String::new()],
            curve: [None; 2],
        };
        for (k, planner) in [FwPlanner::Fpp, FwPlanner::RrtStar].into_iter().enumerate() {
            let t = std::time::Instant::now();
            // The planning's time alone (shortcutting follows in `run`).
            let mut shortcut_s = 0.0;
            match run(&f, planner, over.seed.unwrap_or(1), true) {
                Ok(out) => {
                    let report = validate(&f.scenario, &out.plan.path);
                    row.ok[k] = report.flyable();
                    let short = out.simplified.expect("shortcutting was requested");
                    shortcut_s = short.elapsed.as_secs_f64();
                    let srep = validate(&f.scenario, &short.path);
                    if let Some(v) = report.violations.first().or(srep.violations.first()) {
                        row.ok[k] = false;
                        row.why[k] = format!("NOT FLYABLE: {v}");
                    } else {
                        match CurveRow::of_shortcut(&f.scenario, short.path, srep) {
                            Ok(c) => row.curve[k] = Some(c),
                            Err(e) => {
                                row.ok[k] = false;
                                row.why[k] = format!("NOT FLYABLE: {e}");
                            }
                        }
                    }
                }
                Err(e) => row.why[k] = e.to_string(),
            }
            row.ms[k] = (t.elapsed().as_secs_f64() - shortcut_s) * 1e3;
        }
        row
    });
    let mut md = format!(
        "# FPP against RRT* on {n} stress scenarios\n\nCommand: `cargo xtask stress --scenarios {n} --first {first}{}`; seed {}, default count budgets, no wall-clock limit (the same counts on any machine); {:.1} s wall.\n\n\
         | family | scenarios | FPP | RRT* | RRT* only | FPP only | neither | FPP median ms | RRT* median ms |\n|---|---|---|---|---|---|---|---|---|\n",
        over.flags(),
        over.seed.unwrap_or(1),
        t0.elapsed().as_secs_f64()
    );
    let mut only_rrt = Vec::new();
    for fam in Family::ALL.iter().copied().map(Some).chain([None]) {
        let sel: Vec<&Row> = rows
            .iter()
            .filter(|r| fam.is_none_or(|f| r.family == f))
            .collect();
        let count = |f: &dyn Fn(&Row) -> bool| sel.iter().filter(|r| f(r)).count();
        let times = |k: usize| -> f64 {
            median(
                &sel.iter()
                    .filter(|r| r.ok[k])
                    .map(|r| r.ms[k])
                    .collect::<Vec<_>>(),
            )
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} |",
            fam.map_or("all", |f| f.name()),
            sel.len(),
            count(&|r| r.ok[0]),
            count(&|r| r.ok[1]),
            count(&|r| !r.ok[0] && r.ok[1]),
            count(&|r| r.ok[0] && !r.ok[1]),
            count(&|r| !r.ok[0] && !r.ok[1]),
            times(0),
            times(1),
        );
        if fam.is_none() {
            only_rrt = sel
                .iter()
                .filter(|r| !r.ok[0] && r.ok[1])
                .map(|r| (r.index, r.why[0].clone()))
                .collect();
        }
    }
    let _ = write!(
        md,
        "\nThe curve flown through each shortcut path (`planfw plan --simplify --thin {CURVE_THIN_M} --curve`): how many keep within the turn rates, how many keep a corner (a fillet that cannot clear).\n\n\
         | family | FPP curves | within the rates | keeping a corner | RRT* curves | within the rates | keeping a corner |\n|---|---|---|---|---|---|---|\n"
    );
    for fam in Family::ALL.iter().copied().map(Some).chain([None]) {
        let sel: Vec<&Row> = rows
            .iter()
            .filter(|r| fam.is_none_or(|f| r.family == f))
            .collect();
        let _ = write!(md, "| {} |", fam.map_or("all", |f| f.name()));
        for k in 0..2 {
            let curves: Vec<CurveRow> = sel.iter().filter_map(|r| r.curve[k]).collect();
            let _ = write!(
                md,
                " {} | {} | {} |",
                curves.len(),
                curves.iter().filter(|c| c.rates_ok).count(),
                curves.iter().filter(|c| c.kept_corners > 0).count()
            );
        }
        md.push('\n');
    }
    if !only_rrt.is_empty() {
        md += "\nScenarios RRT* solves and FPP does not (replay: `stress::scenario(i)`):\n\n";
        for (i, why) in only_rrt.iter().take(40) {
            let _ = writeln!(md, "- {i}: {why}");
        }
    }
    kinoplan_cli::out!("{md}")?;
    let bad: Vec<&Row> = rows
        .iter()
        .filter(|r| r.why.iter().any(|w| w.starts_with("NOT FLYABLE")))
        .collect();
    if !bad.is_empty() {
        bail!("{} path(s) failed the validator", bad.len());
    }
    Ok(())
}
