//! What `planarm export` proves of a document before it writes a trajectory
//! for a robot: the trajectory is the document's joint path, and that path
//! passes the same dense re-check as the end-to-end tests and the Monte Carlo
//! study ([`kinoplan_study::verify`]) in the scene and robot given: every
//! millimetre of arm motion within the joint limits, free of self-collision,
//! no part in any obstacle, the branch being cut touched only through the
//! jaws' mouth during the straight insertion, and each retreat the insertion
//! run backwards. The trajectory's times are derived again from the
//! robot's limits: each motion takes at least the cubic's least time under
//! the joint and tool speed limits ([`segment_time`]), every point is at
//! rest (the cubic's contract, and what the ROS export writes as
//! velocities), and each cut's stop lasts the scene's dwell. A document
//! edited by hand, written by another tool or
//! planned in another scene is refused before it reaches a controller (as
//! `planfw export` refuses a plan that is not flyable).
//!
//! The checks read the documents as JSON values rather than as their types,
//! so that a document written by an earlier version (fields added since
//! absent) is checked, and every problem is named by its field.

use anyhow::{Result, anyhow, bail};
use kinoplan_plan::arm::ArmSpace;
use kinoplan_plan::arm::trajectory::segment_time;
use kinoplan_study::cut::CutPose;
use kinoplan_study::orchard::Orchard;
use kinoplan_study::verify::{check_cut, check_transit};
use kinoplan_ur5::{Joints, Robot};
use serde_json::Value;

use crate::armdoc::{AnglesDoc, TrajectoryDoc};

/// The scene and robot a document is checked in.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The robot (its joint limits and collision model).
    pub robot: &'a Robot,
    /// The orchard (the branches and the trunk, the cutting poses).
    pub orchard: &'a Orchard,
}

impl Scene<'_> {
    /// Refuse a document planned for another scene or robot, by the names
    /// it records (`scene`, `robot`).
    pub fn check_names(&self, doc: &Value) -> Result<()> {
        let named = |key: &str| doc.get(key).and_then(Value::as_str).unwrap_or("?");
        let (scene, robot) = (named("scene"), named("robot"));
        if scene != self.orchard.name {
            bail!(
                "scene: the document was planned in {scene:?}, the scene given is {:?} \
                 (choose it with --scene)",
                self.orchard.name
            );
        }
        if robot != self.robot.name {
            bail!(
                "robot: the document was planned for {robot:?}, the robot given is {:?} \
                 (choose it with --robot)",
                self.robot.name
            );
        }
        Ok(())
    }

    /// Check one method's path of a prune document: `branch` is the
    /// branch's entry, `method` the method's, `trajectory` its
    /// `trajectory` as read. Its `joint_path` runs home → pre-cut pose
    /// (`pre_cut_index`) → cut and back the same way, the trajectory times
    /// exactly that path, and its times are within the robot's limits
    /// (checked after the path, so that an edited path is named as such).
    pub fn check_prune_method(
        &self,
        branch: &Value,
        method: &Value,
        trajectory: &TrajectoryDoc,
    ) -> Result<()> {
        let path = self.joint_path(method)?;
        same_path(trajectory, &path)?;
        if path.len() < 3 || path.len() % 2 == 0 {
            bail!(
                "joint_path: {} configurations, not out to the cut and back the same way",
                path.len()
            );
        }
        let cut = path.len() / 2;
        back_the_way_it_came(&path, 0, cut)?;
        let id = branch_id(branch)?;
        let pose = self.pose_used(id, &branch["pose"])?;
        let pre = index(method, "pre_cut_index")?;
        if pre >= cut {
            bail!("pre_cut_index: {pre} is not before the cut (configuration {cut})");
        }
        check_cut(
            self.robot,
            self.orchard,
            id,
            &pose,
            &path[..=cut],
            pre,
            None,
        )
        .map_err(|e| anyhow!("branch {id}: {e}"))?;
        self.check_times(trajectory, &[cut])
    }

    /// Check a tour document: its legs and cuts tile `joint_path` from home
    /// to home; each leg with the insertion after it passes the cut's
    /// re-check, each retreat is its insertion reversed, the last leg
    /// (home) the transit re-check; and its `trajectory` times exactly that
    /// path within the robot's limits (`trajectory`, the document's as
    /// read).
    pub fn check_tour(&self, doc: &Value, trajectory: &TrajectoryDoc) -> Result<()> {
        let path = self.joint_path(doc)?;
        same_path(trajectory, &path)?;
        let list = |key: &str| {
            doc.get(key)
                .and_then(Value::as_array)
                .ok_or_else(|| anyhow!("{key}: missing (not a list)"))
        };
        let (cuts, legs) = (list("cuts")?, list("legs")?);
        if legs.len() != cuts.len() + 1 {
            bail!(
                "legs: {} for {} cuts (one to each cut and one home)",
                legs.len(),
                cuts.len()
            );
        }
        let mut start = 0;
        // The cuts' configurations, where the arm must stop (each checked
        // to lie on the path as its leg is).
        let mut stops = Vec::with_capacity(cuts.len());
        for (k, leg) in legs.iter().enumerate() {
            if index(leg, "start_index")? != start {
                bail!("legs[{k}].start_index: not where the path was (configuration {start})");
            }
            let Some(c) = cuts.get(k) else {
                if path.len().checked_sub(1) != Some(index(leg, "end_index")?)
                    || start >= path.len()
                {
                    bail!("legs[{k}]: the last leg does not end the path");
                }
                check_transit(self.robot, self.orchard, &path[start..])
                    .map_err(|e| anyhow!("legs[{k}] (home): {e}"))?;
                return self.check_times(trajectory, &stops);
            };
            let id = branch_id(c)?;
            let (pre, cut) = (index(c, "pre_cut_index")?, index(c, "cut_index")?);
            if index(leg, "end_index")? != pre || !(start <= pre && pre < cut) {
                bail!("cuts[{k}]: the leg does not end at its pre-cut pose before the cut");
            }
            if cut >= path.len() || 2 * cut - pre >= path.len() {
                bail!("cuts[{k}]: the retreat runs past the end of joint_path");
            }
            back_the_way_it_came(&path, pre, cut)?;
            let pose = self.pose_used(id, &c["pose"])?;
            check_cut(
                self.robot,
                self.orchard,
                id,
                &pose,
                &path[start..=cut],
                pre - start,
                None,
            )
            .map_err(|e| anyhow!("legs[{k}] and the cut of branch {id}: {e}"))?;
            stops.push(cut);
            start = 2 * cut - pre;
        }
        bail!("legs: none (a tour has one to each cut and one home)")
    }

    /// The trajectory's times, `trajectory` being the path already checked
    /// by [`same_path`]: non-decreasing from a start at or after 0; each
    /// motion at least as long as [`segment_time`] under this robot's
    /// limits (less a nanosecond per second and a nanosecond for the
    /// rounding of the cumulative times); every velocity zero; and the
    /// arm at rest for at least the scene's dwell at each configuration of
    /// `cuts` (indices into the path).
    fn check_times(&self, trajectory: &TrajectoryDoc, cuts: &[usize]) -> Result<()> {
        let points = &trajectory.points;
        if let Some(k) = points.iter().position(|p| p.velocities != [0.0; 6]) {
            bail!(
                "trajectory.points[{k}].velocities: not zero (every motion is a cubic that \
                 starts and ends at rest)"
            );
        }
        match points.first() {
            Some(p) if p.t_s >= 0.0 => {}
            Some(_) => bail!("trajectory.points[0].t_s: before the start (negative)"),
            None => bail!("trajectory: no points"),
        }
        let space = ArmSpace::new(self.robot, self.orchard.obstacles(), None, 0.0);
        // Time at rest at each configuration of the path.
        let mut rest = vec![0.0; points.len()];
        let mut at = 0;
        for (k, w) in points.windows(2).enumerate() {
            let dt = w[1].t_s - w[0].t_s;
            if dt.is_nan() || dt < 0.0 {
                bail!(
                    "trajectory.points[{}].t_s: {} s, before the point before it",
                    k + 1,
                    kinoplan_config::show(w[1].t_s)
                );
            }
            if w[1].positions == w[0].positions {
                rest[at] += dt;
                continue;
            }
            let least = segment_time(&space, &w[0].positions, &w[1].positions);
            if dt < least * (1.0 - 1e-9) - 1e-9 {
                bail!(
                    "trajectory.points[{}].t_s: motion {at} takes {dt:.6} s, faster than the \
                     robot's joint and tool speed limits allow ({least:.6} s at least)",
                    k + 1
                );
            }
            at += 1;
        }
        let dwell = self.orchard.dwell;
        for &c in cuts {
            if rest[c] < dwell * (1.0 - 1e-9) {
                bail!(
                    "trajectory: the stop at the cut (configuration {c}) lasts {:.6} s, shorter \
                     than the scene's dwell of {dwell:.6} s",
                    rest[c]
                );
            }
        }
        Ok(())
    }

    /// The document's `joint_path`, each configuration within the robot's
    /// joint limits (so that the re-check's walk, a state per millimetre of
    /// arm motion, is bounded).
    fn joint_path(&self, v: &Value) -> Result<Vec<Joints>> {
        let path: Vec<Joints> = serde_json::from_value(v["joint_path"].clone())
            .map_err(|_| anyhow!("joint_path: not a list of six-number configurations"))?;
        if let Some(k) = path.iter().position(|q| !self.robot.within_limits(q)) {
            bail!("joint_path: configuration {k} is outside the robot's joint limits");
        }
        Ok(path)
    }

    /// The cutting pose `pose.used` names for branch `id`.
    fn pose_used(&self, id: u32, pose: &Value) -> Result<CutPose> {
        let used: AnglesDoc = serde_json::from_value(pose["used"].clone()).map_err(|_| {
            anyhow!("pose.used: not a pose's angles (elevation_deg, roll_deg, side)")
        })?;
        let angles = used
            .angles()
            .ok_or_else(|| anyhow!("pose.used.side: not \"away\" or \"towards\""))?;
        let branch = self
            .orchard
            .branch(id)
            .ok_or_else(|| anyhow!("branch: the scene has no branch {id}"))?;
        Ok(self.orchard.cutting_pose_at(branch, angles))
    }
}

/// The trajectory's positions, each stop (a point listed twice in a row)
/// once, must be `path` exactly: what is exported is what is checked.
fn same_path(trajectory: &TrajectoryDoc, path: &[Joints]) -> Result<()> {
    let mut positions: Vec<&Joints> = Vec::with_capacity(trajectory.points.len());
    for p in &trajectory.points {
        if positions.last() != Some(&&p.positions) {
            positions.push(&p.positions);
        }
    }
    match positions.iter().zip(path).position(|(a, b)| *a != b) {
        Some(k) => bail!(
            "trajectory: its configuration {k} is not joint_path's (the path checked is not \
             the one that would be exported)"
        ),
        None if positions.len() != path.len() => bail!(
            "trajectory: {} configurations against joint_path's {}",
            positions.len(),
            path.len()
        ),
        None => Ok(()),
    }
}

/// The retreat from the cut at `cut` back to the pre-cut pose at `pre` is
/// the insertion reversed.
fn back_the_way_it_came(path: &[Joints], pre: usize, cut: usize) -> Result<()> {
    match (0..=cut - pre).find(|&i| path[cut + i] != path[cut - i]) {
        Some(i) => bail!(
            "joint_path: configuration {} is not {}'s: the way out is not the way in",
            cut + i,
            cut - i
        ),
        None => Ok(()),
    }
}

fn branch_id(v: &Value) -> Result<u32> {
    v["branch"]
        .as_u64()
        .and_then(|b| u32::try_from(b).ok())
        .ok_or_else(|| anyhow!("branch: missing (not a branch number)"))
}

fn index(v: &Value, key: &str) -> Result<usize> {
    v[key]
        .as_u64()
        .and_then(|i| usize::try_from(i).ok())
        .ok_or_else(|| anyhow!("{key}: missing (not an index)"))
}
