//! An independent, dense re-check of a planned cut: the collision model
//! evaluated every millimetre of arm motion, phase by phase, instead of the
//! planners' certificates. The end-to-end tests and the Monte Carlo study
//! run it on every path they get.
//!
//! A path home → pre-cut pose → cut (the outbound half of a document's
//! `joint_path`) passes when:
//! * before the pre-cut pose the branch being cut is an obstacle for every
//!   part: nothing penetrates anything, and the branch's axis never meets
//!   the jaw box; for the optimiser, every state keeps the clearance from the
//!   other branches and the trunk;
//! * during the insertion the blades, the tool body and the links keep clear
//!   of the branch, and its axis meets the jaw box only through the mouth
//!   (+z) and the open ±x sides (or ends inside the box), never a blade face
//!   or the back;
//! * at the cut the flange is at the cutting pose and the branch's axis
//!   crosses the slot through its open ±x sides: from −x to +x, or through
//!   one side to the branch's end inside the slot (a stub shorter than the
//!   jaws are wide beyond the cut point, which the shears cut as well).
//!   Since the axis never met the jaw box before the insertion and met it
//!   only through the mouth and the sides during it, it can only have come
//!   in through the mouth.
//!
//! Each state's distances are asked for only below what decides it (below 0
//! for a penetration, below the clearance for the optimiser's): the
//! collision model's capped queries are exact below their cap, so every
//! verdict, and the distance a failure reports, is the uncapped query's.
//! [`check_cut`] measures every state (the end-to-end tests' reference);
//! [`check_cut_with`] and [`States::Proved`] (the Monte Carlo study's) decide
//! the same states with the same verdicts, measuring a state only where the
//! last measured one leaves no room.

use kinoplan_geom::Vec3;
use kinoplan_geom::shapes::{Obb, segment_box_gap};
use kinoplan_plan::arm::space::Contact;
use kinoplan_plan::arm::{ArmSpace, lerp};
use kinoplan_ur5::collision::ArmGeometry;
use kinoplan_ur5::fk::pose_error;
use kinoplan_ur5::{Joints, Robot};

use crate::cut::CutPose;
use crate::orchard::Orchard;

/// Largest arm motion between re-checked states, m.
pub const CHECK_STEP: f64 = 0.001;

/// A face of the jaw box (jaw-box coordinates).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Face {
    /// ±x: the open sides of the slot, where the branch passes through.
    Side,
    /// ±y: a blade.
    Blade,
    /// +z: the mouth.
    Mouth,
    /// −z: the back, against the tool body.
    Back,
    /// The axis ends inside the box (the branch's end lies in it).
    Inside,
}

/// Where the branch's axis meets the jaw box at `q`: `None` when it misses
/// it, else the faces through which the axis segment enters and leaves.
pub fn axis_faces(robot: &Robot, orchard: &Orchard, id: u32, q: &Joints) -> Option<[Face; 2]> {
    axis_faces_of(&robot.geometry(q), orchard, id)
}

/// [`axis_faces`] of the arm placed as `g`.
fn axis_faces_of(g: &ArmGeometry, orchard: &Orchard, id: u32) -> Option<[Face; 2]> {
    axis_faces_in(&g.jaws?, orchard, id)
}

/// The ends of branch `id`'s axis in the coordinates of the jaw box
/// `jaws` (its centre the origin, its edges along the axes).
fn axis_in(jaws: &Obb, orchard: &Orchard, id: u32) -> Option<(Vec3, Vec3)> {
    let cyl = orchard.branch(id)?.cylinder;
    let local = |p: &Vec3| jaws.rotation.transpose() * (p - jaws.center);
    Some((local(&cyl.a), local(&cyl.b)))
}

/// Does the branch's axis, meeting the jaws through `faces`, come in
/// other than through the mouth and the open sides (an end inside the box
/// crosses no face)?
fn wrong_faces(faces: &[Face; 2]) -> bool {
    faces
        .iter()
        .any(|x| !matches!(x, Face::Side | Face::Mouth | Face::Inside))
}

/// Does the branch's axis, meeting the jaws through `faces` at the cut,
/// cross the slot: through both open sides, or through one to the branch's
/// end inside the box?
fn spans_the_slot(faces: Option<[Face; 2]>) -> bool {
    matches!(
        faces,
        Some([Face::Side, Face::Side] | [Face::Side, Face::Inside] | [Face::Inside, Face::Side])
    )
}

/// [`axis_faces`] of the jaw box `jaws`.
fn axis_faces_in(jaws: &Obb, orchard: &Orchard, id: u32) -> Option<[Face; 2]> {
    let (a, b) = axis_in(jaws, orchard, id)?;
    let h = jaws.half_extents;
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..3 {
        if d[i].abs() < 1e-15 {
            if a[i].abs() > h[i] {
                return None;
            }
            continue;
        }
        let (mut lo, mut hi) = ((-h[i] - a[i]) / d[i], (h[i] - a[i]) / d[i]);
        if lo > hi {
            std::mem::swap(&mut lo, &mut hi);
        }
        t0 = t0.max(lo);
        t1 = t1.min(hi);
    }
    if t0 > t1 {
        return None;
    }
    let face = |t: f64| -> Face {
        if t <= 0.0 || t >= 1.0 {
            return Face::Inside;
        }
        let p = a + d * t;
        let on = |i: usize| (p[i].abs() - h[i]).abs() < 1e-9;
        if on(2) {
            if p.z > 0.0 { Face::Mouth } else { Face::Back }
        } else if on(1) {
            Face::Blade
        } else {
            Face::Side
        }
    };
    Some([face(t0), face(t1)])
}

/// What a re-check found wrong, and where (`index` is the motion).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckFailure {
    /// The path has no pre-cut pose before its end.
    #[error("the pre-cut index {0} is not before the cut")]
    PreCutIndex(usize),
    /// The last configuration is not at the cutting pose.
    #[error("the path ends {position:.2e} m, {rotation:.2e} rad from the cutting pose")]
    NotAtCut {
        /// Position error, m.
        position: f64,
        /// Rotation error, rad.
        rotation: f64,
    },
    /// At the cut the branch's axis does not cross the slot (through both
    /// open sides, or one to its end inside the box).
    #[error("at the cut the branch's axis meets the jaws through {0:?}")]
    NoSpan(Option<[Face; 2]>),
    /// A state outside the limits.
    #[error("motion {0}: outside the joint limits")]
    Limits(usize),
    /// A collision.
    #[error("motion {index}: collision ({distance:.6} m) {phase}")]
    Collision {
        /// The motion.
        index: usize,
        /// Signed distance, m.
        distance: f64,
        /// `before the insertion`, `in the insertion` or `in a transit`.
        phase: &'static str,
    },
    /// A self-collision.
    #[error("motion {0}: self-collision")]
    SelfCollision(usize),
    /// The branch in the jaws before the insertion.
    #[error("motion {0}: the branch is in the jaws before the insertion")]
    InJawsEarly(usize),
    /// The branch meets the jaws other than through the mouth.
    #[error("motion {index}: the branch meets the jaws through {faces:?}, not the mouth")]
    WrongFace {
        /// The motion.
        index: usize,
        /// The faces.
        faces: [Face; 2],
    },
    /// Less than the optimiser's clearance before the insertion.
    #[error("motion {index}: {clearance:.6} m from the other obstacles, less than {required} m")]
    Clearance {
        /// The motion.
        index: usize,
        /// Its clearance, m.
        clearance: f64,
        /// Required, m.
        required: f64,
    },
}

/// Do two parts of the arm placed as `g` penetrate each other (a
/// self-pair's distance below 0)?
fn self_penetrates(robot: &Robot, g: &ArmGeometry) -> bool {
    robot.collision.self_clearance_below(g, 0.0).distance < 0.0
}

/// Which states of a path a re-check measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum States {
    /// Every state, every millimetre of arm motion: the reference the
    /// end-to-end tests use.
    Every,
    /// The same states with the same verdicts, measured only where the last
    /// measured state no longer decides them. Between two consecutive states
    /// of a motion no point of the arm moves more than the motion's
    /// [`Robot::motion_bound`] divided by its number of steps (the bound the
    /// re-check's millimetre spacing rests on), so a distance to a fixed
    /// obstacle changes by at most that per state, and one between two parts
    /// of the arm by twice that. A state measured with every distance at
    /// least `room` beyond what decides it (twice `room` for the arm's own
    /// pairs) therefore decides their distances for the states after it, in
    /// its phase (before the insertion, or in it), until their steps sum to
    /// `room`; before the insertion the room is also at most the jaw box's
    /// distance from the branch's axis, so the axis stays out of the jaws.
    /// In the insertion the faces the axis crosses are found at every state.
    /// Each decided state passes as it would measured, and the first state
    /// that could fail is measured whole, so a failure is the one
    /// [`States::Every`] reports. The Monte Carlo study's re-check
    /// (`crates/study/tests/verify.rs` checks the two agree).
    Proved,
}

/// How far beyond what decides a state the proved re-check asks its
/// distances for, m: the most room one measurement can give the states
/// after it (a larger cap costs more per measurement and saves more of
/// them).
pub const PROVED_ROOM: f64 = 0.05;

/// Re-check `path` (home → pre-cut pose at `pre_cut_index` → cut) for
/// branch `id` cut at `pose`; `clearance`, when given, is required from the
/// other obstacles before the insertion (the optimiser's). Returns the
/// number of states checked. Every state is measured ([`States::Every`]).
pub fn check_cut(
    robot: &Robot,
    orchard: &Orchard,
    id: u32,
    pose: &CutPose,
    path: &[Joints],
    pre_cut_index: usize,
    clearance: Option<f64>,
) -> Result<usize, CheckFailure> {
    let cut = PlannedCut {
        id,
        pose,
        path,
        pre_cut_index,
        clearance,
    };
    check_cut_with(robot, orchard, &cut, States::Every).map(|c| c.states)
}

/// A planned cut, as [`check_cut`] takes it apart.
#[derive(Debug, Clone, Copy)]
pub struct PlannedCut<'a> {
    /// The branch.
    pub id: u32,
    /// Its cutting pose.
    pub pose: &'a CutPose,
    /// The path home → pre-cut pose → cut.
    pub path: &'a [Joints],
    /// The index of the pre-cut pose in `path`.
    pub pre_cut_index: usize,
    /// The clearance required from the other obstacles before the
    /// insertion (the optimiser's), m, if any.
    pub clearance: Option<f64>,
}

/// What a passed re-check went through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Checked {
    /// The states checked, every millimetre of arm motion.
    pub states: usize,
    /// Those whose distances were measured (all of them for
    /// [`States::Every`]).
    pub measured: usize,
}

/// [`check_cut`] of `cut`, measuring the states `states` says: the same
/// verdict and the same states either way.
pub fn check_cut_with(
    robot: &Robot,
    orchard: &Orchard,
    cut: &PlannedCut,
    states: States,
) -> Result<Checked, CheckFailure> {
    let &PlannedCut {
        id,
        pose,
        path,
        pre_cut_index,
        clearance,
    } = cut;
    let t = orchard.obstacle_index(id).expect("a branch of the scene");
    let approach =
        ArmSpace::new(robot, orchard.obstacles(), Some(t), 0.0).with_contact(Contact::Obstacle);
    let cut_space = ArmSpace::new(robot, orchard.obstacles(), Some(t), 0.0);
    let cut = path.len() - 1;
    if pre_cut_index >= cut {
        return Err(CheckFailure::PreCutIndex(pre_cut_index));
    }
    let (position, rotation) = pose_error(&robot.flange(&path[cut]), &pose.flange_pose(robot, 0.0));
    if position > 1e-9 || rotation > 1e-9 {
        return Err(CheckFailure::NotAtCut { position, rotation });
    }
    let span = axis_faces(robot, orchard, id, &path[cut]);
    if !spans_the_slot(span) {
        return Err(CheckFailure::NoSpan(span));
    }
    // How far the arm may still move with the distances of the last
    // measured state deciding them (States::Proved), m.
    let mut room = f64::NEG_INFINITY;
    // Ask the distances that far beyond what decides them.
    let extra = match states {
        States::Every => 0.0,
        States::Proved => PROVED_ROOM,
    };
    let mut measured = 0;
    let count = walk_states(robot, path, |s| {
        let State {
            index,
            first,
            step,
            q,
        } = s;
        let inserting = index >= pre_cut_index;
        if index == pre_cut_index && first {
            // Other spaces from here: the distances before say nothing.
            room = f64::NEG_INFINITY;
        }
        room -= step;
        if room >= 0.0 {
            // The distances are decided; the faces the branch's axis
            // crosses, in the insertion, are not (before it, the room
            // keeps the axis out of the jaw box).
            if inserting {
                let jaws = robot.collision.jaws_in(&robot.dh.frames(q)[6]);
                if let Some(f) = jaws.and_then(|b| axis_faces_in(&b, orchard, id))
                    && wrong_faces(&f)
                {
                    return Err(CheckFailure::WrongFace { index, faces: f });
                }
            }
            return Ok(());
        }
        measured += 1;
        // The arm's shapes once for every question of this state.
        let g = robot.geometry(q);
        let own = robot
            .collision
            .self_clearance_below(&g, 2.0 * extra)
            .distance;
        if own < 0.0 {
            return Err(CheckFailure::SelfCollision(index));
        }
        let faces = axis_faces_of(&g, orchard, id);
        let space = if inserting { &cut_space } else { &approach };
        let distance = space.obstacle_clearance_of(&g, extra);
        if distance < 0.0 {
            return Err(CheckFailure::Collision {
                index,
                distance,
                phase: if inserting {
                    "in the insertion"
                } else {
                    "before the insertion"
                },
            });
        }
        match (inserting, faces) {
            (false, Some(_)) => return Err(CheckFailure::InJawsEarly(index)),
            (true, Some(f)) if wrong_faces(&f) => {
                return Err(CheckFailure::WrongFace { index, faces: f });
            }
            _ => {}
        }
        let mut others = f64::INFINITY;
        if let (false, Some(required)) = (inserting, clearance) {
            let c = approach.clearance_to_others_of(&g, required + extra);
            if c < required - 1e-9 {
                return Err(CheckFailure::Clearance {
                    index,
                    clearance: c,
                    required,
                });
            }
            others = c - (required - 1e-9);
        }
        if extra > 0.0 {
            // Before the insertion the branch's axis keeps out of the
            // jaw box while the box moves less than their distance.
            let jaws = match g.jaws.filter(|_| !inserting) {
                Some(b) => axis_in(&b, orchard, id).map_or(f64::INFINITY, |(a, c)| {
                    segment_box_gap(&a, &c, &b.half_extents).unwrap_or(0.0)
                }),
                None => f64::INFINITY,
            };
            // Less a margin far beyond the rounding of the states and
            // of the distances.
            room = (own / 2.0).min(distance).min(others).min(jaws) - 1e-9;
        }
        Ok(())
    })?;
    Ok(Checked {
        states: count,
        measured,
    })
}

/// Re-check a transit (every branch and the trunk an obstacle for every
/// part, the jaws included): within the limits, no self-collision, no
/// penetration, every millimetre of arm motion. Returns the number of
/// states checked.
pub fn check_transit(
    robot: &Robot,
    orchard: &Orchard,
    path: &[Joints],
) -> Result<usize, CheckFailure> {
    let space = ArmSpace::new(robot, orchard.obstacles(), None, 0.0);
    walk_states(robot, path, |State { index, q, .. }| {
        let g = robot.geometry(q);
        if self_penetrates(robot, &g) {
            return Err(CheckFailure::SelfCollision(index));
        }
        let distance = space.obstacle_clearance_of(&g, 0.0);
        if distance < 0.0 {
            return Err(CheckFailure::Collision {
                index,
                distance,
                phase: "in a transit",
            });
        }
        Ok(())
    })
}

/// One state of a re-check's walk over a path ([`walk_states`]).
struct State<'q> {
    /// The motion it lies on (`path[index] → path[index + 1]`).
    index: usize,
    /// Is it the motion's first state (its start)?
    first: bool,
    /// The most any point of the arm moves from the state before it, m
    /// (for a motion's first state, from the last of the motion before:
    /// the same configuration but for rounding).
    step: f64,
    /// The configuration.
    q: &'q Joints,
}

/// Walk the states of `path` a re-check measures: every motion from its
/// start to its end in equal joint steps in which no point of the arm moves
/// more than [`CHECK_STEP`] (its [`Robot::motion_bound`] divided evenly),
/// both ends included. Each state is checked against the joint limits, then
/// given to `visit`; the first error ends the walk. Returns the number of
/// states walked.
fn walk_states(
    robot: &Robot,
    path: &[Joints],
    mut visit: impl FnMut(State) -> Result<(), CheckFailure>,
) -> Result<usize, CheckFailure> {
    let mut count = 0;
    for (index, w) in path.windows(2).enumerate() {
        let bound = robot.motion_bound(&w[0], &w[1]);
        let n = ((bound / CHECK_STEP).ceil() as usize).max(1);
        let step = bound / n as f64;
        for j in 0..=n {
            let q = lerp(&w[0], &w[1], j as f64 / n as f64);
            count += 1;
            if !robot.within_limits(&q) {
                return Err(CheckFailure::Limits(index));
            }
            visit(State {
                index,
                first: j == 0,
                step,
                q: &q,
            })?;
        }
    }
    Ok(count)
}
