//! Fixed-wing runs: the scenario file with its planner tables, the planners
//! by name, and [`run`], the one entry point `planfw plan` and the Monte
//! Carlo study share (so that a study's run `i` is replayed by `planfw plan
//! --seed i`).

use std::path::Path;
use std::time::{Duration, Instant};

use kinoplan_config::{
    Checker, ConfigError, parse_table, read_text, split_array_tables, take_table,
};
use kinoplan_fixedwing::curve::CurveSettings;
use kinoplan_fixedwing::{PathReport, Scenario, Vec3, Vehicle, Violation, validate};
use kinoplan_plan::fw::fit::{FitSettings, Fitted, fit_fillets};
use kinoplan_plan::fw::fpp::{self, FppSettings, Merge};
use kinoplan_plan::fw::rrtstar::{self, RrtStarSettings};
use kinoplan_plan::fw::shortcut::{self, ShortcutSettings};
use kinoplan_plan::fw::space::FwSpace;
use kinoplan_plan::fw::thin::{ThinSettings, thin};
use kinoplan_plan::termination::MAX_TIME_LIMIT_S;
use kinoplan_plan::{PlanError, PlanResult, Termination};
use serde::Deserialize;

use crate::streams::{Stream, rng_for};

/// The `[fpp]` table: settings of the paper's planner (Algorithms 1–3).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FppConfig {
    /// q: candidate motion points drawn per node.
    pub motion_points: usize,
    /// Total nodes over all restarts (bounds the run time).
    pub max_nodes: usize,
    /// Restarts allowed when no node is open.
    pub max_restarts: usize,
    /// Optional wall-clock bound, s.
    pub time_limit_s: Option<f64>,
    /// Treat a new node within `merge_distance_m` and `merge_heading_deg` of an
    /// existing one as a duplicate (an improvement over the paper's exact
    /// duplicate test, which is used when this is `false`).
    pub node_merging: bool,
    /// Merge distance, m (default r_s / 2).
    pub merge_distance_m: Option<f64>,
    /// Merge heading difference, degrees (default θ_max / 2).
    pub merge_heading_deg: Option<f64>,
    /// From the first restart on, a node whose motion points are used up
    /// draws fresh ones up to this many times before it is closed, and every
    /// node also gets the six hardest turns as candidates (beyond the paper;
    /// `fpp-exact` never does; 0 turns both off).
    pub resample_closed: usize,
    /// From this restart on (0: never), restarts cycle the merge grid
    /// through finer resolutions (×0.7, ×0.49, ×1 of distance and heading),
    /// each finer attempt bounded by the nodes of all attempts before it
    /// (beyond the paper; `fpp-exact` never does).
    pub refine_merge_from: usize,
}

impl Default for FppConfig {
    fn default() -> Self {
        Self {
            motion_points: 16,
            max_nodes: 200_000,
            max_restarts: 50,
            time_limit_s: Some(10.0),
            node_merging: true,
            merge_distance_m: None,
            merge_heading_deg: None,
            resample_closed: 8,
            refine_merge_from: 10,
        }
    }
}

impl FppConfig {
    /// The planner's settings for vehicle `v`; merge defaults are r_s / 2 and
    /// θ_max / 2.
    pub fn settings(&self, v: &Vehicle) -> FppSettings {
        let merge = self.node_merging.then(|| Merge {
            distance: self.merge_distance_m.unwrap_or(v.step() / 2.0),
            heading: self
                .merge_heading_deg
                .map_or(v.theta_max() / 2.0, f64::to_radians),
        });
        FppSettings {
            motion_points: self.motion_points,
            max_nodes: self.max_nodes,
            max_restarts: self.max_restarts,
            merge: merge.filter(|m| m.distance > 0.0),
            resample: self.resample_closed,
            refine_merge_from: self.refine_merge_from,
        }
    }

    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.count(
            "fpp.motion_points",
            self.motion_points,
            1,
            MAX_MOTION_POINTS,
        )?;
        c.count("fpp.max_nodes", self.max_nodes, 1, MAX_NODES)?;
        c.count("fpp.max_restarts", self.max_restarts, 0, MAX_RESTARTS)?;
        c.count("fpp.resample_closed", self.resample_closed, 0, 1000)?;
        c.count(
            "fpp.refine_merge_from",
            self.refine_merge_from,
            0,
            MAX_RESTARTS,
        )?;
        check_time_limit(c, "fpp.time_limit_s", self.time_limit_s)?;
        if let Some(d) = self.merge_distance_m {
            c.non_negative("fpp.merge_distance_m", d)?;
        }
        if let Some(d) = self.merge_heading_deg {
            c.non_negative("fpp.merge_heading_deg", d)?;
        }
        Ok(())
    }
}

/// The `[rrtstar]` table: settings of the turn-constrained RRT* baseline.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RrtStarConfig {
    /// Tree nodes per attempt (the paper: 1000).
    pub max_nodes: usize,
    /// Probability of sampling the destination.
    pub goal_bias: f64,
    /// Re-runs with a fresh random stream when an attempt finds no path.
    pub max_reruns: usize,
    /// Neighbourhood radius for choose-parent and rewire, m (default r_s, as in
    /// the paper).
    pub neighbor_radius_m: Option<f64>,
    /// Samples drawn per attempt before giving up on filling the tree
    /// (default 20 × `max_nodes`).
    pub max_samples: Option<usize>,
    /// Wall-clock bound over all attempts, s (default 10 s, a safety net:
    /// the budgets are the node, sample and re-run counts).
    pub time_limit_s: Option<f64>,
}

impl Default for RrtStarConfig {
    fn default() -> Self {
        Self {
            max_nodes: 1000,
            goal_bias: 0.05,
            max_reruns: 100,
            neighbor_radius_m: None,
            max_samples: None,
            time_limit_s: Some(10.0),
        }
    }
}

impl RrtStarConfig {
    /// The planner's settings for vehicle `v` (neighbour radius default r_s).
    pub fn settings(&self, v: &Vehicle) -> RrtStarSettings {
        RrtStarSettings {
            max_nodes: self.max_nodes,
            goal_bias: self.goal_bias,
            max_reruns: self.max_reruns,
            neighbor_radius: self.neighbor_radius_m.unwrap_or(v.step()),
            max_samples: self
                .max_samples
                .unwrap_or(self.max_nodes.saturating_mul(20).min(MAX_SAMPLES)),
        }
    }

    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.count("rrtstar.max_nodes", self.max_nodes, 2, MAX_NODES)?;
        c.count("rrtstar.max_reruns", self.max_reruns, 0, MAX_RESTARTS)?;
        if let Some(n) = self.max_samples {
            c.count("rrtstar.max_samples", n, 1, MAX_SAMPLES)?;
        }
        let b = c.finite("rrtstar.goal_bias", self.goal_bias)?;
        if !(0.0..=1.0).contains(&b) {
            return Err(c.error("rrtstar.goal_bias", format!("must be in [0, 1], got {b}")));
        }
        if let Some(n) = self.neighbor_radius_m {
            c.positive("rrtstar.neighbor_radius_m", n)?;
        }
        check_time_limit(c, "rrtstar.time_limit_s", self.time_limit_s)?;
        Ok(())
    }
}

/// The most motion points per expansion (`fpp.motion_points`).
pub const MAX_MOTION_POINTS: usize = 1024;
/// The most tree nodes (`fpp.max_nodes`, `rrtstar.max_nodes`).
pub const MAX_NODES: usize = 10_000_000;
/// The most restarts or re-runs (`fpp.max_restarts`, `rrtstar.max_reruns`).
pub const MAX_RESTARTS: usize = 1_000_000;
/// The most samples per RRT* attempt (`rrtstar.max_samples`).
pub const MAX_SAMPLES: usize = 200_000_000;

fn check_time_limit(c: &Checker, key: &str, limit: Option<f64>) -> Result<(), ConfigError> {
    if let Some(t) = limit {
        let t = c.positive(key, t)?;
        if t > MAX_TIME_LIMIT_S {
            return Err(c.error(
                key,
                format!(
                    "must be at most {MAX_TIME_LIMIT_S} s, got {}",
                    kinoplan_config::show(t)
                ),
            ));
        }
    }
    Ok(())
}

/// A scenario file: the planning problem and the planners' settings.
#[derive(Debug, Clone)]
pub struct FwScenario {
    /// The problem.
    pub scenario: Scenario,
    /// The `[fpp]` table (defaults when absent).
    pub fpp: FppConfig,
    /// The `[rrtstar]` table (defaults when absent).
    pub rrtstar: RrtStarConfig,
}

impl FwScenario {
    /// Read and validate a scenario file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::from_toml_str(&path.display().to_string(), &read_text(path)?)
    }

    /// Parse and validate scenario TOML `text`; `file` names it in errors.
    pub fn from_toml_str(file: &str, text: &str) -> Result<Self, ConfigError> {
        // The [[obstacles]] tables are read one at a time (see
        // `kinoplan_config::split_array_tables`).
        let split = split_array_tables(text, "obstacles");
        let mut table = parse_table(file, split.as_ref().map_or(text, |s| &s.rest))?;
        let fpp: FppConfig = take_table(file, &mut table, "fpp")?.unwrap_or_default();
        let rrtstar: RrtStarConfig = take_table(file, &mut table, "rrtstar")?.unwrap_or_default();
        let scenario = match &split {
            Some(s) => Scenario::from_split(file, table, text, &s.tables)?,
            None => Scenario::from_table(file, table)?,
        };
        let c = Checker::new(file);
        fpp.check(&c)?;
        rrtstar.check(&c)?;
        Ok(Self {
            scenario,
            fpp,
            rrtstar,
        })
    }

    /// A problem with the default planner settings.
    pub fn with_defaults(scenario: Scenario) -> Self {
        Self {
            scenario,
            fpp: FppConfig::default(),
            rrtstar: RrtStarConfig::default(),
        }
    }
}

/// The fixed-wing planners by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FwPlanner {
    /// FPP with node merging.
    Fpp,
    /// FPP exactly as published (no merging).
    FppExact,
    /// Turn-constrained RRT*.
    RrtStar,
}

impl FwPlanner {
    /// Every planner.
    pub const ALL: [FwPlanner; 3] = [FwPlanner::Fpp, FwPlanner::FppExact, FwPlanner::RrtStar];

    /// The name used on command lines and in documents.
    pub fn name(self) -> &'static str {
        match self {
            FwPlanner::Fpp => "fpp",
            FwPlanner::FppExact => "fpp-exact",
            FwPlanner::RrtStar => "rrtstar",
        }
    }

    /// What the planner is, in a line (for `--help`).
    pub fn description(self) -> &'static str {
        match self {
            FwPlanner::Fpp => "the paper's planner with node merging (the default)",
            FwPlanner::FppExact => "the paper's planner exactly: no node merging",
            FwPlanner::RrtStar => "the paper's baseline: turn-constrained 3D RRT*",
        }
    }

    /// Parse a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The names of every planner, comma-separated.
    pub fn names() -> String {
        Self::ALL.map(FwPlanner::name).join(", ")
    }

    /// The wall-clock limit this planner takes from the file, s.
    fn time_limit_s(self, f: &FwScenario) -> Option<f64> {
        match self {
            FwPlanner::Fpp | FwPlanner::FppExact => f.fpp.time_limit_s,
            FwPlanner::RrtStar => f.rrtstar.time_limit_s,
        }
    }
}

/// A shortcut path and the time shortcutting took.
#[derive(Debug, Clone, PartialEq)]
pub struct Simplified {
    /// The shortcut waypoints, start to destination.
    pub path: Vec<Vec3>,
    /// Wall-clock time spent shortcutting.
    pub elapsed: Duration,
}

/// A planned and optionally shortcut path.
#[derive(Debug, Clone, PartialEq)]
pub struct FwOutcome {
    /// The planner's result.
    pub plan: PlanResult<Vec3>,
    /// The shortcut path, when requested.
    pub simplified: Option<Simplified>,
}

/// Plan `f`'s problem with `planner` and the file's settings, seeded with
/// `seed` (the planner draws from [`Stream::FwPlanner`], the shortcutter
/// from [`Stream::FwSimplifier`]); shortcut the result when `simplify` is
/// set. The planner's `time_limit_s` bounds planning, and separately
/// shortcutting.
pub fn run(
    f: &FwScenario,
    planner: FwPlanner,
    seed: u64,
    simplify: bool,
) -> Result<FwOutcome, PlanError> {
    let s = &f.scenario;
    let mut rng = rng_for(seed, Stream::FwPlanner);
    let limit = planner.time_limit_s(f);
    let term = Termination::from_secs(limit);
    let plan = match planner {
        FwPlanner::Fpp => fpp::solve(s, &f.fpp.settings(&s.vehicle), &mut rng, &term),
        FwPlanner::FppExact => fpp::solve(
            s,
            &f.fpp.settings(&s.vehicle).paper_exact(),
            &mut rng,
            &term,
        ),
        FwPlanner::RrtStar => rrtstar::solve(s, &f.rrtstar.settings(&s.vehicle), &mut rng, &term),
    }?;
    let simplified = simplify.then(|| {
        let t = Instant::now();
        let mut rng = rng_for(seed, Stream::FwSimplifier);
        let path = shortcut::shortcut(
            s,
            &plan.path,
            &ShortcutSettings::default(),
            &mut rng,
            &Termination::from_secs(limit),
        );
        Simplified {
            path,
            elapsed: t.elapsed(),
        }
    });
    Ok(FwOutcome { plan, simplified })
}

/// A stage of [`fly`] returned a path the validator rejects: a defect of
/// that stage (each keeps its input's flyability by construction), never of
/// the input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("internal error: {stage} produced a path the validator rejects: {violation}")]
pub struct Rejected {
    /// The stage: "thinning" or "fitting the fillets".
    pub stage: &'static str,
    /// The validator's first objection.
    pub violation: Violation,
}

/// What thinning made of a path in [`fly`].
#[derive(Debug, Clone, PartialEq)]
pub struct ThinnedFrom {
    /// The tolerance, m.
    pub tolerance: f64,
    /// Largest distance, m, from a removed waypoint to its replacing
    /// segment ([`kinoplan_plan::fw::thin::Thinned::max_deviation`]).
    pub max_deviation: f64,
    /// Waypoints before thinning.
    pub waypoints_before: usize,
    /// Length before thinning, m.
    pub length_before: f64,
}

/// What [`fly`] made of a flyable path.
#[derive(Debug, Clone, PartialEq)]
pub struct Flown {
    /// What thinning did, when a tolerance was given.
    pub thinned: Option<ThinnedFrom>,
    /// The curve and the polyline whose corners were moved for it (when
    /// the curve was asked for).
    pub fitted: Option<Fitted>,
    /// The final polyline: the input, thinned, then with the moved corners.
    pub path: Vec<Vec3>,
    /// The validator's report of `path`.
    pub report: PathReport,
}

/// The polyline and curve `planfw plan --thin TOL --curve` reports for the
/// flyable `path` (whose validator report is `report`): thinned within
/// `thin_tolerance` m when given ([`kinoplan_plan::fw::thin`]), then, when `curve` is
/// set, the corners whose fillets would not clear moved and the curve
/// through the result ([`fit_fillets`], default settings). Every changed
/// polyline goes through the validator again; the Monte Carlo study's
/// curves are made here too, so a run's curve is the one `planfw plan
/// --simplify --thin 2 --curve --seed i` gives.
pub fn fly(
    s: &Scenario,
    path: Vec<Vec3>,
    report: PathReport,
    thin_tolerance: Option<f64>,
    curve: bool,
) -> Result<Flown, Rejected> {
    let rejected = |stage, report: &PathReport| {
        report.violations.first().map(|v| Rejected {
            stage,
            violation: v.clone(),
        })
    };
    let (path, report, thinned) = match thin_tolerance {
        None => (path, report, None),
        Some(tolerance) => {
            let t = thin(&FwSpace::new(s), &path, &ThinSettings { tolerance });
            let again = validate(s, &t.path);
            if let Some(e) = rejected("thinning", &again) {
                return Err(e);
            }
            let from = ThinnedFrom {
                tolerance,
                waypoints_before: path.len(),
                length_before: report.length,
                max_deviation: t.max_deviation,
            };
            (t.path, again, Some(from))
        }
    };
    if !curve {
        return Ok(Flown {
            thinned,
            fitted: None,
            path,
            report,
        });
    }
    let settings = FitSettings {
        curve: CurveSettings::default(),
        ..Default::default()
    };
    let fitted = fit_fillets(s, &path, &settings);
    let report = if fitted.moved.is_empty() {
        report
    } else {
        let again = validate(s, &fitted.path);
        if let Some(e) = rejected("fitting the fillets", &again) {
            return Err(e);
        }
        again
    };
    Ok(Flown {
        thinned,
        path: fitted.path.clone(),
        fitted: Some(fitted),
        report,
    })
}

#[cfg(test)]
mod split_tests {
    use super::*;

    /// Reading `[[obstacles]]` table by table gives exactly what reading the
    /// file as one document gives, errors included.
    #[test]
    fn tables_read_one_at_a_time_equal_the_whole_document() {
        for name in ["scenario1.toml", "scenario2.toml"] {
            let text = std::fs::read_to_string(kinoplan_testkit::config(name)).unwrap();
            let split = FwScenario::from_toml_str(name, &text).unwrap();
            let mut table = parse_table(name, &text).unwrap();
            let _: Option<FppConfig> = take_table(name, &mut table, "fpp").unwrap();
            let _: Option<RrtStarConfig> = take_table(name, &mut table, "rrtstar").unwrap();
            let whole = Scenario::from_table(name, table).unwrap();
            assert_eq!(
                split.scenario.obstacles().shapes(),
                whole.obstacles().shapes()
            );
            assert_eq!(split.scenario.start_heading, whole.start_heading);
        }
        // A planner table after the obstacles, and an error in the third
        // obstacle: its key path and line are the whole file's.
        let text = std::fs::read_to_string(kinoplan_testkit::config("scenario1.toml")).unwrap();
        let moved = text.replacen("[rrtstar]", "[rrtstar_moved]", 1);
        let (head, tail) = moved.split_once("[rrtstar_moved]").unwrap();
        let (rrt, rest) = tail.split_once("\n\n").unwrap();
        let reordered = format!("{head}{rest}\n[rrtstar]{rrt}\n");
        let f = FwScenario::from_toml_str("r.toml", &reordered).unwrap();
        assert_eq!(f.rrtstar.max_nodes, 1000);
        let n = text.match_indices("\nradius = ").nth(2).unwrap().0 + 1;
        let line = text[..n].matches('\n').count() + 1;
        let bad = format!(
            "{}radius = -1.0{}",
            &text[..n],
            &text[n..]
                .split_once('\n')
                .map(|(_, r)| format!("\n{r}"))
                .unwrap()
        );
        let e = FwScenario::from_toml_str("b.toml", &bad).unwrap_err();
        assert_eq!(e.key, "obstacles[2].radius", "{e}");
        let broken = format!(
            "{}radius = = 1{}",
            &text[..n],
            &text[n..]
                .split_once('\n')
                .map(|(_, r)| format!("\n{r}"))
                .unwrap()
        );
        let e = FwScenario::from_toml_str("b.toml", &broken).unwrap_err();
        assert_eq!(e.key, format!("line {line}"), "{e}");
    }
}
