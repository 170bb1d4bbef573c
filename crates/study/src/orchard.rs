//! The orchard scene file (`configs/orchard.toml`): the tree, the target rule,
//! the cutting-pose rule, planner and trajectory settings.
//!
//! The file is in millimetres (the paper's tables are); everything here is
//! converted to metres once, when the file is read. Obstacle 0 of
//! [`Orchard::obstacles`] is the trunk, obstacle i (i ≥ 1) the i-th branch of
//! the file.

use std::f64::consts::PI;
use std::path::Path;
use std::time::Duration;

use kinoplan_config::{Checker, ConfigError, load_toml, parse_toml, show};
use kinoplan_geom::{Aabb, Cylinder, ObstacleSet, Shape, SignedDistance, Vec3};
use kinoplan_plan::Termination;
use kinoplan_plan::arm::optimize::{OptimizeSettings, Solver};
use kinoplan_plan::arm::rrt::{Orientation, RrtSettings};
use kinoplan_plan::arm::rrtconnect::RrtConnectSettings;
use kinoplan_plan::arm::smooth::Shortcutting;
use kinoplan_plan::termination::MAX_TIME_LIMIT_S;
use kinoplan_ur5::{Joints, Robot};
use serde::Deserialize;

use crate::cut::{CutPose, PoseAngles, Side};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    target_offset_mm: f64,
    trunk: TrunkTable,
    #[serde(default)]
    cutting_pose: PoseTable,
    #[serde(default)]
    pose_search: SearchTable,
    planner: PlannerTable,
    trajectory: TrajectoryTable,
    home: Option<String>,
    #[serde(default)]
    homes: std::collections::BTreeMap<String, [f64; 6]>,
    branches: Vec<BranchTable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrunkTable {
    start_mm: [f64; 3],
    end_mm: [f64; 3],
    diameter_mm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct PoseTable {
    elevation_deg: f64,
    side: String,
    roll_deg: f64,
    depth_mm: f64,
}

impl Default for PoseTable {
    fn default() -> Self {
        Self {
            elevation_deg: 0.0,
            side: "away".into(),
            roll_deg: 0.0,
            depth_mm: 25.0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct SearchTable {
    step_deg: f64,
    max_roll_deg: f64,
    tolerance_deg: f64,
}

impl Default for SearchTable {
    fn default() -> Self {
        Self {
            step_deg: 5.0,
            max_roll_deg: 10.0,
            tolerance_deg: 0.1,
        }
    }
}

/// How the cutting-pose search scans (`[pose_search]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// Grid step of the elevation and roll scan, rad.
    pub step: f64,
    /// Largest |roll| tried, rad.
    pub max_roll: f64,
    /// The bisection at a feasibility boundary stops within this, rad.
    pub tolerance: f64,
}

/// The most poses a scan may try per feasibility level
/// ([`SearchSettings::scan_poses`]); the shipped settings try at most 360.
pub const MAX_SCAN_POSES: f64 = 1e6;

/// The least bisection tolerance, degrees: f64 resolves angles of a few
/// radians to ~1e-14°, and far below this the bisection could only stop
/// on rounding.
pub const MIN_TOLERANCE_DEG: f64 = 1e-9;

impl SearchSettings {
    /// The rolls tried at each elevation, rad: 0, then ±k·step while
    /// k·step ≤ max_roll (to 1e-9 rad).
    pub fn rolls(&self) -> Vec<f64> {
        let mut rolls = vec![0.0];
        let mut k = 1;
        while k as f64 * self.step <= self.max_roll + 1e-9 {
            rolls.push(k as f64 * self.step);
            rolls.push(-(k as f64) * self.step);
            k += 1;
        }
        rolls
    }

    /// The elevation levels scanned each way: ⌊π / step⌋.
    pub fn levels(&self) -> usize {
        (PI / self.step).floor() as usize
    }

    /// How many poses a scan tries at most per feasibility level, before
    /// its bisections: levels × rolls × both signs, counted without
    /// building the lists (so that a step too small to scan is refused, not
    /// attempted).
    pub fn scan_poses(&self) -> f64 {
        let rolls = 1.0 + 2.0 * ((self.max_roll + 1e-9) / self.step).floor();
        self.levels() as f64 * rolls * 2.0
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrajectoryTable {
    dwell_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BranchTable {
    id: u32,
    diameter_mm: f64,
    start_mm: [f64; 3],
    end_mm: [f64; 3],
}

/// The `[planner]` table, in the file's units (mm).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlannerTable {
    step_mm: f64,
    goal_threshold_mm: f64,
    goal_bias: f64,
    max_iterations: usize,
    sample_margin_mm: f64,
    contact_margin_mm: f64,
    clearance_mm: f64,
    optimize_waypoints: usize,
    approach_mm: f64,
    optimize_max_evals: usize,
    connect_step_rad: f64,
    #[serde(default = "default_shortcut")]
    shortcut: String,
    #[serde(default = "default_shortcut_attempts")]
    shortcut_attempts: usize,
    trials: usize,
    #[serde(default = "default_time_limit_s")]
    time_limit_s: f64,
    #[serde(default = "default_max_retreat_mm")]
    max_retreat_mm: f64,
    #[serde(default = "default_optimize_connect_iterations")]
    optimize_connect_iterations: usize,
    #[serde(default = "default_rrt_orientation")]
    rrt_orientation: String,
    #[serde(default = "default_optimize_samples")]
    optimize_samples: usize,
    #[serde(default = "default_optimize_aim_mm")]
    optimize_aim_mm: f64,
    #[serde(default = "default_optimize_solver")]
    optimize_solver: String,
    #[serde(default = "default_optimize_tolerance_mm")]
    optimize_tolerance_mm: f64,
}

fn default_optimize_tolerance_mm() -> f64 {
    OptimizeSettings::default().tolerance * 1000.0
}

fn default_optimize_solver() -> String {
    OptimizeSettings::default().solver.name().into()
}

fn default_shortcut() -> String {
    Shortcutting::Greedy.name().into()
}

fn default_shortcut_attempts() -> usize {
    200
}

fn default_optimize_connect_iterations() -> usize {
    16_000
}

fn default_max_retreat_mm() -> f64 {
    300.0
}

fn default_rrt_orientation() -> String {
    Orientation::Interpolate.name().into()
}

fn default_optimize_samples() -> usize {
    OptimizeSettings::default().samples
}

fn default_optimize_aim_mm() -> f64 {
    OptimizeSettings::default().aim * 1000.0
}

/// The default of `[planner] time_limit_s`, s.
pub const DEFAULT_TIME_LIMIT_S: f64 = 10.0;

fn default_time_limit_s() -> f64 {
    DEFAULT_TIME_LIMIT_S
}

/// The planner settings of a scene, in SI units (converted once from the
/// file's millimetres). The methods give each planner its settings struct.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// ρ: the RRT's TCP step, m.
    pub step: f64,
    /// RRT: distance to the target at which a node tries to connect, m.
    pub goal_threshold: f64,
    /// Probability of sampling the target (the RRT).
    pub goal_bias: f64,
    /// Iteration budget per method and trial.
    pub max_iterations: usize,
    /// The RRT samples TCP positions in the box spanning home and target,
    /// grown by this, m.
    pub sample_margin: f64,
    /// Clearance every configuration and edge keeps from every obstacle, m.
    pub contact_margin: f64,
    /// The optimizer's minimum clearance from the obstacles other than the
    /// branch being cut, along the whole path to its pre-cut pose, m.
    pub clearance: f64,
    /// Interior waypoints the optimizer moves.
    pub optimize_waypoints: usize,
    /// The standard pre-cut pose: the cutting pose backed off this far along
    /// the approach (at least until the jaws clear the branch by the contact
    /// margin), m. The optimizer's pre-cut pose is farther back, where its
    /// clearance holds.
    pub approach: f64,
    /// How far back along the approach the optimizer's pre-cut pose is
    /// sought, m.
    pub max_retreat: f64,
    /// The optimiser's evaluation budget ([`OptimizeSettings::max_evals`]).
    pub optimize_max_evals: usize,
    /// The iteration budget of the optimiser's feasibility restoration
    /// (RRT-Connect in the space with the clearance, narrower than the
    /// others).
    pub optimize_connect_iterations: usize,
    /// Clearance samples per motion in the optimizer's constraints.
    pub optimize_samples: usize,
    /// The optimizer's constraints ask for this much above the clearance, m.
    pub optimize_aim: f64,
    /// The tool orientation of the paper's RRT along its tree.
    pub rrt_orientation: Orientation,
    /// The optimiser's solver.
    pub optimize_solver: Solver,
    /// The SQP's stopping tolerance ([`OptimizeSettings::tolerance`]), m.
    pub optimize_tolerance: f64,
    /// RRT-Connect's joint-space step, rad.
    pub connect_step: f64,
    /// How RRT-Connect's paths are shortened (the `rrtconnect` method, the
    /// optimiser's restoration, the tour's transits): `shortcut`, with
    /// `shortcut_attempts` for the random one.
    pub shortcut: Shortcutting,
    /// Default number of trials.
    pub trials: usize,
    /// Wall-clock limit of each method in each trial (cumulative along the
    /// paper's chain RRT → smoothing → optimisation).
    pub time_limit: Duration,
}

/// The most iterations, evaluations or attempts a `[planner]` budget may
/// give (`max_iterations`, `optimize_max_evals`,
/// `optimize_connect_iterations`, `shortcut_attempts`).
pub const MAX_ITERATIONS: usize = 10_000_000;

/// The most interior waypoints of the optimiser (`optimize_waypoints`): 601
/// variables, whose dense quadratic term the SQP factorises once per
/// program, uninterrupted, at a cost cubic in their number.
pub const MAX_OPTIMIZE_WAYPOINTS: usize = 100;

/// The most clearance samples per motion in the optimiser's constraints
/// (`optimize_samples`): with [`MAX_OPTIMIZE_WAYPOINTS`], ~10⁵ rows.
pub const MAX_OPTIMIZE_SAMPLES: usize = 1000;

/// The most trials per method (`trials`, and `planarm prune --trials`).
pub const MAX_TRIALS: usize = 1_000_000;

impl PlannerConfig {
    fn from_table(c: &Checker, p: &PlannerTable) -> Result<Self, ConfigError> {
        for (key, v) in [
            ("planner.step_mm", p.step_mm),
            ("planner.goal_threshold_mm", p.goal_threshold_mm),
            ("planner.clearance_mm", p.clearance_mm),
            ("planner.connect_step_rad", p.connect_step_rad),
        ] {
            c.positive(key, v)?;
        }
        for (key, v) in [
            ("planner.sample_margin_mm", p.sample_margin_mm),
            ("planner.contact_margin_mm", p.contact_margin_mm),
            ("planner.approach_mm", p.approach_mm),
        ] {
            c.non_negative(key, v)?;
        }
        if !(0.0..=1.0).contains(&c.finite("planner.goal_bias", p.goal_bias)?) {
            return Err(c.error(
                "planner.goal_bias",
                format!("must be in [0, 1], got {}", p.goal_bias),
            ));
        }
        for (key, v, min, max) in [
            (
                "planner.max_iterations",
                p.max_iterations,
                1,
                MAX_ITERATIONS,
            ),
            (
                "planner.optimize_waypoints",
                p.optimize_waypoints,
                1,
                MAX_OPTIMIZE_WAYPOINTS,
            ),
            (
                "planner.optimize_samples",
                p.optimize_samples,
                1,
                MAX_OPTIMIZE_SAMPLES,
            ),
            (
                "planner.optimize_max_evals",
                p.optimize_max_evals,
                1,
                MAX_ITERATIONS,
            ),
            (
                "planner.optimize_connect_iterations",
                p.optimize_connect_iterations,
                1,
                MAX_ITERATIONS,
            ),
            (
                "planner.shortcut_attempts",
                p.shortcut_attempts,
                0,
                MAX_ITERATIONS,
            ),
            ("planner.trials", p.trials, 1, MAX_TRIALS),
        ] {
            c.count(key, v, min, max)?;
        }
        let rrt_orientation = Orientation::from_name(&p.rrt_orientation).ok_or_else(|| {
            c.error(
                "planner.rrt_orientation",
                format!(
                    "must be \"interpolate\" or \"hold\", got {:?}",
                    p.rrt_orientation
                ),
            )
        })?;
        let shortcut =
            Shortcutting::from_name(&p.shortcut, p.shortcut_attempts).ok_or_else(|| {
                c.error(
                    "planner.shortcut",
                    format!("must be \"greedy\" or \"random\", got {:?}", p.shortcut),
                )
            })?;
        let optimize_solver = Solver::from_name(&p.optimize_solver).ok_or_else(|| {
            c.error(
                "planner.optimize_solver",
                format!("must be \"sqp\" or \"cobyla\", got {:?}", p.optimize_solver),
            )
        })?;
        let max_retreat = c.positive("planner.max_retreat_mm", p.max_retreat_mm)? / 1000.0;
        let optimize_aim = c.non_negative("planner.optimize_aim_mm", p.optimize_aim_mm)? / 1000.0;
        let optimize_tolerance =
            c.positive("planner.optimize_tolerance_mm", p.optimize_tolerance_mm)? / 1000.0;
        if p.clearance_mm < p.contact_margin_mm {
            return Err(c.error(
                "planner.clearance_mm",
                format!(
                    "must be at least planner.contact_margin_mm ({}), got {}",
                    p.contact_margin_mm, p.clearance_mm
                ),
            ));
        }
        let limit = c.positive("planner.time_limit_s", p.time_limit_s)?;
        if limit > MAX_TIME_LIMIT_S {
            return Err(c.error(
                "planner.time_limit_s",
                format!("must be at most {MAX_TIME_LIMIT_S} s, got {limit}"),
            ));
        }
        Ok(Self {
            step: p.step_mm / 1000.0,
            goal_threshold: p.goal_threshold_mm / 1000.0,
            goal_bias: p.goal_bias,
            max_iterations: p.max_iterations,
            sample_margin: p.sample_margin_mm / 1000.0,
            contact_margin: p.contact_margin_mm / 1000.0,
            clearance: p.clearance_mm / 1000.0,
            optimize_waypoints: p.optimize_waypoints,
            approach: p.approach_mm / 1000.0,
            max_retreat,
            optimize_max_evals: p.optimize_max_evals,
            optimize_connect_iterations: p.optimize_connect_iterations,
            optimize_samples: p.optimize_samples,
            optimize_aim,
            rrt_orientation,
            optimize_solver,
            optimize_tolerance,
            connect_step: p.connect_step_rad,
            shortcut,
            trials: p.trials,
            time_limit: Duration::from_secs_f64(limit),
        })
    }

    /// The paper's RRT from a home TCP position `home_tcp` to `target`: TCP
    /// positions sampled in the box spanning both, grown by the sample margin.
    pub fn rrt(&self, home_tcp: &Vec3, target: &Vec3) -> RrtSettings {
        RrtSettings {
            step: self.step,
            goal_threshold: self.goal_threshold,
            goal_bias: self.goal_bias,
            max_iterations: self.max_iterations,
            sample_box: Aabb::new(home_tcp.inf(target), home_tcp.sup(target))
                .expanded(self.sample_margin),
            orientation: self.rrt_orientation,
        }
    }

    /// RRT-Connect's settings (the iteration budget is shared by its two
    /// attempts, see the study).
    pub fn rrt_connect(&self) -> RrtConnectSettings {
        RrtConnectSettings {
            step: self.connect_step,
            max_iterations: self.max_iterations,
            ..RrtConnectSettings::default()
        }
    }

    /// The optimiser's settings (its clearance is the space's).
    pub fn optimize(&self) -> OptimizeSettings {
        OptimizeSettings {
            waypoints: self.optimize_waypoints,
            samples: self.optimize_samples,
            aim: self.optimize_aim,
            solver: self.optimize_solver,
            max_evals: self.optimize_max_evals,
            tolerance: self.optimize_tolerance,
            ..OptimizeSettings::default()
        }
    }

    /// A termination condition starting now with this scene's time limit.
    pub fn termination(&self) -> Termination {
        Termination::after(self.time_limit)
    }
}

/// One branch of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// Its number (the paper's Table 2).
    pub id: u32,
    /// Its cylinder, m.
    pub cylinder: Cylinder,
    /// The cut point on its axis, m.
    pub target: Vec3,
}

/// A validated orchard scene.
#[derive(Debug, Clone)]
pub struct Orchard {
    /// Scene name.
    pub name: String,
    /// The trunk, m.
    pub trunk: Cylinder,
    /// The branches, in file order.
    pub branches: Vec<Branch>,
    /// Target offset from the trunk surface along the branch axis, m.
    pub target_offset: f64,
    /// The cutting pose asked for (the ideal one by default).
    pub pose: PoseAngles,
    /// Depth of the cut point behind the jaws' mouth, m.
    pub cut_depth: f64,
    /// How the cutting-pose search scans.
    pub search: SearchSettings,
    /// Planner settings.
    pub planner: PlannerConfig,
    /// Dwell at the target, s.
    pub dwell: f64,
    /// Named home configurations, rad (`[homes]`, in degrees in the file).
    pub homes: Vec<(String, Joints)>,
    /// The home used unless another is named: a key of `homes`, or `None`
    /// for the robot file's own home.
    pub home: Option<String>,
    obstacles: ObstacleSet,
}

fn mm(v: Vec3) -> Vec3 {
    v / 1000.0
}

impl Orchard {
    /// Read and validate a scene file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        Self::build(&file, load_toml(path)?)
    }

    /// Parse and validate scene TOML `text`; `file` names it in errors.
    pub fn from_toml_str(file: &str, text: &str) -> Result<Self, ConfigError> {
        Self::build(file, parse_toml(file, text)?)
    }

    fn build(file: &str, raw: File) -> Result<Self, ConfigError> {
        let c = Checker::new(file);
        let cylinder =
            |key: &str, s: [f64; 3], e: [f64; 3], dia: f64| -> Result<Cylinder, ConfigError> {
                let a = mm(Vec3::from(c.finite_array(&format!("{key}.start_mm"), s)?));
                let b = mm(Vec3::from(c.finite_array(&format!("{key}.end_mm"), e)?));
                let d = c.positive(&format!("{key}.diameter_mm"), dia)?;
                if (b - a).norm() < 1e-6 {
                    return Err(c.error(
                        format!("{key}.end_mm"),
                        "must be at least 0.001 mm from start_mm (zero-length axis)",
                    ));
                }
                Ok(Cylinder {
                    a,
                    b,
                    radius: d / 2000.0,
                })
            };
        let trunk = cylinder(
            "trunk",
            raw.trunk.start_mm,
            raw.trunk.end_mm,
            raw.trunk.diameter_mm,
        )?;
        let target_offset = c.positive("target_offset_mm", raw.target_offset_mm)? / 1000.0;
        if raw.branches.is_empty() {
            return Err(c.error("branches", "the scene needs at least one branch"));
        }
        let mut branches: Vec<Branch> = Vec::with_capacity(raw.branches.len());
        for (i, b) in raw.branches.iter().enumerate() {
            let key = format!("branches[{i}]");
            if b.id == 0 || branches.iter().any(|x| x.id == b.id) {
                return Err(c.error(
                    format!("{key}.id"),
                    format!("{} is zero or already used", b.id),
                ));
            }
            let cyl = cylinder(&key, b.start_mm, b.end_mm, b.diameter_mm)?;
            let target = target_on(&trunk, &cyl, target_offset).ok_or_else(|| {
                c.error(
                    format!("{key}.end_mm"),
                    "the branch is shorter than the target offset beyond the trunk",
                )
            })?;
            let h = cyl.b - cyl.a;
            if h.x.hypot(h.y) < 1e-9 {
                return Err(c.error(
                    format!("{key}.end_mm"),
                    "the branch is vertical: the cutting pose needs a horizontal direction",
                ));
            }
            branches.push(Branch {
                id: b.id,
                cylinder: cyl,
                target,
            });
        }
        let cp = &raw.cutting_pose;
        let elevation = c.finite("cutting_pose.elevation_deg", cp.elevation_deg)?;
        let roll = c.finite("cutting_pose.roll_deg", cp.roll_deg)?;
        for (key, v) in [
            ("cutting_pose.elevation_deg", elevation),
            ("cutting_pose.roll_deg", roll),
        ] {
            if v.abs() > 180.0 {
                return Err(c.error(key, format!("must be in [-180, 180], got {v}")));
            }
        }
        let side = Side::from_name(&cp.side).ok_or_else(|| {
            c.error(
                "cutting_pose.side",
                format!("must be \"away\" or \"towards\", got {:?}", cp.side),
            )
        })?;
        let cut_depth = c.positive("cutting_pose.depth_mm", cp.depth_mm)? / 1000.0;
        let ps = &raw.pose_search;
        let search = SearchSettings {
            step: c
                .positive("pose_search.step_deg", ps.step_deg)?
                .to_radians(),
            max_roll: c
                .non_negative("pose_search.max_roll_deg", ps.max_roll_deg)?
                .to_radians(),
            tolerance: c
                .positive("pose_search.tolerance_deg", ps.tolerance_deg)?
                .to_radians(),
        };
        if ps.step_deg > 90.0 || ps.max_roll_deg > 90.0 {
            return Err(c.error(
                "pose_search",
                "step_deg and max_roll_deg must be at most 90",
            ));
        }
        let poses = search.scan_poses();
        if poses > MAX_SCAN_POSES {
            return Err(c.error(
                "pose_search.step_deg",
                format!(
                    "too fine: the scan could try {} poses, at most {MAX_SCAN_POSES:e} \
                     are allowed (use a larger step_deg or a smaller max_roll_deg), got {}",
                    show(poses.round()),
                    show(ps.step_deg)
                ),
            ));
        }
        if ps.tolerance_deg < MIN_TOLERANCE_DEG {
            return Err(c.error(
                "pose_search.tolerance_deg",
                format!(
                    "must be at least {MIN_TOLERANCE_DEG:e} (the bisection cannot \
                     resolve less), got {}",
                    show(ps.tolerance_deg)
                ),
            ));
        }
        let planner = PlannerConfig::from_table(&c, &raw.planner)?;
        let dwell = c.non_negative("trajectory.dwell_s", raw.trajectory.dwell_s)?;
        let mut homes = Vec::new();
        for (name, deg) in &raw.homes {
            let q = c.finite_array(&format!("homes.{name}"), *deg)?;
            homes.push((name.clone(), q.map(f64::to_radians)));
        }
        if let Some(h) = &raw.home
            && !raw.homes.contains_key(h)
        {
            return Err(c.error(
                "home",
                format!(
                    "{h:?} is not a key of [homes] ({})",
                    raw.homes.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        let mut shapes = vec![Shape::Cylinder(trunk)];
        shapes.extend(branches.iter().map(|b| Shape::Cylinder(b.cylinder)));
        Ok(Self {
            name: raw.name,
            trunk,
            branches,
            target_offset,
            pose: PoseAngles {
                elevation: elevation.to_radians(),
                roll: roll.to_radians(),
                side,
            },
            cut_depth,
            search,
            planner,
            dwell,
            homes,
            home: raw.home,
            obstacles: ObstacleSet::new(shapes, None),
        })
    }

    /// The tree as obstacles: index 0 the trunk, index i ≥ 1 `branches[i − 1]`.
    pub fn obstacles(&self) -> &ObstacleSet {
        &self.obstacles
    }

    /// The home configuration named `name` (`None`: the scene's default),
    /// for `robot`: a key of `[homes]`, or the robot file's home when the
    /// scene names none. Errors list the names there are.
    pub fn home_for(&self, robot: &Robot, name: Option<&str>) -> Result<(String, Joints), String> {
        match name.or(self.home.as_deref()) {
            None => Ok(("robot".into(), robot.home)),
            Some("robot") => Ok(("robot".into(), robot.home)),
            Some(n) => self
                .homes
                .iter()
                .find(|(k, _)| k == n)
                .map(|(k, q)| (k.clone(), *q))
                .ok_or_else(|| {
                    let mut names: Vec<&str> = self.homes.iter().map(|(k, _)| k.as_str()).collect();
                    names.push("robot");
                    format!("no home named {n:?} (the scene has {})", names.join(", "))
                }),
        }
    }

    /// The branch with number `id`.
    pub fn branch(&self, id: u32) -> Option<&Branch> {
        self.branches.iter().find(|b| b.id == id)
    }

    /// The obstacle index of branch `id`.
    pub fn obstacle_index(&self, id: u32) -> Option<usize> {
        self.branches.iter().position(|b| b.id == id).map(|i| i + 1)
    }

    /// A readable name for obstacle `index`: "the trunk" or "branch 7".
    pub fn obstacle_name(&self, index: usize) -> String {
        if index == 0 {
            "the trunk".to_string()
        } else {
            format!("branch {}", self.branches[index - 1].id)
        }
    }

    /// The cutting pose asked for by the scene (by default the ideal one) on
    /// branch `b`.
    pub fn cutting_pose(&self, b: &Branch) -> CutPose {
        CutPose::new(b, self.pose, self.cut_depth)
    }

    /// The cutting pose on `b` with other `angles`, at the scene's depth.
    pub fn cutting_pose_at(&self, b: &Branch, angles: PoseAngles) -> CutPose {
        CutPose::new(b, angles, self.cut_depth)
    }
}

/// The point on the branch axis `offset` beyond where it leaves the trunk
/// for the last time (some of the paper's branches start on the far side of
/// the trunk and pass through it), or beyond its start if it never enters.
fn target_on(trunk: &Cylinder, branch: &Cylinder, offset: f64) -> Option<Vec3> {
    let d = branch.b - branch.a;
    let len = d.norm();
    let u = d / len;
    let inside = |s: f64| trunk.point_distance(&(branch.a + u * s)) < 0.0;
    // The last inside sample (1 mm steps), then bisection to the surface.
    let steps = (len / 0.001).ceil() as usize;
    let last_in = (0..=steps)
        .rev()
        .map(|k| len * k as f64 / steps as f64)
        .find(|&s| inside(s));
    let exit = match last_in {
        None => 0.0,
        Some(s) if s >= len => return None,
        Some(s) => {
            let (mut lo, mut hi) = (s, (s + len / steps as f64).min(len));
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if inside(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            hi
        }
    };
    (exit + offset <= len).then(|| branch.a + u * (exit + offset))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Orchard {
        Orchard::load(&kinoplan_testkit::config("orchard.toml")).unwrap()
    }

    #[test]
    fn targets_are_50mm_beyond_the_trunk() {
        let s = scene();
        assert_eq!(s.branches.len(), 12);
        assert_eq!(s.obstacles().shapes().len(), 13);
        for b in &s.branches {
            // On the axis, outside the trunk by 50 mm along the axis (so at
            // least a few mm from its surface), within the branch.
            let d = b.cylinder.b - b.cylinder.a;
            let t = (b.target - b.cylinder.a).dot(&d) / d.norm_squared();
            assert!(t > 0.0 && t < 1.0);
            assert!(((b.target - b.cylinder.a) - d * t).norm() < 1e-12);
            assert!(s.trunk.point_distance(&b.target) > 0.02, "branch {}", b.id);
        }
    }

    #[test]
    fn ideal_pose_is_horizontal_perpendicular_and_from_the_robot() {
        let s = scene();
        for b in &s.branches {
            let p = s.cutting_pose(b);
            let r = p.rotation.matrix();
            let (x, y, z) = (r.column(0), r.column(1), r.column(2));
            let d = (b.cylinder.b - b.cylinder.a).normalize();
            assert!(z.z.abs() < 1e-12, "approach horizontal");
            assert!(
                d.dot(&z).abs() < 1e-12,
                "approach perpendicular to the branch"
            );
            assert!(
                x.cross(&d).norm() < 1e-12,
                "blade plane perpendicular to the branch"
            );
            assert!(
                y.z > 0.9,
                "blade plane near the vertical (branch slopes < 25°)"
            );
            assert!(
                z.dot(&Vec3::new(b.target.x, b.target.y, 0.0)) > 0.0,
                "approach away from the robot"
            );
            assert!((x.cross(&y) - z).norm() < 1e-12, "right-handed");
            assert_eq!(p.target, b.target);
        }
    }

    #[test]
    fn elevation_turns_the_approach_about_the_branch_and_roll_about_the_approach() {
        let s = scene();
        let b = s.branch(6).unwrap();
        let d = (b.cylinder.b - b.cylinder.a).normalize();
        let ideal = s.cutting_pose(b);
        for deg in [-170.0, -45.0, 30.0, 90.0, 180.0] {
            let a = PoseAngles {
                elevation: f64::to_radians(deg),
                ..s.pose
            };
            let p = s.cutting_pose_at(b, a);
            let z = p.approach();
            assert!(d.dot(&z).abs() < 1e-12, "still perpendicular to the branch");
            let angle = ideal.approach().angle(&z);
            assert!(
                (angle - f64::to_radians(deg).abs()).abs() < 1e-9,
                "{deg}: {angle}"
            );
            assert_eq!(z.z > 1e-9, deg > 0.0 && deg < 180.0, "positive is upwards");
        }
        let rolled = s.cutting_pose_at(
            b,
            PoseAngles {
                roll: 0.1,
                ..s.pose
            },
        );
        assert!((rolled.approach() - ideal.approach()).norm() < 1e-12);
        let x = rolled.rotation.matrix().column(0).into_owned();
        assert!((x.angle(&d) - 0.1).abs() < 1e-12);
        let towards = s.cutting_pose_at(
            b,
            PoseAngles {
                side: Side::Towards,
                ..s.pose
            },
        );
        assert!((towards.approach() + ideal.approach()).norm() < 1e-12);
    }
}
