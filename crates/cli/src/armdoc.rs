//! The pruning study's document, `"schema": "kinoplan.arm.prune/1"`, and its
//! table (the paper's Table 4).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use kinoplan_plan::arm::trajectory::round_trip;
use kinoplan_study::names::SceneNames;
use kinoplan_study::paper::{Table4, table4};
use kinoplan_study::prune::{BranchStudy, Method, MethodOutcome};
use kinoplan_study::stats::Spread;
use kinoplan_ur5::Joints;
use serde::{Deserialize, Serialize};

use crate::text::{BlockerDoc, FailureDoc, goal_block, unreachable_reason};

/// Schema tag of [`PruneDoc`].
pub const SCHEMA: &str = "kinoplan.arm.prune/1";

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Statistics of one method over the trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialStats {
    /// Trials run.
    pub runs: usize,
    /// Trials that found a path.
    pub successes: usize,
    /// TCP path length home → target, mm, over the successful trials.
    pub path_length_mm: Spread,
    /// Planning time, ms.
    pub compute_time_ms: Spread,
    /// Move time (out, dwell, back), s.
    pub move_time_s: Spread,
}

/// One method's result for a branch (the first trial's path).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodDoc {
    /// Did the first trial find a path?
    pub success: bool,
    /// Why not, in words.
    pub reason: Option<String>,
    /// Why not, as data.
    #[serde(default)]
    pub failure: Option<FailureDoc>,
    /// TCP path length home → target, mm.
    pub path_length_mm: Option<f64>,
    /// Planning time, ms (cumulative along the paper's chain).
    pub compute_time_ms: f64,
    /// Home → target, dwell, back home, s.
    pub move_time_s: Option<f64>,
    /// Smallest distance to the tree along the path (sampled every 2 mm of arm motion), mm.
    pub min_clearance_mm: Option<f64>,
    /// Configurations home → target → home, rad; consecutive ones are joined
    /// by straight joint-space motions, each proved collision-free.
    pub joint_path: Vec<Joints>,
    /// TCP positions of `joint_path`, mm.
    pub tcp_path_mm: Vec<[f64; 3]>,
    /// Over all trials.
    pub trials: TrialStats,
}

/// One IK branch of the cutting pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// One branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchDoc {
    /// Branch number.
    pub branch: u32,
    /// Can the ideal cutting pose be reached without collision?
    pub reachable: bool,
    /// Why not.
    pub reason: Option<String>,
    /// The cut point, mm.
    pub target_mm: [f64; 3],
    /// Every IK branch of the cutting pose.
    pub goal_checks: Vec<GoalDoc>,
    /// Per method.
    pub methods: BTreeMap<String, MethodDoc>,
}

/// The document of `planarm prune`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Home configuration, rad.
    pub home: Joints,
    /// Per requested branch.
    pub branches: Vec<BranchDoc>,
}

fn mm3(v: &kinoplan_geom::Vec3) -> [f64; 3] {
    [v.x * 1000.0, v.y * 1000.0, v.z * 1000.0]
}

fn stats(outcomes: &[&MethodOutcome]) -> TrialStats {
    let ok: Vec<&&MethodOutcome> = outcomes.iter().filter(|o| o.success).collect();
    TrialStats {
        runs: outcomes.len(),
        successes: ok.len(),
        path_length_mm: Spread::of(&ok.iter().map(|o| o.path_length_mm).collect::<Vec<_>>()),
        compute_time_ms: Spread::of(&ok.iter().map(|o| o.compute_time_ms).collect::<Vec<_>>()),
        move_time_s: Spread::of(&ok.iter().map(|o| o.move_time_s).collect::<Vec<_>>()),
    }
}

/// The document for `studies`, the parts and obstacles named by `names`.
pub fn document(names: &SceneNames, seed: u64, trials: usize, studies: &[BranchStudy]) -> PruneDoc {
    let robot = names.robot;
    let branches = studies
        .iter()
        .map(|s| {
            let mut methods = BTreeMap::new();
            for (k, first) in s.trials[0].iter().enumerate() {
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
                        move_time_s: finite(first.move_time_s),
                        min_clearance_mm: finite(first.min_clearance_mm),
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
                goal_checks: s
                    .goals
                    .checks
                    .iter()
                    .map(|c| GoalDoc {
                        ik_branch: c.ik_branch.label(),
                        joints: c.joints,
                        blocked: c.blocked.as_ref().map(|b| goal_block(b, names)),
                        blocker: c.blocked.as_ref().map(|b| BlockerDoc::of(b, names)),
                    })
                    .collect(),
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
        home: robot.home,
        branches,
    }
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
        "{} in {}: seed {}, {} trial(s); path = TCP path home → target (mm), move = out + 2 s cut + back (s)",
        doc.robot, doc.scene, doc.seed, doc.trials
    );
    let multi = doc.trials > 1;
    let _ = write!(
        t,
        "{:<7}{:<12}{:<9}{:>10}{:>14}{:>10}{:>12}",
        "branch", "method", "success", "path mm", "compute ms", "move s", "clear mm"
    );
    if multi {
        let _ = write!(t, "{:>10}{:>9}{:>8}{:>8}", "mean mm", "std mm", "cv", "ok");
    }
    let _ = writeln!(t, "   paper (Table 4)");
    for b in &doc.branches {
        if !b.reachable {
            let _ = writeln!(
                t,
                "{:<7}unreachable: {}",
                b.branch,
                b.reason.as_deref().unwrap_or("no valid goal configuration")
            );
        }
        for m in Method::ALL {
            let Some(d) = b.methods.get(m.name()) else {
                continue;
            };
            if !b.reachable {
                if let Some(p) = paper_figures(b.branch, m) {
                    let _ = writeln!(t, "{:<7}{:<12}{:<9}{:>54}   {p}", "", m.name(), "no", "");
                }
                continue;
            }
            let _ = write!(
                t,
                "{:<7}{:<12}{:<9}{:>10}{:>14}{:>10}{:>12}",
                b.branch,
                m.name(),
                if d.success { "yes" } else { "no" },
                num(d.path_length_mm, 0),
                format!("{:.2}", d.compute_time_ms),
                num(d.move_time_s, 2),
                num(d.min_clearance_mm, 1)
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
