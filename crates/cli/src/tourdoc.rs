//! The tour's document, `"schema": "kinoplan.arm.tour/1"`, and its table.

use std::fmt::Write as _;

use kinoplan_study::names::SceneNames;
use kinoplan_study::prune::{BranchStudy, StudyOptions};
use kinoplan_study::tour::{Tour, TourFailure};
use kinoplan_ur5::Joints;
use serde::{Deserialize, Serialize};

use kinoplan_plan::arm::ArmSpace;
use kinoplan_plan::arm::trajectory::time_with_stops;

use crate::armdoc::{GoalDoc, PoseDoc, TrajectoryDoc, goal_docs, mm3, pose_doc};
use crate::text::unreachable_reason;

/// Schema tag of [`TourDoc`].
pub const SCHEMA: &str = "kinoplan.arm.tour/1";

/// One cut of the tour, in the order visited.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CutDoc {
    /// Branch number.
    pub branch: u32,
    /// The cut point, mm.
    pub target_mm: [f64; 3],
    /// The cutting pose.
    pub pose: PoseDoc,
    /// How far back along the approach the pre-cut pose is, mm.
    pub retreat_mm: f64,
    /// The straight insertion's move time, s (the same back out).
    pub insertion_time_s: f64,
    /// Index in `joint_path` of the pre-cut pose, where the insertion starts.
    pub pre_cut_index: usize,
    /// Index in `joint_path` of the cut (the retreat runs the insertion
    /// back to `2 · cut_index − pre_cut_index`).
    pub cut_index: usize,
}

/// A requested branch the tour leaves out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct UnreachableDoc {
    /// Branch number.
    pub branch: u32,
    /// Why: no feasible cutting pose, or no motion from home to it.
    pub reason: String,
    /// The pose search.
    pub pose: PoseDoc,
    /// Every IK branch of the pose asked for, with its blocker.
    pub goal_checks: Vec<GoalDoc>,
}

/// One transit of the tour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LegDoc {
    /// `home` or `branch N` (its pre-cut pose).
    pub from: String,
    /// Likewise.
    pub to: String,
    /// Move time, s.
    pub move_time_s: f64,
    /// TCP path length, mm.
    pub path_length_mm: f64,
    /// Index in `joint_path` where it starts.
    pub start_index: usize,
    /// Index in `joint_path` where it ends.
    pub end_index: usize,
    /// RRT-Connect found no direct motion: it goes through home.
    pub via_home: bool,
}

/// The document of `planarm tour`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TourDoc {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// Robot name.
    pub robot: String,
    /// Scene name.
    pub scene: String,
    /// Seed (transit a–b draws from its own stream of it).
    pub seed: u64,
    /// The home's name in the scene.
    pub home_name: String,
    /// Home configuration, rad.
    pub home: Joints,
    /// The stop at each cut, s.
    pub dwell_s: f64,
    /// Was a tour made?
    pub success: bool,
    /// Why not.
    pub reason: Option<String>,
    /// The branches in the order cut.
    pub order: Vec<u32>,
    /// The cuts, in that order.
    pub cuts: Vec<CutDoc>,
    /// Requested branches left out.
    pub unreachable: Vec<UnreachableDoc>,
    /// The transits, home → first pre-cut pose → … → home.
    pub legs: Vec<LegDoc>,
    /// Move time of the tour: transits, insertions both ways, dwells, s.
    pub total_move_time_s: Option<f64>,
    /// Home → cut → home for each cut in turn (the paper's way), s.
    pub one_by_one_move_time_s: Option<f64>,
    /// Transits planned: home to each cut and between each pair of cuts
    /// (n·(n+1)/2 for n cuts).
    pub transits_planned: usize,
    /// Of those between cuts, how many RRT-Connect could not join directly
    /// (they go through home).
    pub transits_via_home: usize,
    /// TCP path length of the whole tour, mm.
    pub path_length_mm: Option<f64>,
    /// Smallest distance to the tree along the tour (the branch being cut in
    /// the slot during its insertion; sampled every 2 mm of arm motion), mm.
    pub min_clearance_mm: Option<f64>,
    /// Wall-clock time, ms.
    pub compute_time_ms: f64,
    /// Configurations the transits' planning evaluated against the scene,
    /// over every transit planned: the tour's planning work, unlike its
    /// time the same from run to run and for any `--jobs` (0 without a
    /// tour, and in documents written before it was recorded).
    #[serde(default)]
    pub configurations: u64,
    /// Configurations home → … → home, rad; consecutive ones are joined by
    /// straight joint-space motions, each proved collision-free.
    pub joint_path: Vec<Joints>,
    /// TCP positions of `joint_path`, mm.
    pub tcp_path_mm: Vec<[f64; 3]>,
    /// `joint_path` timed for a controller, a stop of `dwell_s` at each cut
    /// (absent without a tour).
    #[serde(default)]
    pub trajectory: Option<TrajectoryDoc>,
}

fn place(id: Option<u32>) -> String {
    id.map_or("home".into(), |b| format!("branch {b}"))
}

/// The document of a tour (or of its failure), `studies` holding every
/// requested branch's pose choice (no trials).
pub fn document(
    names: &SceneNames,
    options: &StudyOptions,
    seed: u64,
    studies: &[BranchStudy],
    tour: &Result<Tour, TourFailure>,
    compute_time_ms: f64,
) -> TourDoc {
    let robot = names.robot;
    let study = |id: u32| studies.iter().find(|s| s.branch == id).expect("studied");
    let unreachable = studies
        .iter()
        .filter(|s| !s.reachable)
        .map(|s| UnreachableDoc {
            branch: s.branch,
            reason: unreachable_reason(s, names).unwrap_or_default(),
            pose: pose_doc(s, names),
            goal_checks: goal_docs(s, names),
        })
        .collect();
    let mut doc = TourDoc {
        schema: SCHEMA.into(),
        robot: robot.name.clone(),
        scene: names.orchard.name.clone(),
        seed,
        home_name: options.home.0.clone(),
        home: options.home.1,
        dwell_s: names.orchard.dwell,
        success: false,
        reason: None,
        order: Vec::new(),
        cuts: Vec::new(),
        unreachable,
        legs: Vec::new(),
        total_move_time_s: None,
        one_by_one_move_time_s: None,
        transits_planned: 0,
        transits_via_home: 0,
        path_length_mm: None,
        min_clearance_mm: None,
        compute_time_ms,
        configurations: 0,
        joint_path: Vec::new(),
        tcp_path_mm: Vec::new(),
        trajectory: None,
    };
    let t = match tour {
        Ok(t) => t,
        Err(e) => {
            doc.reason = Some(e.to_string());
            return doc;
        }
    };
    doc.success = true;
    doc.order = t.cuts.iter().map(|c| c.branch).collect();
    doc.cuts = t
        .cuts
        .iter()
        .map(|c| CutDoc {
            branch: c.branch,
            target_mm: mm3(&study(c.branch).target),
            pose: pose_doc(study(c.branch), names),
            retreat_mm: c.approach.retreat() * 1000.0,
            insertion_time_s: c.insertion_time,
            pre_cut_index: c.pre_cut_index,
            cut_index: c.cut_index,
        })
        .collect();
    // A leg ends at the next cut's pre-cut pose (or home, the last index);
    // it starts where the previous cut's retreat ended (or home, 0).
    let mut start = 0;
    for (k, leg) in t.legs.iter().enumerate() {
        let end = t.cuts.get(k).map_or(t.path.len() - 1, |c| c.pre_cut_index);
        doc.legs.push(LegDoc {
            from: place(leg.from),
            to: place(leg.to),
            move_time_s: leg.time,
            path_length_mm: leg.length * 1000.0,
            start_index: start,
            end_index: end,
            via_home: leg.via_home,
        });
        if let Some(c) = t.cuts.get(k) {
            start = 2 * c.cut_index - c.pre_cut_index;
        }
    }
    doc.total_move_time_s = Some(t.total_time);
    doc.one_by_one_move_time_s = Some(t.one_by_one_time);
    doc.transits_planned = t.transits_planned;
    doc.configurations = t.configurations;
    doc.transits_via_home = t.via_home;
    for (id, e) in &t.no_transit {
        let s = study(*id);
        doc.unreachable.push(UnreachableDoc {
            branch: *id,
            reason: format!("no motion from home to its pre-cut pose: {e}"),
            pose: pose_doc(s, names),
            goal_checks: goal_docs(s, names),
        });
    }
    doc.path_length_mm = Some(t.path_length * 1000.0);
    doc.min_clearance_mm = Some(t.min_clearance * 1000.0);
    let space = ArmSpace::new(robot, names.orchard.obstacles(), None, 0.0);
    let stops: Vec<(usize, f64)> = t
        .cuts
        .iter()
        .map(|c| (c.cut_index, names.orchard.dwell))
        .collect();
    doc.trajectory = Some(TrajectoryDoc::of(&time_with_stops(&space, &t.path, &stops)));
    doc.joint_path = t.path.clone();
    doc.tcp_path_mm = t
        .path
        .iter()
        .map(|q| mm3(&robot.tcp_pose(q).translation.vector))
        .collect();
    doc
}

/// The human summary of a tour.
pub fn table(doc: &TourDoc) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} in {} from home {:?}: seed {}; move = transit + insertion, {} s cut, retreat (s)",
        doc.robot, doc.scene, doc.home_name, doc.seed, doc.dwell_s
    );
    for u in &doc.unreachable {
        let _ = writeln!(t, "branch {:<3} left out: {}", u.branch, u.reason);
    }
    if !doc.success {
        let _ = writeln!(
            t,
            "no tour: {}",
            doc.reason.as_deref().unwrap_or("no transit")
        );
        return t;
    }
    let _ = writeln!(
        t,
        "{:<4}{:<20}{:>10}{:>10}{:>14}{:>12}   cutting pose",
        "#", "leg", "transit s", "path mm", "insertion s", "retreat mm"
    );
    for (k, leg) in doc.legs.iter().enumerate() {
        let route = format!("{} → {}", leg.from, leg.to);
        let _ = write!(
            t,
            "{:<4}{:<20}{:>10.2}{:>10.0}",
            k + 1,
            route,
            leg.move_time_s,
            leg.path_length_mm
        );
        match doc.cuts.get(k) {
            Some(c) => {
                let pose = c.pose.used.as_ref().map_or(String::new(), |u| {
                    format!("elevation {:.1}°, roll {:.1}°", u.elevation_deg, u.roll_deg)
                });
                let _ = writeln!(
                    t,
                    "{:>14.2}{:>12.0}   {pose}",
                    c.insertion_time_s, c.retreat_mm
                );
            }
            None => {
                let _ = writeln!(t);
            }
        }
    }
    let (total, each) = (
        doc.total_move_time_s.unwrap_or(f64::NAN),
        doc.one_by_one_move_time_s.unwrap_or(f64::NAN),
    );
    let _ = writeln!(
        t,
        "{} cuts in the order {:?}: {:.2} s in one tour (TCP path {:.0} mm, clearance ≥ {:.1} mm), \
         against {:.2} s home → cut → home for each in turn ({:.0}% less); {} transits planned \
         ({} between cuts through home) in {:.0} ms",
        doc.cuts.len(),
        doc.order,
        total,
        doc.path_length_mm.unwrap_or(f64::NAN),
        doc.min_clearance_mm.unwrap_or(f64::NAN),
        each,
        100.0 * (1.0 - total / each),
        doc.transits_planned,
        doc.transits_via_home,
        doc.compute_time_ms
    );
    t
}
