//! The pruning study's document, `"schema": "kinoplan.arm.prune/1"`, and its
//! table (the paper's Table 4).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use kinoplan_plan::arm::ArmSpace;
use kinoplan_plan::arm::trajectory::{TimedPath, round_trip, time_with_stops};
use kinoplan_study::cut::{Feasibility, PoseAngles, Side, wrap};
use kinoplan_study::names::SceneNames;
use kinoplan_study::paper::{Table4, table4};
use kinoplan_study::prune::{BranchStudy, Method, MethodOutcome, StudyOptions};
use kinoplan_study::stats::Spread;
use kinoplan_ur5::{JOINT_NAMES, Joints};
use serde::{Deserialize, Serialize};

use crate::text::{BlockerDoc, FailureDoc, goal_block, requested_pose_blocked, unreachable_reason};

/// Schema tag of [`PruneDoc`].
pub const SCHEMA: &str = "kinoplan.arm.prune/1";

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Statistics of one method over the trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrialStats {
    /// Trials run.
    pub runs: usize,
    /// Trials that found a path.
    pub successes: usize,
    /// TCP path length home → target, mm, over the successful trials.
    pub path_length_mm: Spread,
    /// Planning time, ms.
    pub compute_time_ms: Spread,
    /// Configurations the planning evaluated against the scene (its work,
    /// unlike its time the same from run to run; absent from documents
    /// written before it was recorded).
    #[serde(default)]
    pub configurations: Spread,
    /// Move time (out, dwell, back), s.
    pub move_time_s: Spread,
}

/// One method's result for a branch (the first trial's path).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MethodDoc {
    /// Did the first trial find a path?
    pub success: bool,
    /// Why not, in words.
    pub reason: Option<String>,
    /// Why not, as data.
    #[serde(default)]
    pub failure: Option<FailureDoc>,
    /// TCP path length home → cut, mm.
    pub path_length_mm: Option<f64>,
    /// Planning time, ms (smooth includes its RRT; optimize the RRT and
    /// smoothing of its first start).
    pub compute_time_ms: f64,
    /// Configurations evaluated against the scene over the same span as
    /// `compute_time_ms` (every validity check, motion-proof certificate,
    /// clearance or slack value counts one): the planning's work, the same
    /// from run to run for the same seed (0 in documents written before it
    /// was recorded).
    #[serde(default)]
    pub configurations: u64,
    /// Home → cut, dwell, back home, s.
    pub move_time_s: Option<f64>,
    /// Smallest distance to the tree along the path (the branch being cut in
    /// the jaws' slot during the insertion; sampled every 2 mm of arm
    /// motion), mm.
    pub min_clearance_mm: Option<f64>,
    /// Smallest distance to the obstacles other than the branch being cut
    /// before the insertion (sampled every 2 mm of arm motion), mm: the
    /// quantity of the optimiser's 60 mm.
    pub clearance_to_others_mm: Option<f64>,
    /// Index in `joint_path` of the pre-cut pose, where the straight
    /// insertion into the cut starts.
    pub pre_cut_index: Option<usize>,
    /// How far back along the approach the pre-cut pose is, mm.
    pub retreat_mm: Option<f64>,
    /// For optimize: where its initial values came from (`smoothed`,
    /// `straight`, `rrtconnect`).
    pub optimize_start: Option<String>,
    /// Configurations home → pre-cut → cut → pre-cut → home, rad;
    /// consecutive ones are joined by straight joint-space motions, each
    /// proved collision-free.
    pub joint_path: Vec<Joints>,
    /// TCP positions of `joint_path`, mm.
    pub tcp_path_mm: Vec<[f64; 3]>,
    /// `joint_path` timed for a controller (absent on failure).
    #[serde(default)]
    pub trajectory: Option<TrajectoryDoc>,
    /// Over all trials.
    pub trials: TrialStats,
}

/// One timed point of a trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PointDoc {
    /// Time from the start, s.
    pub t_s: f64,
    /// Joint positions, rad, in the order of `joint_names`.
    pub positions: Joints,
    /// Joint velocities, rad/s (zero: every motion is a cubic that stops at
    /// its ends).
    pub velocities: Joints,
}

/// A joint path timed for execution: the cubic of every motion under the
/// joint and tool speed limits; a point listed twice in a row is a stop
/// (the cut's dwell).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrajectoryDoc {
    /// UR joint names, base to wrist.
    pub joint_names: Vec<String>,
    /// The points, from home back to home.
    pub points: Vec<PointDoc>,
}

impl TrajectoryDoc {
    /// The document form of `t`.
    pub fn of(t: &TimedPath) -> Self {
        Self {
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            points: t
                .points
                .iter()
                .zip(&t.times)
                .map(|(q, &t_s)| PointDoc {
                    t_s,
                    positions: *q,
                    velocities: [0.0; 6],
                })
                .collect(),
        }
    }

    /// Back to a [`TimedPath`].
    pub fn timed(&self) -> TimedPath {
        TimedPath {
            points: self.points.iter().map(|p| p.positions).collect(),
            times: self.points.iter().map(|p| p.t_s).collect(),
        }
    }
}

/// `path` (home → cut) as the timed round trip home → cut, dwell, → home.
pub fn round_trip_timed(names: &SceneNames, path: &[Joints]) -> TimedPath {
    let space = ArmSpace::new(names.robot, names.orchard.obstacles(), None, 0.0);
    let full = round_trip(path);
    time_with_stops(&space, &full, &[(path.len() - 1, names.orchard.dwell)])
}

/// One IK branch of the cutting pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GoalDoc {
    /// shoulder ± wrist ± elbow ±.
    pub ik_branch: String,
    /// The configuration, rad.
    pub joints: Option<Joints>,
    /// What rules it out, in words.
    pub blocked: Option<String>,
    /// What rules it out, as data.
    #[serde(default)]
    pub blocker: Option<BlockerDoc>,
}

/// The angles of a cutting pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AnglesDoc {
    /// φ: the approach turned about the branch axis from horizontal, degrees
    /// (> 0: upwards).
    pub elevation_deg: f64,
    /// The cutter turned about the approach, degrees.
    pub roll_deg: f64,
    /// `away` from the robot base (the ideal) or `towards` it.
    pub side: String,
}

impl AnglesDoc {
    fn of(a: &PoseAngles) -> Self {
        Self {
            elevation_deg: a.elevation.to_degrees(),
            roll_deg: a.roll.to_degrees(),
            side: a.side.name().into(),
        }
    }

    /// The angles recorded (the inverse of how a document records them);
    /// `None` when `side` names no side.
    pub fn angles(&self) -> Option<PoseAngles> {
        Some(PoseAngles {
            elevation: self.elevation_deg.to_radians(),
            roll: self.roll_deg.to_radians(),
            side: Side::from_name(&self.side)?,
        })
    }
}

/// How the cutting pose of a branch was chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PoseDoc {
    /// `ideal` (the pose asked for, strictly) or `search`.
    pub mode: String,
    /// The pose asked for (the scene's `[cutting_pose]`; the ideal by default).
    pub requested: AnglesDoc,
    /// The pose used, if any.
    pub used: Option<AnglesDoc>,
    /// Its deviation from the pose asked for: |Δφ| and |Δroll|, degrees.
    pub deviation_deg: Option<[f64; 2]>,
    /// What the pose used allows: `all methods` or `reachable` (no
    /// pre-cut pose with the optimiser's clearance: optimize cannot run).
    pub serves: Option<String>,
    /// Why the pose asked for was not used, when it was not.
    pub requested_blocked: Option<String>,
    /// Poses tried.
    pub tried: usize,
    /// Time spent choosing, ms.
    pub search_time_ms: f64,
}

/// One branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BranchDoc {
    /// Branch number.
    pub branch: u32,
    /// Does the branch have a feasible cutting pose?
    pub reachable: bool,
    /// Why not.
    pub reason: Option<String>,
    /// The cut point, mm.
    pub target_mm: [f64; 3],
    /// The cutting pose.
    pub pose: PoseDoc,
    /// Every IK branch of the cutting pose used (of the one asked for when
    /// none is used).
    pub goal_checks: Vec<GoalDoc>,
    /// Per method.
    pub methods: BTreeMap<String, MethodDoc>,
}

fn cobyla() -> String {
    "cobyla".into()
}

/// The document of `planarm prune`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PruneDoc {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// Robot name.
    pub robot: String,
    /// Scene name.
    pub scene: String,
    /// Seed of trial 1 (trial k uses seed + k − 1).
    pub seed: u64,
    /// Trials per method.
    pub trials: usize,
    /// The home's name in the scene (`robot`: the robot file's home).
    pub home_name: String,
    /// Home configuration, rad.
    pub home: Joints,
    /// The tool orientation of the paper's RRT along its tree:
    /// `interpolate` (home's to the cut's) or `hold` (the cut's).
    pub rrt_orientation: String,
    /// The optimiser's solver: `sqp` or `cobyla` (documents written before
    /// the field existed used COBYLA).
    #[serde(default = "cobyla")]
    pub optimize_solver: String,
    /// The stop at the cut, s.
    pub dwell_s: f64,
    /// Per requested branch.
    pub branches: Vec<BranchDoc>,
}

/// A position in m as mm.
pub fn mm3(v: &kinoplan_geom::Vec3) -> [f64; 3] {
    [v.x * 1000.0, v.y * 1000.0, v.z * 1000.0]
}

fn stats(outcomes: &[&MethodOutcome]) -> TrialStats {
    let ok: Vec<&&MethodOutcome> = outcomes.iter().filter(|o| o.success).collect();
    TrialStats {
        runs: outcomes.len(),
        successes: ok.len(),
        path_length_mm: Spread::of(&ok.iter().map(|o| o.path_length_mm).collect::<Vec<_>>()),
        compute_time_ms: Spread::of(&ok.iter().map(|o| o.compute_time_ms).collect::<Vec<_>>()),
        configurations: Spread::of(
            &ok.iter()
                .map(|o| o.configurations as f64)
                .collect::<Vec<_>>(),
        ),
        move_time_s: Spread::of(&ok.iter().map(|o| o.move_time_s).collect::<Vec<_>>()),
    }
}

/// The document for `studies`, the parts and obstacles named by `names`.
pub fn document(
    names: &SceneNames,
    options: &StudyOptions,
    seed: u64,
    trials: usize,
    studies: &[BranchStudy],
) -> PruneDoc {
    let robot = names.robot;
    let branches = studies
        .iter()
        .map(|s| {
            let mut methods = BTreeMap::new();
            for (k, first) in s.trials.first().into_iter().flatten().enumerate() {
                let all: Vec<&MethodOutcome> = s.trials.iter().map(|t| &t[k]).collect();
                let joint_path = if first.success {
                    round_trip(&first.path)
                } else {
                    Vec::new()
                };
                let tcp_path_mm = joint_path
                    .iter()
                    .map(|q| mm3(&robot.tcp_pose(q).translation.vector))
                    .collect();
                methods.insert(
                    first.method.name().to_string(),
                    MethodDoc {
                        success: first.success,
                        reason: first.failure.as_ref().map(|f| f.to_string()),
                        failure: first.failure.as_ref().map(FailureDoc::of),
                        path_length_mm: finite(first.path_length_mm),
                        compute_time_ms: first.compute_time_ms,
                        configurations: first.configurations,
                        move_time_s: finite(first.move_time_s),
                        min_clearance_mm: finite(first.min_clearance_mm),
                        clearance_to_others_mm: finite(first.clearance_to_others_mm),
                        pre_cut_index: first.pre_cut_index,
                        retreat_mm: finite(first.retreat * 1000.0),
                        optimize_start: first.optimize_start.map(|o| o.name().to_string()),
                        trajectory: first
                            .success
                            .then(|| TrajectoryDoc::of(&round_trip_timed(names, &first.path))),
                        joint_path,
                        tcp_path_mm,
                        trials: stats(&all),
                    },
                );
            }
            BranchDoc {
                branch: s.branch,
                reachable: s.reachable,
                reason: unreachable_reason(s, names),
                target_mm: mm3(&s.target),
                pose: pose_doc(s, names),
                goal_checks: goal_docs(s, names),
                methods,
            }
        })
        .collect();
    PruneDoc {
        schema: SCHEMA.into(),
        robot: robot.name.clone(),
        scene: names.orchard.name.clone(),
        seed,
        trials,
        home_name: options.home.0.clone(),
        home: options.home.1,
        rrt_orientation: names.orchard.planner.rrt_orientation.name().into(),
        optimize_solver: names.orchard.planner.optimize_solver.name().into(),
        dwell_s: names.orchard.dwell,
        branches,
    }
}

/// How the cutting pose of the branch of `s` was chosen.
pub fn pose_doc(s: &BranchStudy, names: &SceneNames) -> PoseDoc {
    let requested = s.pose.requested.pose.angles;
    let used = s.pose.chosen.as_ref().map(|c| c.pose.angles);
    PoseDoc {
        mode: s.pose_mode.name().into(),
        requested: AnglesDoc::of(&requested),
        used: used.as_ref().map(AnglesDoc::of),
        deviation_deg: used.map(|u| {
            [
                wrap(u.elevation - requested.elevation).abs().to_degrees(),
                (u.roll - requested.roll).abs().to_degrees(),
            ]
        }),
        serves: s.pose.feasibility.map(|f| {
            match f {
                Feasibility::AllMethods => "all methods",
                Feasibility::Reachable => "reachable",
            }
            .to_string()
        }),
        requested_blocked: requested_pose_blocked(s, names),
        tried: s.pose.candidates.len(),
        search_time_ms: s.pose_time_ms,
    }
}

/// Every IK branch of the cutting pose used by `s` (of the one asked for
/// when none is).
pub fn goal_docs(s: &BranchStudy, names: &SceneNames) -> Vec<GoalDoc> {
    s.goal_checks()
        .iter()
        .map(|c| GoalDoc {
            ik_branch: c.ik_branch.label(),
            joints: c.joints,
            blocked: c.blocked.as_ref().map(|b| goal_block(b, names)),
            blocker: c.blocked.as_ref().map(|b| BlockerDoc::of(b, names)),
        })
        .collect()
}

/// The paper's Table 4 entry for `branch` and `m`, as printed in the table.
pub fn paper_figures(branch: u32, m: Method) -> Option<String> {
    table4(branch, m).map(|t| match t {
        Table4::Found {
            length_mm,
            compute_s,
            move_s,
            std_mm,
            cv,
        } => format!("{length_mm} mm, {compute_s} s, {move_s} s (sd {std_mm}, cv {cv})"),
        Table4::NoPath => "no path (blocked by branch 7)".to_string(),
    })
}

fn num(x: Option<f64>, d: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.d$}"))
}

/// The human table (the paper's Table 4 shape, the paper's figures beside).
pub fn table(doc: &PruneDoc) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} in {} from home {:?}: seed {}, {} trial(s); path = TCP path home → cut (mm), \
         move = out + {} s cut + back (s), clear = smallest distance to the tree, others = to the \
         other branches and the trunk before the insertion (mm); the RRT's tool orientation: {}; \
         the optimiser: {}",
        doc.robot,
        doc.scene,
        doc.home_name,
        doc.seed,
        doc.trials,
        doc.dwell_s,
        doc.rrt_orientation,
        doc.optimize_solver
    );
    let multi = doc.trials > 1;
    let _ = write!(
        t,
        "{:<7}{:<12}{:<9}{:>10}{:>12}{:>9}{:>8}{:>8}",
        "branch", "method", "success", "path mm", "compute ms", "move s", "clear", "others"
    );
    if multi {
        let _ = write!(t, "{:>10}{:>9}{:>8}{:>8}", "mean mm", "std mm", "cv", "ok");
    }
    let _ = writeln!(t, "   paper (Table 4)");
    for b in &doc.branches {
        let p = &b.pose;
        match (&p.used, b.reachable) {
            (Some(u), true) => {
                let dev = p.deviation_deg.unwrap_or([0.0, 0.0]);
                let _ = write!(
                    t,
                    "{:<7}cutting pose: elevation {:.1}°, roll {:.1}° ({}",
                    b.branch,
                    u.elevation_deg,
                    u.roll_deg,
                    if dev[0] < 1e-9 && dev[1] < 1e-9 {
                        format!("the {} pose", p.mode_label())
                    } else {
                        format!(
                            "{:.1}° / {:.1}° from the {} pose",
                            dev[0],
                            dev[1],
                            p.mode_label()
                        )
                    }
                );
                if p.serves.as_deref() == Some("reachable") {
                    let _ = write!(t, "; no pre-cut pose keeps the optimiser's clearance");
                }
                let _ = writeln!(t, "; {} poses tried)", p.tried);
                if let Some(why) = &p.requested_blocked {
                    let _ = writeln!(t, "{:<7}  the {} pose: {why}", "", p.mode_label());
                }
            }
            _ => {
                let _ = writeln!(
                    t,
                    "{:<7}unreachable: {}",
                    b.branch,
                    b.reason.as_deref().unwrap_or("no feasible cutting pose")
                );
            }
        }
        for m in Method::ALL {
            let Some(d) = b.methods.get(m.name()) else {
                continue;
            };
            if !b.reachable {
                if let Some(p) = paper_figures(b.branch, m) {
                    let _ = writeln!(t, "{:<7}{:<12}{:<9}{:>55}   {p}", "", m.name(), "no", "");
                }
                continue;
            }
            let _ = write!(
                t,
                "{:<7}{:<12}{:<9}{:>10}{:>12}{:>9}{:>8}{:>8}",
                b.branch,
                m.name(),
                if d.success { "yes" } else { "no" },
                num(d.path_length_mm, 0),
                format!("{:.2}", d.compute_time_ms),
                num(d.move_time_s, 2),
                num(d.min_clearance_mm, 1),
                num(d.clearance_to_others_mm, 1)
            );
            if multi {
                let s = &d.trials;
                let _ = write!(
                    t,
                    "{:>10}{:>9}{:>8}{:>8}",
                    num(s.path_length_mm.mean, 0),
                    num(s.path_length_mm.std, 1),
                    num(s.path_length_mm.cv, 3),
                    format!("{}/{}", s.successes, s.runs)
                );
            }
            let _ = writeln!(t, "   {}", paper_figures(b.branch, m).unwrap_or_default());
            if let (false, Some(r)) = (d.success, &d.reason) {
                let _ = writeln!(t, "{:<7}  why: {r}", "");
            }
        }
    }
    t
}

impl PoseDoc {
    /// How the requested pose is named in the table.
    fn mode_label(&self) -> &'static str {
        let r = &self.requested;
        if r.elevation_deg == 0.0 && r.roll_deg == 0.0 && r.side == "away" {
            "ideal"
        } else {
            "requested"
        }
    }
}
