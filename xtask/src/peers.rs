//! `cargo xtask peers`: kinoplan's fixed-wing planners beside OMPL's on the
//! same obstacles.
//!
//! Exports the scenario (spheres inflated by the safety radius) to JSON, runs
//! `bench/peers/ompl_fixedwing.py` (OMPL's RRTConnect and RRT* in the Owen
//! state space), runs FPP and RRT* here with the same seeds, and prints
//! first-solution time and length side by side. Skips with a message when the
//! `ompl` Python module is not importable. Not part of CI.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};
use kinoplan_fixedwing::{validate, yaw_pitch};
use kinoplan_geom::Shape;
use kinoplan_study::fw::{FwPlanner, FwScenario, run};
use kinoplan_study::stats::{mean, median};
use serde_json::{Value, json};

use crate::repo_root;
use crate::stats::cell;

struct Row {
    project: &'static str,
    planner: String,
    runs: u64,
    solved: usize,
    times_ms: Vec<f64>,
    lengths: Vec<f64>,
    /// OMPL only: per solved run, its Python validity callback's own time
    /// over the same calls, timed alone, ms; and the number of calls.
    callback_ms: Vec<f64>,
    calls: Vec<f64>,
}

pub fn peers(scenario: &Path, runs: u64, time_limit: f64) -> Result<()> {
    let file = FwScenario::load(scenario)?;
    let s = &file.scenario;
    // The Python with OMPL: KINOPLAN_PYTHON (e.g. a venv's), else python3.
    let python = std::env::var("KINOPLAN_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = Command::new(&python).args(["-c", "import ompl"]).output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => {
            kinoplan_cli::outln!(
                "peers: skipped: the Python module `ompl` is not importable (install it with `pip install ompl`)."
            )?;
            return Ok(());
        }
    }
    let r = s.vehicle.safety_radius;
    let mut spheres = Vec::new();
    for (i, sh) in s.obstacles().shapes().iter().enumerate() {
        match sh {
            Shape::Sphere(sp) => spheres.push(json!([
                sp.center.x,
                sp.center.y,
                sp.center.z,
                sp.radius + r
            ])),
            _ => bail!("obstacles[{i}]: the OMPL peer script handles spheres only"),
        }
    }
    let spec = json!({
        "name": s.name,
        "min": [s.workspace.min.x, s.workspace.min.y, s.workspace.min.z],
        "max": [s.workspace.max.x, s.workspace.max.y, s.workspace.max.z],
        "safety_radius": r,
        "spheres": spheres,
        "start": [s.start.x, s.start.y, s.start.z],
        "start_yaw": yaw_pitch(&s.start_heading).0,
        "goal": [s.goal.x, s.goal.y, s.goal.z],
        "turning_radius": s.vehicle.min_turn_radius,
        "max_pitch_rad": s.vehicle.max_climb.unwrap_or(std::f64::consts::FRAC_PI_4),
        "runs": runs,
        "time_limit": time_limit,
    });
    let dir = repo_root().join("target/peers");
    std::fs::create_dir_all(&dir)?;
    let spec_file = dir.join(format!("{}.json", s.name));
    std::fs::write(&spec_file, serde_json::to_string_pretty(&spec)?)?;
    let script = repo_root().join("bench/peers/ompl_fixedwing.py");
    eprintln!("peers: running OMPL ({runs} runs per planner, up to {time_limit} s each)...");
    let out = Command::new(&python)
        .arg(&script)
        .arg(&spec_file)
        .output()
        .with_context(|| format!("running {}", script.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or("");
    let v: Value = serde_json::from_str(line).with_context(|| {
        format!(
            "{} printed no result: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .next()
                .unwrap_or("")
        )
    })?;
    if let Some(e) = v.get("error") {
        bail!("{}: {e}", script.display());
    }
    let mut rows = Vec::new();
    for p in v["planners"]
        .as_array()
        .context("no planners in the OMPL output")?
    {
        let nums = |k: &str| -> Vec<f64> {
            p[k].as_array()
                .map(|a| a.iter().filter_map(Value::as_f64).collect())
                .unwrap_or_default()
        };
        rows.push(Row {
            project: "OMPL 2 (Python)",
            planner: format!("{} (Owen space)", p["planner"].as_str().unwrap_or("?")),
            runs,
            solved: p["solved"].as_u64().unwrap_or(0) as usize,
            times_ms: nums("times_s").iter().map(|t| t * 1e3).collect(),
            lengths: nums("lengths_m"),
            callback_ms: nums("callback_s").iter().map(|t| t * 1e3).collect(),
            calls: nums("calls"),
        });
    }
    for planner in [FwPlanner::Fpp, FwPlanner::RrtStar] {
        let mut row = Row {
            project: "kinoplan",
            planner: planner.name().to_string(),
            runs,
            solved: 0,
            times_ms: vec![],
            lengths: vec![],
            callback_ms: vec![],
            calls: vec![],
        };
        for seed in 1..=runs {
            if let Ok(o) = run(&file, planner, seed, false) {
                if !validate(s, &o.plan.path).flyable() {
                    bail!(
                        "{} seed {seed}: the validator rejects the path",
                        planner.name()
                    );
                }
                row.solved += 1;
                row.times_ms.push(o.plan.stats.elapsed.as_secs_f64() * 1e3);
                row.lengths.push(o.plan.cost);
            }
        }
        rows.push(row);
    }
    kinoplan_cli::outln!(
        "\nFirst-solution time and length on {} ({runs} runs per planner, seeds 1–{runs}):\n",
        s.name
    )?;
    kinoplan_cli::outln!(
        "| project | planner | solved | median time (ms) | mean time (ms) | validity calls (median) | callback share | median time without the callback (ms) | mean length (m) |"
    )?;
    kinoplan_cli::outln!("|---|---|---|---|---|---|---|---|---|")?;
    let kinoplan_fpp = rows
        .iter()
        .find(|r| r.project == "kinoplan" && r.planner == "fpp")
        .map(|r| median(&r.times_ms))
        .filter(|m| m.is_finite());
    for r in &rows {
        let (calls, share, native) =
            if r.callback_ms.len() == r.times_ms.len() && !r.callback_ms.is_empty() {
                let native: Vec<f64> = r
                    .times_ms
                    .iter()
                    .zip(&r.callback_ms)
                    .map(|(t, c)| (t - c).max(0.0))
                    .collect();
                let share = r.callback_ms.iter().sum::<f64>() / r.times_ms.iter().sum::<f64>();
                (
                    cell(median(&r.calls), 0),
                    format!("{:.0}%", 100.0 * share),
                    cell(median(&native), 2),
                )
            } else {
                ("—".into(), "—".into(), "—".into())
            };
        kinoplan_cli::outln!(
            "| {} | {} | {}/{} | {} | {} | {calls} | {share} | {native} | {} |",
            r.project,
            r.planner,
            r.solved,
            r.runs,
            cell(median(&r.times_ms), 2),
            cell(mean(&r.times_ms), 2),
            cell(mean(&r.lengths), 1)
        )?;
    }
    if let Some(fpp) = kinoplan_fpp {
        for r in rows
            .iter()
            .filter(|r| r.project != "kinoplan" && !r.callback_ms.is_empty())
        {
            let native: Vec<f64> = r
                .times_ms
                .iter()
                .zip(&r.callback_ms)
                .map(|(t, c)| (t - c).max(0.0))
                .collect();
            let (with, without) = (median(&r.times_ms), median(&native));
            if with.is_finite() && without.is_finite() {
                kinoplan_cli::outln!(
                    "\nkinoplan fpp against {}: {:.1}× faster than OMPL as called from Python, {:.1}× against OMPL without its callback's time (medians).",
                    r.planner,
                    with / fpp,
                    without / fpp
                )?;
            }
        }
    }
    kinoplan_cli::outln!(
        "\nOMPL checks validity at sampled states along its Dubins-airplane curves (Python callback); kinoplan's checks are exact.\n\
         The callback's time is its own Python work over the same calls, timed alone; the binding's call overhead per call stays in OMPL's time, so the time without the callback is an upper bound of native OMPL's.\n\
         OMPL's goal carries a heading (the start→goal bearing); kinoplan's destination does not."
    )?;
    Ok(())
}
