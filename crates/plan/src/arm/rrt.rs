//! The pruning paper's RRT (its §3.1 and Table 3): a tree over the TCP
//! position with step ρ.
//!
//! The root is the home configuration. Each iteration samples a TCP position
//! (the target with probability `goal_bias`, otherwise uniformly in a box),
//! steps ρ from the nearest node's TCP towards it, and solves IK for the new
//! position, taking the solution nearest to the parent's configuration (the
//! paper's minimum joint displacement). The node is kept when that
//! configuration is valid and the joint-space motion from the parent is
//! proved collision-free ([`ArmSpace::edge_is_valid`]). A node within
//! `goal_threshold` of the target tries the goal configurations, nearest
//! first; the first proved motion ends the search.
//!
//! The paper samples TCP coordinates and checks the whole arm; it does not
//! say which tool orientation the nodes take on the way (only that the
//! target's orientation and approach are the same across methods). Two
//! readings, [`Orientation`]: the tool *interpolates* from home's orientation
//! to the cutting orientation by the node's progress towards the target (the
//! default: the arm can turn the tool on the way), or *holds* the cutting
//! orientation from home on (the stricter reading, which cannot reach a cut
//! whose orientation is far from home's).

use kinoplan_geom::{Aabb, Vec3};
use kinoplan_ur5::ik::{displacement, nearest_representative};
use kinoplan_ur5::{Joints, Pose};
use nalgebra::{Rotation3, Translation3, UnitQuaternion};
use rand::{Rng, RngExt};

use crate::arm::smooth::MeasuredPath;
use crate::arm::{ArmSpace, Certificate};
use crate::nn::KdTree;
use crate::sampling::uniform_in_box;
use crate::tree::to_root;
use crate::{Budget, PlanError, PlanResult, PlanStats, Termination};

/// Settings of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct RrtSettings {
    /// ρ, the TCP step, m.
    pub step: f64,
    /// Distance to the target at which a node tries the goals, m.
    pub goal_threshold: f64,
    /// Probability of sampling the target.
    pub goal_bias: f64,
    /// Iteration budget.
    pub max_iterations: usize,
    /// Where TCP positions are sampled.
    pub sample_box: Aabb,
    /// Which tool orientation a node takes.
    pub orientation: Orientation,
}

/// The tool orientation of the RRT's nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// From home's orientation to the cutting orientation, spherically
    /// interpolated by the node's progress λ = 1 − |p − target| / |home − target|
    /// (clamped to [0, 1]).
    Interpolate,
    /// The cutting orientation at every node.
    Hold,
}

impl Orientation {
    /// The name used in scene files and documents.
    pub fn name(self) -> &'static str {
        match self {
            Orientation::Interpolate => "interpolate",
            Orientation::Hold => "hold",
        }
    }

    /// Parse a name.
    pub fn from_name(s: &str) -> Option<Self> {
        [Orientation::Interpolate, Orientation::Hold]
            .into_iter()
            .find(|o| o.name() == s)
    }
}

struct Node {
    tcp: Vec3,
    q: Joints,
    cert: Certificate,
    parent: Option<usize>,
}

/// Plan from `home` to one of `goals` (configurations whose TCP is at
/// `target` with orientation `cutting`). The path runs home → a goal, in the
/// representative of it (the same configuration up to 2π per joint, within
/// the limits) nearest the tree node that reaches it. It comes twice: in the
/// result, and as its cost measured it (each waypoint's TCP position and
/// each motion's TCP length), for node elimination to go on from
/// ([`crate::arm::smooth::node_elimination_measured`]).
#[allow(clippy::too_many_arguments)]
pub fn solve<R: Rng + ?Sized>(
    space: &ArmSpace,
    home: &Joints,
    cutting: &Rotation3<f64>,
    target: &Vec3,
    goals: &[Joints],
    settings: &RrtSettings,
    rng: &mut R,
    term: &Termination,
) -> Result<(PlanResult<Joints>, MeasuredPath), PlanError> {
    let limits = vec![space.robot.limits; goals.len()];
    solve_within(
        space, home, cutting, target, goals, &limits, settings, rng, term,
    )
}

/// [`solve`], each goal's representatives kept within its own limits
/// (`goal_limits[k]` for `goals[k]`, rad, within the robot's, and holding
/// the goal itself): a caller that turns more than the goal along with it
/// (the study turns a pre-cut pose's whole insertion by the same whole
/// turns) narrows them so that what it turns stays within the robot's
/// limits.
#[allow(clippy::too_many_arguments)]
pub fn solve_within<R: Rng + ?Sized>(
    space: &ArmSpace,
    home: &Joints,
    cutting: &Rotation3<f64>,
    target: &Vec3,
    goals: &[Joints],
    goal_limits: &[[(f64, f64); 6]],
    settings: &RrtSettings,
    rng: &mut R,
    term: &Termination,
) -> Result<(PlanResult<Joints>, MeasuredPath), PlanError> {
    assert_eq!(goal_limits.len(), goals.len(), "one set of limits per goal");
    let robot = space.robot;
    let home_cert = space.check_query(home, goals)?;
    let mut nodes = vec![Node {
        tcp: space.tcp(home),
        q: *home,
        cert: home_cert,
        parent: None,
    }];
    let mut kd = KdTree::<3>::new();
    kd.insert(nodes[0].tcp.into(), 0);
    let mut stats = PlanStats::default();
    let b = &settings.sample_box;
    let home_pose = robot.tcp_pose(home);
    let from = UnitQuaternion::from_rotation_matrix(&home_pose.rotation);
    // The relative rotation home → cutting as an axis and angle (defined at
    // 180° too, unlike slerp): the node turns by λ of it.
    let relative = (from.inverse() * UnitQuaternion::from_rotation_matrix(cutting)).axis_angle();
    let span = (home_pose.translation.vector - target).norm();
    let orientation_at = |p: &Vec3| -> Rotation3<f64> {
        match settings.orientation {
            Orientation::Hold => *cutting,
            Orientation::Interpolate => {
                let lambda = if span > 0.0 {
                    (1.0 - (p - target).norm() / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                match relative {
                    Some((axis, angle)) => (from
                        * UnitQuaternion::from_axis_angle(&axis, lambda * angle))
                    .to_rotation_matrix(),
                    None => *cutting,
                }
            }
        }
    };
    // A goal is met in whichever of its representatives (the same
    // configuration up to 2π per joint, within its limits) is nearest the
    // node: IK followed continuously from home may arrive with a wrist
    // turned by a whole turn from the goal's own values.
    let try_goals = |nodes: &Vec<Node>, i: usize| -> Option<Joints> {
        let n = &nodes[i];
        let mut order: Vec<Joints> = goals
            .iter()
            .zip(goal_limits)
            .map(|(g, limits)| nearest_representative(g, &n.q, limits).unwrap_or(*g))
            .collect();
        order.sort_by(|x, y| displacement(x, &n.q).total_cmp(&displacement(y, &n.q)));
        order.into_iter().find(|g| space.edge_is_valid(&n.q, g))
    };
    // The home configuration may already see a goal.
    if (nodes[0].tcp - target).norm() <= settings.goal_threshold
        && let Some(g) = try_goals(&nodes, 0)
    {
        return Ok(finish(space, &nodes, 0, g, stats, term));
    }
    while stats.iterations < settings.max_iterations {
        if stats.iterations % 32 == 0 && term.expired() {
            stats.elapsed = term.elapsed();
            stats.nodes = nodes.len();
            return Err(PlanError::NoPath {
                budget: term.budget(),
                stats,
            });
        }
        stats.iterations += 1;
        let x = if rng.random::<f64>() < settings.goal_bias {
            *target
        } else {
            uniform_in_box(b, rng)
        };
        let Some((near, _)) = kd.nearest(&x.into()) else {
            break;
        };
        let near = near as usize;
        let d = x - nodes[near].tcp;
        let dist = d.norm();
        if dist < 1e-9 {
            continue;
        }
        let p = nodes[near].tcp + d * (settings.step.min(dist) / dist);
        let pose = Pose::from_parts(Translation3::from(p), orientation_at(&p));
        let parent_q = nodes[near].q;
        let Some(q) = robot.ik_tcp_nearest(&pose, parent_q[5], &parent_q) else {
            continue;
        };
        let bound = robot.motion_bound(&parent_q, &q);
        let Some(c) = space.valid_certificate(&q, bound) else {
            continue;
        };
        if !space.edge_is_valid_from(&parent_q, &q, &nodes[near].cert, &c) {
            continue;
        }
        let i = nodes.len();
        nodes.push(Node {
            tcp: p,
            q,
            cert: c,
            parent: Some(near),
        });
        kd.insert(p.into(), i as u32);
        stats.nodes = nodes.len();
        if (p - target).norm() <= settings.goal_threshold
            && let Some(g) = try_goals(&nodes, i)
        {
            return Ok(finish(space, &nodes, i, g, stats, term));
        }
    }
    stats.elapsed = term.elapsed();
    stats.nodes = nodes.len();
    Err(PlanError::NoPath {
        budget: Budget::Iterations(settings.max_iterations),
        stats,
    })
}

fn finish(
    space: &ArmSpace,
    nodes: &[Node],
    last: usize,
    goal: Joints,
    mut stats: PlanStats,
    term: &Termination,
) -> (PlanResult<Joints>, MeasuredPath) {
    let mut path: Vec<Joints> = to_root(last, |k| nodes[k].parent)
        .into_iter()
        .rev()
        .map(|k| nodes[k].q)
        .collect();
    path.push(goal);
    stats.nodes = nodes.len();
    let measured = MeasuredPath::new(space, path);
    stats.elapsed = term.elapsed();
    let result = PlanResult {
        cost: measured.length(),
        path: measured.path().to_vec(),
        stats,
    };
    (result, measured)
}
