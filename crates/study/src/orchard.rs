//! The orchard scene file (`configs/orchard.toml`): the tree, the target rule,
//! the cutting-pose rule, planner and trajectory settings.
//!
//! The file is in millimetres (the paper's tables are); everything here is
//! converted to metres once, when the file is read. Obstacle 0 of
//! [`Orchard::obstacles`] is the trunk, obstacle i (i ≥ 1) the i-th branch of
//! the file.

use std::path::Path;
use std::time::Duration;

use kinoplan_config::{Checker, ConfigError, load_toml, parse_toml};
use kinoplan_geom::{Aabb, Cylinder, ObstacleSet, Shape, SignedDistance, Vec3};
use kinoplan_plan::Termination;
use kinoplan_plan::arm::optimize::OptimizeSettings;
use kinoplan_plan::arm::rrt::RrtSettings;
use kinoplan_plan::arm::rrtconnect::RrtConnectSettings;
use kinoplan_plan::termination::MAX_TIME_LIMIT_S;
use kinoplan_ur5::Pose;
use nalgebra::{Matrix3, Rotation3, Translation3, Unit};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    target_offset_mm: f64,
    trunk: TrunkTable,
    cutting_pose: PoseTable,
    planner: PlannerTable,
    trajectory: TrajectoryTable,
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
#[serde(deny_unknown_fields)]
struct PoseTable {
    roll_deg: f64,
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
    shortcut_attempts: usize,
    trials: usize,
    #[serde(default = "default_time_limit_s")]
    time_limit_s: f64,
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
    /// The optimizer's minimum clearance at the path's waypoints, m.
    pub clearance: f64,
    /// Interior waypoints the optimizer moves.
    pub optimize_waypoints: usize,
    /// The optimizer's pre-cut pose: the cutting pose backed off this far
    /// along the approach, m (0: none).
    pub approach: f64,
    /// COBYLA's evaluation budget.
    pub optimize_max_evals: usize,
    /// RRT-Connect's joint-space step, rad.
    pub connect_step: f64,
    /// Random shortcut attempts after RRT-Connect.
    pub shortcut_attempts: usize,
    /// Default number of trials.
    pub trials: usize,
    /// Wall-clock limit of each method in each trial (cumulative along the
    /// paper's chain RRT → smoothing → optimisation).
    pub time_limit: Duration,
}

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
        for (key, v) in [
            ("planner.max_iterations", p.max_iterations),
            ("planner.optimize_waypoints", p.optimize_waypoints),
            ("planner.optimize_max_evals", p.optimize_max_evals),
            ("planner.trials", p.trials),
        ] {
            if v == 0 {
                return Err(c.error(key, "must be ≥ 1"));
            }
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
            optimize_max_evals: p.optimize_max_evals,
            connect_step: p.connect_step_rad,
            shortcut_attempts: p.shortcut_attempts,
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

    /// The optimiser's settings.
    pub fn optimize(&self) -> OptimizeSettings {
        OptimizeSettings {
            clearance: self.clearance,
            waypoints: self.optimize_waypoints,
            max_evals: self.optimize_max_evals,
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
    /// Rotation of the tool about the approach, rad.
    pub roll: f64,
    /// Planner settings.
    pub planner: PlannerConfig,
    /// Dwell at the target, s.
    pub dwell: f64,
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
                if (b - a).norm() <= 0.0 {
                    return Err(
                        c.error(format!("{key}.end_mm"), "has zero length (equals start_mm)")
                    );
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
        let roll = c
            .finite("cutting_pose.roll_deg", raw.cutting_pose.roll_deg)?
            .to_radians();
        let planner = PlannerConfig::from_table(&c, &raw.planner)?;
        let dwell = c.non_negative("trajectory.dwell_s", raw.trajectory.dwell_s)?;
        let mut shapes = vec![Shape::Cylinder(trunk)];
        shapes.extend(branches.iter().map(|b| Shape::Cylinder(b.cylinder)));
        Ok(Self {
            name: raw.name,
            trunk,
            branches,
            target_offset,
            roll,
            planner,
            dwell,
            obstacles: ObstacleSet::new(shapes, None),
        })
    }

    /// The tree as obstacles: index 0 the trunk, index i ≥ 1 `branches[i − 1]`.
    pub fn obstacles(&self) -> &ObstacleSet {
        &self.obstacles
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

    /// The ideal cutting pose (a TCP pose) for branch `b`: see the file's
    /// `[cutting_pose]` comment.
    pub fn cutting_pose(&self, b: &Branch) -> Pose {
        let d = b.cylinder.b - b.cylinder.a;
        let h = Vec3::new(d.x, d.y, 0.0).normalize();
        let up = Vec3::z();
        let mut approach = up.cross(&h);
        if approach.dot(&Vec3::new(b.target.x, b.target.y, 0.0)) < 0.0 {
            approach = -approach;
        }
        let y = up;
        let x = y.cross(&approach);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, approach]));
        let roll = Rotation3::from_axis_angle(&Unit::new_normalize(Vec3::z()), self.roll);
        Pose::from_parts(Translation3::from(b.target), r * roll)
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
    fn cutting_pose_is_horizontal_perpendicular_and_from_the_robot() {
        let s = scene();
        for b in &s.branches {
            let p = s.cutting_pose(b);
            let r = p.rotation.matrix();
            let (x, y, z) = (r.column(0), r.column(1), r.column(2));
            let d = (b.cylinder.b - b.cylinder.a).normalize();
            assert!(z.z.abs() < 1e-12, "approach horizontal");
            assert!(
                Vec3::new(d.x, d.y, 0.0).dot(&z).abs() < 1e-12,
                "perpendicular to the branch in plan"
            );
            assert!(
                (y - Vec3::z()).norm() < 1e-12,
                "blade plane contains the vertical"
            );
            assert!(
                z.dot(&Vec3::new(b.target.x, b.target.y, 0.0)) > 0.0,
                "approach away from the robot"
            );
            assert!((x.cross(&y) - z).norm() < 1e-12, "right-handed");
            assert_eq!(p.translation.vector, b.target);
        }
    }
}
