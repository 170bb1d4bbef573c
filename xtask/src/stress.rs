//! `cargo xtask stress`: FPP against RRT* on generated stress scenarios
//! (`kinoplan_study::stress`): where does the greedy search dead-end?
//!
//! Scenario `i` is `stress::scenario(i)`; each planner runs once with seed 1
//! (`--seed` picks another)
//! at its default count budgets, without the wall-clock limit (a safety net
//! that would make the counts depend on the machine and its load), and
//! every path found goes through the validator.

use std::fmt::Write as _;

use anyhow::{Result, bail};
use kinoplan_fixedwing::validate;
use kinoplan_study::fw::{FwPlanner, run};
use kinoplan_study::jobs::map_in_order;
use kinoplan_study::stats::median;
use kinoplan_study::stress::{Family, scenario};

struct Row {
    index: u64,
    family: Family,
    ok: [bool; 2],
    ms: [f64; 2],
    why: [String; 2],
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
        };
        for (k, planner) in [FwPlanner::Fpp, FwPlanner::RrtStar].into_iter().enumerate() {
            let t = std::time::Instant::now();
            match run(&f, planner, over.seed.unwrap_or(1), false) {
                Ok(out) => {
                    let report = validate(&f.scenario, &out.plan.path);
                    row.ok[k] = report.flyable();
                    if !report.flyable() {
                        row.why[k] = format!("NOT FLYABLE: {}", report.violations[0]);
                    }
                }
                Err(e) => row.why[k] = e.to_string(),
            }
            row.ms[k] = t.elapsed().as_secs_f64() * 1e3;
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
