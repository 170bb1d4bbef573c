//! Cutting poses: how the shear meets a branch, and the straight insertion
//! that brings the branch into the jaws through their mouth.
//!
//! The *jaw frame* of a cutting pose has its x axis along the branch axis,
//! its z axis along the approach (the direction the cutter moves in to cut),
//! and its origin on the branch axis at the target. The cutter's flange
//! takes the jaw frame's orientation, and is placed so that the target sits
//! in the middle of the jaws' slot, `depth` behind the mouth (the front face
//! of the cutter box).
//!
//! * The *ideal* pose (the paper's "perpendicular to the branch in the
//!   horizontal plane"): approach horizontal and perpendicular to the
//!   branch, pointing away from the robot base (`side = "away"`; `"towards"`
//!   reverses it); blade plane (jaw y–z) perpendicular to the branch, jaw y
//!   upwards (x along the branch, whichever way makes y point up).
//! * `elevation` φ turns the approach about the branch axis: φ > 0 points it
//!   upwards (the cutter comes from below), φ = 0 is the ideal pose. Every
//!   such approach is perpendicular to the branch, so the branch still lies
//!   across the slot.
//! * `roll` turns the cutter about the approach (the branch then crosses
//!   the slot obliquely; the blades bound how far).
//!
//! The *pre-cut* pose is the cutting pose backed off along the approach by a
//! retreat `s`; the insertion is the straight Cartesian line from it to the
//! cut, followed by IK at steps of at most [`INSERTION_STEP`] and certified
//! motion by motion (see [`approach_line`]). A cutting pose is *feasible*
//! when some IK solution of it is valid with the branch in the slot and its
//! insertion from the standard pre-cut pose is certified.

use std::f64::consts::PI;

use kinoplan_geom::{ObstacleId, Vec3};
use kinoplan_plan::arm::space::Blocker;
use kinoplan_plan::arm::{ArmSpace, Certificate};
use kinoplan_ur5::ik::{displacement, nearest_representative};
use kinoplan_ur5::{BranchFailure, IkBranch, Joints, Pose, Robot};
use nalgebra::{Matrix3, Rotation3, Translation3, Unit};

use crate::orchard::Branch;

/// Largest TCP step between the IK points of an insertion, m.
pub const INSERTION_STEP: f64 = 0.005;

/// Largest joint change allowed between consecutive IK points of an
/// insertion, rad: more means IK jumped to another branch (a singularity).
pub const INSERTION_JOINT_JUMP: f64 = 0.2;

/// Which way the ideal approach points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Away from the robot base (approach · target_xy > 0), the paper's.
    Away,
    /// Towards the robot base.
    Towards,
}

impl Side {
    /// The name used in scene files and documents.
    pub fn name(self) -> &'static str {
        match self {
            Side::Away => "away",
            Side::Towards => "towards",
        }
    }

    /// Parse a name.
    pub fn from_name(s: &str) -> Option<Self> {
        [Side::Away, Side::Towards]
            .into_iter()
            .find(|x| x.name() == s)
    }
}

/// The angles of a cutting pose relative to the ideal one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseAngles {
    /// φ: the approach turned about the branch axis, rad (> 0: upwards).
    pub elevation: f64,
    /// The cutter turned about the approach, rad.
    pub roll: f64,
    /// Which way the ideal approach points.
    pub side: Side,
}

/// A cutting pose on one branch.
#[derive(Debug, Clone, PartialEq)]
pub struct CutPose {
    /// Its angles.
    pub angles: PoseAngles,
    /// The jaw frame's orientation (x along the branch, z the approach).
    pub rotation: Rotation3<f64>,
    /// The cut point on the branch axis, m.
    pub target: Vec3,
    /// Depth of the cut point behind the jaws' mouth, m.
    pub depth: f64,
}

impl CutPose {
    /// The cutting pose on `branch` with `angles`, the cut `depth` behind the
    /// mouth.
    pub fn new(branch: &Branch, angles: PoseAngles, depth: f64) -> Self {
        let d = branch.cylinder.b - branch.cylinder.a;
        let u = d.normalize();
        let h = Vec3::new(d.x, d.y, 0.0).normalize();
        let mut approach = Vec3::z().cross(&h);
        let away = approach.dot(&Vec3::new(branch.target.x, branch.target.y, 0.0)) >= 0.0;
        if away != (angles.side == Side::Away) {
            approach = -approach;
        }
        // x along the branch, signed so that y = z × x points up: the blade
        // plane's "up" is the world's, whichever way the branch runs.
        let mut x = u;
        let mut y = approach.cross(&x);
        if y.z < 0.0 {
            x = -x;
            y = -y;
        }
        let ideal = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, approach]));
        // φ > 0 points the approach upwards: about x, z turns towards −y
        // for a positive angle, so turn by −φ (y is up at the ideal pose).
        let turn = |axis: Vec3, a: f64| Rotation3::from_axis_angle(&Unit::new_normalize(axis), a);
        let rotation = ideal * turn(Vec3::x(), -angles.elevation) * turn(Vec3::z(), angles.roll);
        Self {
            angles,
            rotation,
            target: branch.target,
            depth,
        }
    }

    /// The approach (jaw z axis): the direction the cutter moves to cut.
    pub fn approach(&self) -> Vec3 {
        self.rotation.matrix().column(2).into_owned()
    }

    /// The flange pose of the cut backed off by `retreat` along the approach:
    /// the branch axis `depth` behind the centre of the jaws' mouth.
    pub fn flange_pose(&self, robot: &Robot, retreat: f64) -> Pose {
        let c = &robot.collision;
        let mouth = c.tool_center + Vec3::z() * c.tool_half_extents.z;
        let cut_in_flange = mouth - Vec3::z() * self.depth;
        let origin = self.target - self.approach() * retreat - self.rotation * cut_in_flange;
        Pose::from_parts(Translation3::from(origin), self.rotation)
    }

    /// The TCP pose of [`Self::flange_pose`].
    pub fn tcp_pose(&self, robot: &Robot, retreat: f64) -> Pose {
        self.flange_pose(robot, retreat) * robot.tcp
    }

    /// The whole cutter box at the cut (base frame, m): fixed by the pose
    /// alone, whatever the arm's configuration, so an obstacle it meets
    /// blocks the pose for every IK solution and every arm model.
    pub fn cutter_box(&self, robot: &Robot) -> kinoplan_geom::shapes::Obb {
        let f = self.flange_pose(robot, 0.0);
        let c = &robot.collision;
        kinoplan_geom::shapes::Obb {
            center: (f * nalgebra::Point3::from(c.tool_center)).coords,
            rotation: *f.rotation.matrix(),
            half_extents: c.tool_half_extents,
        }
    }
}

/// The angle `a` wrapped to (−π, π], rad.
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}

/// The smallest retreat at which the whole jaw box clears the branch by
/// `margin`: the cut depth, the branch radius and the margin (the branch
/// leaves through the mouth along the approach), and 1 mm more so that
/// rounding never decides.
pub fn min_retreat(pose: &CutPose, branch: &Branch, margin: f64) -> f64 {
    pose.depth + branch.cylinder.radius + margin + 0.001
}

/// Why one IK solution of a cutting pose cannot be used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalBlock {
    /// Inverse kinematics has no solution on this branch.
    Ik(BranchFailure),
    /// The cut configuration is not valid (the branch in the slot).
    Config(Blocker),
    /// The insertion to the cut cannot be followed or certified.
    Insertion(InsertionFailure),
}

/// Why the insertion for one IK solution cannot be used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InsertionFailure {
    /// IK has no solution, continuing from the cut, this far back.
    NoIk {
        /// Retreat, m.
        retreat: f64,
    },
    /// IK jumped to another solution branch this far back (a singularity
    /// on the line).
    Jump {
        /// Retreat, m.
        retreat: f64,
    },
    /// The configuration or the motion this far back is not valid.
    Blocked {
        /// Retreat, m.
        retreat: f64,
        /// What blocks it (for a motion: its far end).
        blocker: Option<Blocker>,
    },
}

/// The line of configurations along the approach, from the cut outward, each
/// consecutive pair a certified motion: up to the smallest retreat with the
/// branch in the jaws' slot, beyond with the branch an obstacle for every part.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproachLine {
    /// Retreat (m) and configuration, from the cut (index 0) outward.
    pub points: Vec<(f64, Joints)>,
    /// The index of the standard pre-cut pose.
    pub standard: usize,
    /// The index of the first pose (at or beyond the smallest retreat) that
    /// keeps the optimiser's clearance (and its aim), if the line reaches one.
    pub clear: Option<usize>,
    /// The smallest retreat (the insertion's end in the cut space), m.
    pub smallest_retreat: f64,
}

impl ApproachLine {
    /// The largest clearance to the obstacles other than the branch
    /// (`clear`'s, the optimiser's space) among the poses at or beyond the
    /// smallest retreat, m, and its retreat, m (the first of equal ones;
    /// −∞ at the smallest retreat when there is none). Measured when asked:
    /// only a line without a clear pose needs it, to say how near it came.
    pub fn best_clearance(&self, clear: &ArmSpace) -> (f64, f64) {
        let s_min = self.smallest_retreat;
        let mut best = (f64::NEG_INFINITY, s_min);
        for (s, q) in &self.points {
            if *s >= s_min - 1e-12 {
                let c = clear.clearance_to_others(q, f64::INFINITY);
                if c > best.0 {
                    best = (c, *s);
                }
            }
        }
        best
    }

    /// The insertion from point `from` (a pre-cut pose) to the cut.
    pub fn insertion(&self, from: usize) -> Vec<Joints> {
        self.points[..=from].iter().rev().map(|p| p.1).collect()
    }
}

/// The spaces a cut is checked in.
#[derive(Debug)]
pub struct CutSpaces<'a> {
    /// The branch may sit in the jaws' slot (the insertion and the cut).
    pub cut: ArmSpace<'a>,
    /// The branch is an obstacle for every part (the way to the pre-cut pose).
    pub approach: ArmSpace<'a>,
    /// As `approach`, the other obstacles kept at the optimiser's clearance.
    pub clear: ArmSpace<'a>,
}

/// What is needed to evaluate cutting poses on one branch.
#[derive(Debug)]
pub struct CutContext<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The branch.
    pub branch: &'a Branch,
    /// The spaces.
    pub spaces: CutSpaces<'a>,
    /// Configurations are taken as the representatives nearest this (home).
    pub home: Joints,
    /// The standard retreat of the pre-cut pose (at least the smallest), m.
    pub standard_retreat: f64,
    /// How far back the approach line is followed for the optimiser's
    /// clearance, m.
    pub max_retreat: f64,
    /// The clear pre-cut pose keeps this much more than the optimiser's
    /// clearance (its constraints' aim, so that they can hold next to it), m.
    pub clear_slack: f64,
}

/// Follow the approach line of `pose` outward from the cut configuration
/// `cut` by IK (each step the solution nearest the previous one, at most
/// [`INSERTION_STEP`] of TCP travel, no jump larger than
/// [`INSERTION_JOINT_JUMP`]), certifying every motion: in the cut space up to
/// the smallest retreat, in the approach space beyond. Fails when the line
/// cannot reach the standard pre-cut pose; beyond it, the line stops where
/// it is blocked or at the maximum retreat.
pub fn approach_line(
    ctx: &CutContext,
    pose: &CutPose,
    cut: &Joints,
) -> Result<ApproachLine, InsertionFailure> {
    let robot = ctx.robot;
    let sp = &ctx.spaces;
    let s_min = min_retreat(pose, ctx.branch, sp.cut.margin);
    let s_std = ctx.standard_retreat.max(s_min);
    let s_max = ctx.max_retreat.max(s_std);
    // Retreats: even steps, with the smallest and the standard one exactly.
    let mut grid: Vec<f64> = (1..)
        .map(|k| k as f64 * INSERTION_STEP)
        .take_while(|&s| s < s_max)
        .chain([s_min, s_std, s_max])
        .collect();
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let mut points = vec![(0.0, *cut)];
    let mut standard = None;
    let mut clear = None;
    // The last point's certificate, and whether it is the cut space's.
    let mut last: Option<(bool, Certificate)> = None;
    for &s in &grid {
        let (_, from) = *points.last().expect("non-empty");
        let q = match robot.ik_flange_nearest(&pose.flange_pose(robot, s), from[5], &from) {
            Some(q) if displacement(&q, &from) <= INSERTION_JOINT_JUMP => Ok(q),
            Some(_) => Err(InsertionFailure::Jump { retreat: s }),
            None => Err(InsertionFailure::NoIk { retreat: s }),
        };
        let in_cut = s <= s_min + 1e-12;
        let space = if in_cut { &sp.cut } else { &sp.approach };
        let step = q.and_then(|q| {
            let cf = match last {
                Some((k, c)) if k == in_cut => c,
                _ => space.certificate(&from, robot.motion_bound(&from, &q)),
            };
            match space.certify_step(&from, &cf, &q) {
                Some(c) => {
                    last = Some((in_cut, c));
                    Ok(q)
                }
                None => Err(InsertionFailure::Blocked {
                    retreat: s,
                    blocker: space.blocker(&q),
                }),
            }
        });
        let q = match step {
            Ok(q) => q,
            Err(e) if standard.is_none() => return Err(e),
            Err(_) => break,
        };
        if (s - s_min).abs() < 1e-12 && !sp.approach.is_valid(&q) {
            return Err(InsertionFailure::Blocked {
                retreat: s,
                blocker: sp.approach.blocker(&q),
            });
        }
        points.push((s, q));
        // Whether the slack reaches `clear_slack` only: the value capped
        // just above it (exact below the cap, so the same answer).
        if s >= s_min - 1e-12
            && clear.is_none()
            && sp.clear.certificate_value(&q, ctx.clear_slack + 1e-3) >= ctx.clear_slack
        {
            clear = Some(points.len() - 1);
        }
        if (s - s_std).abs() < 1e-12 {
            standard = Some(points.len() - 1);
        }
        if standard.is_some() && clear.is_some() {
            break;
        }
    }
    Ok(ApproachLine {
        standard: standard.expect("the line reached the standard retreat"),
        points,
        clear,
        smallest_retreat: s_min,
    })
}

/// One IK solution of a cutting pose and what, if anything, rules it out.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalCheck {
    /// The IK branch (shoulder ± wrist ± elbow ±).
    pub ik_branch: IkBranch,
    /// The cut configuration, if IK gave one.
    pub joints: Option<Joints>,
    /// Why it cannot be used.
    pub blocked: Option<GoalBlock>,
}

/// A usable IK solution of a cutting pose: the cut configuration and its
/// certified approach line.
#[derive(Debug, Clone, PartialEq)]
pub struct Approach {
    /// The IK branch.
    pub ik_branch: IkBranch,
    /// The configuration at the cut.
    pub cut: Joints,
    /// The approach line from it.
    pub line: ApproachLine,
}

impl Approach {
    /// The index on the line of the pre-cut pose every method plans to: the
    /// nearest that keeps the optimiser's clearance, else the standard one.
    pub fn pre_cut_index(&self) -> usize {
        self.line.clear.unwrap_or(self.line.standard)
    }

    /// The pre-cut configuration every method plans to.
    pub fn pre_cut(&self) -> Joints {
        self.line.points[self.pre_cut_index()].1
    }

    /// Its retreat, m.
    pub fn retreat(&self) -> f64 {
        self.line.points[self.pre_cut_index()].0
    }

    /// This approach with every configuration turned by whole turns so that
    /// its pre-cut pose is `q`, when `q` is the same configuration as the
    /// pre-cut pose up to 2π per joint and every turned configuration is
    /// within `limits`. The arm is in the same place at each point, and each
    /// motion between points is the same, so everything proved of the
    /// approach holds for it.
    pub fn turned_to(&self, q: &Joints, limits: &[(f64, f64); 6]) -> Option<Approach> {
        let p = self.pre_cut();
        let mut turns = [0.0; 6];
        for i in 0..6 {
            let k = ((q[i] - p[i]) / std::f64::consts::TAU).round();
            if (q[i] - p[i] - k * std::f64::consts::TAU).abs() > 1e-9 {
                return None;
            }
            turns[i] = k * std::f64::consts::TAU;
        }
        let turn = |c: &Joints| -> Option<Joints> {
            let t: Joints = std::array::from_fn(|i| c[i] + turns[i]);
            t.iter()
                .zip(limits)
                .all(|(v, (lo, hi))| *v >= *lo && *v <= *hi)
                .then_some(t)
        };
        let mut out = self.clone();
        out.cut = turn(&self.cut)?;
        for point in &mut out.line.points {
            point.1 = turn(&point.1)?;
        }
        // Exactly `q` at the pre-cut pose.
        let i = out.pre_cut_index();
        out.line.points[i].1 = *q;
        Some(out)
    }

    /// The limits, rad, within which a representative of the pre-cut pose
    /// (the same configuration up to 2π per joint) can be
    /// [`turned_to`](Self::turned_to): turned by k·2π, joint i of the cut
    /// and of every line point stays within `limits[i]` exactly when the
    /// representative lies within the i-th pair (up to rounding at its
    /// ends). Each holds the pre-cut pose itself when the approach is
    /// within `limits`.
    pub fn representative_limits(&self, limits: &[(f64, f64); 6]) -> [(f64, f64); 6] {
        let p = self.pre_cut();
        std::array::from_fn(|i| {
            let values =
                std::iter::once(self.cut[i]).chain(self.line.points.iter().map(|x| x.1[i]));
            let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
            (limits[i].0 + (p[i] - lo), limits[i].1 + (p[i] - hi))
        })
    }

    /// The pre-cut configuration that keeps the optimiser's clearance.
    pub fn clear_pre_cut(&self) -> Option<Joints> {
        self.line.clear.map(|i| self.line.points[i].1)
    }
}

/// The cutter box of a cutting pose too near an obstacle other than the
/// branch being cut. The box is fixed by the pose alone, whatever the
/// arm's configuration, so this rules out every IK solution (and every arm
/// model): the pose itself is blocked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutterBlock {
    /// The obstacle.
    pub obstacle: ObstacleId,
    /// The box's signed distance to it, m (negative: inside it).
    pub distance: f64,
    /// What every part must keep from it in the cut space, m.
    pub margin: f64,
}

/// A cutting pose evaluated: every IK solution checked, the usable ones with
/// their approach lines.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseEval {
    /// The pose.
    pub pose: CutPose,
    /// The cutter box's own obstacle, when the pose alone is blocked.
    pub cutter: Option<CutterBlock>,
    /// Every IK branch and what rules it out.
    pub checks: Vec<GoalCheck>,
    /// The usable ones.
    pub approaches: Vec<Approach>,
    /// The IK branch home lies on.
    pub home_branch: Option<IkBranch>,
}

impl PoseEval {
    /// Is the pose reachable: some IK solution valid at the cut with a
    /// certified insertion from the standard pre-cut pose?
    pub fn feasible(&self) -> bool {
        !self.approaches.is_empty()
    }

    /// Can every method use the pose: is it reachable, and does some approach
    /// line reach a pre-cut pose with the optimiser's clearance, on the IK
    /// branch `home_branch` (the paper's RRT follows IK continuously from
    /// home, so it stays on home's branch)?
    pub fn usable_by_all(&self) -> bool {
        self.approaches
            .iter()
            .any(|a| a.line.clear.is_some() && Some(a.ik_branch) == self.home_branch)
    }

    fn meets(&self, level: Feasibility) -> bool {
        match level {
            Feasibility::AllMethods => self.usable_by_all(),
            Feasibility::Reachable => self.feasible(),
        }
    }
}

/// Evaluate the cutting pose with `angles` on the context's branch.
pub fn evaluate_pose(ctx: &CutContext, depth: f64, angles: PoseAngles) -> PoseEval {
    let pose = CutPose::new(ctx.branch, angles, depth);
    let robot = ctx.robot;
    let mut checks = Vec::new();
    let mut approaches: Vec<Approach> = Vec::new();
    for (b, res) in cut_configurations(ctx, &pose) {
        let (joints, blocked) = match res {
            Err(e) => (None, Some(GoalBlock::Ik(e))),
            Ok(q) => match usable_line(ctx, &pose, &q) {
                Err(block) => (Some(q), Some(block)),
                Ok(line) => {
                    if !approaches.iter().any(|a| displacement(&a.cut, &q) < 1e-9) {
                        approaches.push(Approach {
                            ik_branch: b,
                            cut: q,
                            line,
                        });
                    }
                    (Some(q), None)
                }
            },
        };
        checks.push(GoalCheck {
            ik_branch: b,
            joints,
            blocked,
        });
    }
    PoseEval {
        cutter: cutter_block(ctx, &pose),
        pose,
        checks,
        approaches,
        home_branch: robot.ik_branch_of(&ctx.home),
    }
}

/// The approach line of the cut configuration `q` of `pose`, if `q` is
/// valid in the cut space and its insertion is certified; else what rules
/// it out.
fn usable_line(ctx: &CutContext, pose: &CutPose, q: &Joints) -> Result<ApproachLine, GoalBlock> {
    match ctx.spaces.cut.blocker(q) {
        Some(bl) => Err(GoalBlock::Config(bl)),
        None => approach_line(ctx, pose, q).map_err(GoalBlock::Insertion),
    }
}

/// The cut configuration of each IK branch of `pose` (each the 2π
/// representative nearest home), in [`IkBranch::all`]'s order, as
/// [`evaluate_pose`] checks them.
fn cut_configurations(
    ctx: &CutContext,
    pose: &CutPose,
) -> [(IkBranch, Result<Joints, BranchFailure>); 8] {
    let robot = ctx.robot;
    let ik = robot.ik_flange(&pose.flange_pose(robot, 0.0), ctx.home[5]);
    let branches = IkBranch::all();
    std::array::from_fn(|k| {
        let q = ik.branches[k]
            .map(|q| nearest_representative(&q, &ctx.home, &robot.limits).unwrap_or(q));
        (branches[k], q)
    })
}

/// Does the cutting pose with `angles` meet `level`? The same answer as
/// [`evaluate_pose`] gives ([`PoseEval::usable_by_all`] for
/// [`Feasibility::AllMethods`], [`PoseEval::feasible`] for
/// [`Feasibility::Reachable`]), from only the IK
/// solutions that decide it: for [`Feasibility::Reachable`] the solutions in
/// order until one has a certified insertion; for
/// [`Feasibility::AllMethods`] the solution on home's IK branch alone
/// (whose approach line must reach the optimiser's clearance), unless an
/// earlier solution is the same configuration (within 1e-9 rad, where
/// [`evaluate_pose`] keeps the earlier one's approach under the earlier
/// branch), when the whole evaluation decides. What the pose search asks of
/// every pose it tries but the one it chooses; `approach_line` is most of a
/// pose's cost.
pub fn pose_meets(ctx: &CutContext, depth: f64, angles: PoseAngles, level: Feasibility) -> bool {
    let pose = CutPose::new(ctx.branch, angles, depth);
    let cuts = cut_configurations(ctx, &pose);
    let line = |q: &Joints| usable_line(ctx, &pose, q).ok();
    match level {
        Feasibility::Reachable => cuts
            .iter()
            .any(|(_, q)| q.as_ref().is_ok_and(|q| line(q).is_some())),
        Feasibility::AllMethods => {
            let Some(home) = ctx.robot.ik_branch_of(&ctx.home) else {
                return false;
            };
            let Some(k) = cuts.iter().position(|(b, _)| *b == home) else {
                return false;
            };
            let Ok(q) = cuts[k].1 else {
                return false;
            };
            if cuts[..k]
                .iter()
                .any(|(_, p)| p.as_ref().is_ok_and(|p| displacement(p, &q) < 1e-9))
            {
                return evaluate_pose(ctx, depth, angles).meets(level);
            }
            line(&q).is_some_and(|l| l.clear.is_some())
        }
    }
}

/// The cutter box's own obstacle in `pose` ([`CutterBlock`]): the nearest
/// obstacle other than the branch, when the whole box (tool body and
/// jaws) comes nearer it than the cut space lets any part. Only a box
/// short of that margin by more than 1 nm counts, so that the rounding of
/// the flange pose an IK solution reproduces cannot decide.
fn cutter_block(ctx: &CutContext, pose: &CutPose) -> Option<CutterBlock> {
    let space = &ctx.spaces.cut;
    let margin = space.others_margin();
    let near =
        space
            .obstacles
            .obb_clearance_below(&pose.cutter_box(ctx.robot), margin, space.target);
    near.obstacle
        .filter(|_| near.distance < margin - 1e-9)
        .map(|obstacle| CutterBlock {
            obstacle,
            distance: near.distance,
            margin,
        })
}

/// What a pose must allow to be chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feasibility {
    /// Every method: a valid cut, a certified insertion, and an approach line
    /// that reaches the optimiser's clearance.
    AllMethods,
    /// A valid cut and a certified insertion (the optimiser then cannot run).
    Reachable,
}

/// One pose tried by the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Its angles.
    pub angles: PoseAngles,
    /// Whether it met the level searched for when it was tried.
    pub met: bool,
}

/// The result of a cutting-pose search.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSearch {
    /// What the chosen pose allows (`None` when no pose was chosen).
    pub feasibility: Option<Feasibility>,
    /// The pose asked for (the ideal one by default), evaluated.
    pub requested: PoseEval,
    /// The pose used: the requested one when feasible, otherwise the
    /// feasible pose nearest to it; `None` when none is.
    pub chosen: Option<PoseEval>,
    /// Every pose tried, in order.
    pub candidates: Vec<Candidate>,
}

/// How the cutting pose is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseMode {
    /// The pose asked for, or none (the paper's strict setting).
    Ideal,
    /// The pose asked for when feasible; otherwise the feasible pose nearest
    /// to it: smallest |Δφ|, then smallest |Δroll|.
    Search,
}

impl PoseMode {
    /// The name used on command lines and in documents.
    pub fn name(self) -> &'static str {
        match self {
            PoseMode::Ideal => "ideal",
            PoseMode::Search => "search",
        }
    }

    /// Parse a name.
    pub fn from_name(s: &str) -> Option<Self> {
        [PoseMode::Ideal, PoseMode::Search]
            .into_iter()
            .find(|m| m.name() == s)
    }
}

/// Choose the cutting pose on the context's branch.
///
/// With [`PoseMode::Ideal`] the `requested` pose is used if it is reachable.
/// With [`PoseMode::Search`], the requested pose is used when every method
/// can use it ([`Feasibility::AllMethods`]); otherwise a scan outward from
/// it — elevation steps of `search.step` both ways and, at each, rolls up
/// to `search.max_roll` — takes the first level with such a pose and refines
/// it by bisection (within `search.tolerance`) towards the last level
/// without: the pose with the smallest |Δφ| to that tolerance, then the
/// smallest |Δroll|. When no pose serves every method, the same scan looks
/// for a merely reachable one ([`Feasibility::Reachable`]).
pub fn search_pose(
    ctx: &CutContext,
    depth: f64,
    requested: PoseAngles,
    mode: PoseMode,
    search: &crate::orchard::SearchSettings,
) -> PoseSearch {
    let first = evaluate_pose(ctx, depth, requested);
    let mut candidates = vec![Candidate {
        angles: requested,
        met: first.meets(Feasibility::AllMethods),
    }];
    let done = |chosen: Option<(Feasibility, PoseEval)>, first: PoseEval, candidates| {
        // With every method served, all plan to the clear pre-cut pose (one
        // TCP pose): drop the IK solutions whose line does not reach it.
        let chosen = chosen.map(|(l, mut e)| {
            if l == Feasibility::AllMethods {
                e.approaches.retain(|a| a.line.clear.is_some());
            }
            (l, e)
        });
        let (feasibility, chosen) = chosen.unzip();
        PoseSearch {
            feasibility,
            requested: first,
            chosen,
            candidates,
        }
    };
    if mode == PoseMode::Ideal {
        let chosen = [Feasibility::AllMethods, Feasibility::Reachable]
            .into_iter()
            .find(|&l| first.meets(l))
            .map(|l| (l, first.clone()));
        return done(chosen, first, candidates);
    }
    if first.meets(Feasibility::AllMethods) {
        let chosen = Some((Feasibility::AllMethods, first.clone()));
        return done(chosen, first, candidates);
    }
    let at = |dphi: f64, droll: f64| PoseAngles {
        elevation: wrap(requested.elevation + dphi),
        roll: requested.roll + droll,
        side: requested.side,
    };
    let rolls = search.rolls();
    let levels = search.levels();
    for level in [Feasibility::AllMethods, Feasibility::Reachable] {
        if level == Feasibility::Reachable && first.meets(level) {
            let chosen = Some((level, first.clone()));
            return done(chosen, first, candidates);
        }
        // Each pose tried is only decided (`pose_meets`); the chosen one is
        // evaluated whole at the end.
        let mut meets = |angles: PoseAngles| {
            let met = pose_meets(ctx, depth, angles, level);
            candidates.push(Candidate { angles, met });
            met
        };
        for step in 1..=levels {
            let dphi = step as f64 * search.step;
            let mut found: Option<(f64, f64, PoseAngles)> = None;
            for &droll in &rolls {
                for sign in [1.0, -1.0] {
                    let angles = at(sign * dphi, droll);
                    if !meets(angles) {
                        continue;
                    }
                    // Refine towards the previous level, where nothing met it.
                    let (mut lo, mut hi, mut best) =
                        ((step - 1) as f64 * search.step, dphi, angles);
                    while hi - lo > search.tolerance {
                        let mid = 0.5 * (lo + hi);
                        if !(lo < mid && mid < hi) {
                            // Adjacent floats: nothing left to bisect.
                            break;
                        }
                        let m = at(sign * mid, droll);
                        if meets(m) {
                            hi = mid;
                            best = m;
                        } else {
                            lo = mid;
                        }
                    }
                    // The smallest |Δφ|, then the smallest |Δroll| (the order
                    // of `rolls`), then the positive side.
                    if found.as_ref().is_none_or(|f| {
                        hi < f.0 - 1e-12 || (hi < f.0 + 1e-12 && droll.abs() < f.1.abs() - 1e-12)
                    }) {
                        found = Some((hi, droll, best));
                    }
                }
            }
            if let Some((_, _, angles)) = found {
                let e = evaluate_pose(ctx, depth, angles);
                debug_assert!(e.meets(level), "pose_meets decided as the evaluation");
                return done(Some((level, e)), first, candidates);
            }
        }
    }
    done(None, first, candidates)
}

/// Does the branch's axis extend beyond the jaws on both sides along x at
/// the cut (so that it can only enter the slot through the mouth)? The
/// distance from the target to each end of the branch, along the axis,
/// against the jaws' half width and the margin.
pub fn branch_spans_jaws(robot: &Robot, branch: &Branch, margin: f64) -> bool {
    let c = &branch.cylinder;
    let half_width = robot.collision.tool_half_extents.x + margin;
    (branch.target - c.a).norm() > half_width && (c.b - branch.target).norm() > half_width
}
