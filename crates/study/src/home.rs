//! The reconstruction of the pruning paper's home configuration, which the
//! paper does not give (its figures only show the arm there).
//!
//! What the paper does say, and what a home must be to be used at all, are
//! turned into criteria ([`HomeCriteria`]); a grid of TCP positions and tool
//! directions under the tree ([`HomeGrid`]) is solved by closed-form IK, every
//! solution is assessed, and the candidates are ranked by their smallest
//! margin to the criteria. `cargo xtask home` runs the search and prints the
//! best candidates; the shipped `[homes] reconstructed` of
//! `configs/orchard.toml` is the best of the IK branch shoulder− wrist−
//! elbow− rounded to 0.1° (a test checks that it still is).

use kinoplan_geom::Vec3;
use kinoplan_plan::arm::ArmSpace;
use kinoplan_ur5::{IkBranch, Joints, Pose, Robot};
use nalgebra::{Matrix3, Rotation3, Translation3};

use crate::orchard::Orchard;

/// What a home must satisfy. Lengths in m.
#[derive(Debug, Clone, PartialEq)]
pub struct HomeCriteria {
    /// The smallest distance from every part to the tree: the optimiser's
    /// 60 mm and the 5 mm contact margin.
    pub min_clearance: f64,
    /// The smallest distance between the self-collision pairs.
    pub min_self_clearance: f64,
    /// Every part's lowest point above the base's mounting plane, z = 0.
    pub min_height: f64,
    /// |sin θ5| and |sin θ3| at least this (away from the wrist and elbow
    /// singularities).
    pub min_sin: f64,
    /// The wrist (the origin of DH frame 4, on joint 5's axis) at least this
    /// far from the base axis (away from the shoulder singularity).
    pub min_wrist_radius: f64,
    /// The paper's smoothed path lengths to the cuts of branches 2 and 6
    /// (257 and 382 mm): the TCP's straight-line distance to each cut must be
    /// shorter, or no planner could match the paper's lengths.
    pub paper_smoothed: [(u32, f64); 2],
    /// The branch the paper calls the farthest of its three (6), and the
    /// others (2 and 8): it must be farther from the TCP than both.
    pub farthest: (u32, [u32; 2]),
    /// The IK branch (`None`: any).
    pub ik_branch: Option<IkBranch>,
}

impl Default for HomeCriteria {
    fn default() -> Self {
        Self {
            min_clearance: 0.065,
            min_self_clearance: 0.02,
            min_height: 0.0,
            min_sin: 0.5,
            min_wrist_radius: 0.25,
            paper_smoothed: [(2, 0.257), (6, 0.382)],
            farthest: (6, [2, 8]),
            ik_branch: Some(IkBranch {
                shoulder_plus: false,
                wrist_plus: false,
                elbow_plus: false,
            }),
        }
    }
}

/// The grid searched: TCP positions (m) and tool directions.
#[derive(Debug, Clone, PartialEq)]
pub struct HomeGrid {
    /// x: first, step, count.
    pub x: (f64, f64, usize),
    /// y: first, step, count.
    pub y: (f64, f64, usize),
    /// z: first, step, count.
    pub z: (f64, f64, usize),
    /// Tool z axis turned about the vertical from +y (towards the tree),
    /// degrees.
    pub yaw_deg: Vec<f64>,
    /// Tool z axis raised from horizontal, degrees.
    pub pitch_deg: Vec<f64>,
}

impl Default for HomeGrid {
    /// Under and in front of the tree, between the robot and the trunk:
    /// x −450…−162 mm (12 mm), y 100…337.5 mm (12.5 mm), z 300…615 mm
    /// (15 mm); the tool pointing into the tree within ±90° of yaw and ±45°
    /// of pitch.
    fn default() -> Self {
        Self {
            x: (-0.45, 0.012, 25),
            y: (0.10, 0.0125, 20),
            z: (0.30, 0.015, 22),
            yaw_deg: vec![-90.0, -60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0, 90.0],
            pitch_deg: vec![-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0],
        }
    }
}

/// A configuration that meets the criteria, and by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct HomeCandidate {
    /// The configuration, rad.
    pub q: Joints,
    /// Its IK branch.
    pub ik_branch: Option<IkBranch>,
    /// The smallest margin: of the distances to the cuts below the paper's
    /// lengths, of the farthest cut over the others, and of half the
    /// clearance over the optimiser's 60 mm, m.
    pub score: f64,
    /// TCP position, m.
    pub tcp: Vec3,
    /// Straight-line TCP distances to the cuts of branches 2, 6 and 8, m.
    pub to_cuts: [(u32, f64); 3],
    /// Distance to the tree, m.
    pub clearance: f64,
    /// Self-clearance, m.
    pub self_clearance: f64,
    /// |sin θ5|.
    pub sin5: f64,
}

/// Why a configuration is not a home.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HomeReject {
    /// Too close to the tree.
    #[error("{0:.4} m from the tree")]
    Clearance(f64),
    /// Too close to itself.
    #[error("self-clearance {0:.4} m")]
    SelfClearance(f64),
    /// A part below the mounting plane.
    #[error("a part reaches z = {0:.4} m")]
    Low(f64),
    /// Near a wrist or elbow singularity.
    #[error("|sin θ5| = {sin5:.3}, |sin θ3| = {sin3:.3}")]
    Singular {
        /// |sin θ5|.
        sin5: f64,
        /// |sin θ3|.
        sin3: f64,
    },
    /// Near the shoulder singularity.
    #[error("the wrist is {0:.4} m from the base axis")]
    Shoulder(f64),
    /// On another IK branch.
    #[error("on the IK branch {0}")]
    IkBranch(String),
    /// A distance criterion fails (its margin, m).
    #[error("the distances to the cuts miss the paper's by {0:.4} m")]
    Distances(f64),
}

/// Assess `q` as a home.
pub fn assess(
    robot: &Robot,
    scene: &Orchard,
    criteria: &HomeCriteria,
    q: &Joints,
) -> Result<HomeCandidate, HomeReject> {
    let tcp = robot.tcp_pose(q).translation.vector;
    let to = |id: u32| {
        scene
            .branch(id)
            .map_or(f64::NAN, |b| (tcp - b.target).norm())
    };
    let mut margin = f64::INFINITY;
    for (id, len) in criteria.paper_smoothed {
        margin = margin.min(len - to(id));
    }
    let (far, others) = criteria.farthest;
    for o in others {
        margin = margin.min(to(far) - to(o));
    }
    if margin.is_nan() || margin < 0.0 {
        return Err(HomeReject::Distances(margin));
    }
    let ik_branch = robot.ik_branch_of(q);
    if let Some(want) = criteria.ik_branch
        && ik_branch != Some(want)
    {
        return Err(HomeReject::IkBranch(
            ik_branch.map_or("none (singular)".into(), |b| b.label()),
        ));
    }
    let space = ArmSpace::new(robot, scene.obstacles(), None, 0.0);
    let clearance = space.obstacle_clearance(q, f64::INFINITY);
    if clearance < criteria.min_clearance {
        return Err(HomeReject::Clearance(clearance));
    }
    let self_clearance = robot.self_clearance(q).distance;
    if self_clearance < criteria.min_self_clearance {
        return Err(HomeReject::SelfClearance(self_clearance));
    }
    let low = robot
        .geometry(q)
        .capsules
        .iter()
        .skip(1)
        .map(|c| c.a.z.min(c.b.z) - c.radius)
        .fold(f64::INFINITY, f64::min);
    if low < criteria.min_height {
        return Err(HomeReject::Low(low));
    }
    let (sin5, sin3) = (q[4].sin().abs(), q[2].sin().abs());
    if sin5 < criteria.min_sin || sin3 < criteria.min_sin {
        return Err(HomeReject::Singular { sin5, sin3 });
    }
    let wrist = robot.dh.frames(q)[4].translation.vector;
    let radius = wrist.x.hypot(wrist.y);
    if radius < criteria.min_wrist_radius {
        return Err(HomeReject::Shoulder(radius));
    }
    let ids = [criteria.paper_smoothed[0].0, far, others[1]];
    Ok(HomeCandidate {
        q: *q,
        ik_branch,
        score: margin.min((clearance - 0.06) * 0.5),
        tcp,
        to_cuts: ids.map(|id| (id, to(id))),
        clearance,
        self_clearance,
        sin5,
    })
}

/// The TCP pose at `p` with the tool z axis turned `yaw` about the vertical
/// from +y and raised by `pitch` (rad), tool y as near the vertical as that
/// allows.
fn grid_pose(p: Vec3, yaw: f64, pitch: f64) -> Pose {
    let a = Vec3::new(
        -yaw.sin() * pitch.cos(),
        yaw.cos() * pitch.cos(),
        pitch.sin(),
    );
    let x = Vec3::z().cross(&a).normalize();
    let y = a.cross(&x);
    Pose::from_parts(
        Translation3::from(p),
        Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, a])),
    )
}

/// Every IK solution of every grid pose that meets `criteria`, best first
/// (ties in the order generated: x, y, z, yaw, pitch, IK branch).
pub fn search(
    robot: &Robot,
    scene: &Orchard,
    criteria: &HomeCriteria,
    grid: &HomeGrid,
) -> Vec<HomeCandidate> {
    let mut out = Vec::new();
    for xi in 0..grid.x.2 {
        for yi in 0..grid.y.2 {
            for zi in 0..grid.z.2 {
                let p = Vec3::new(
                    grid.x.0 + grid.x.1 * xi as f64,
                    grid.y.0 + grid.y.1 * yi as f64,
                    grid.z.0 + grid.z.1 * zi as f64,
                );
                for yaw in &grid.yaw_deg {
                    for pitch in &grid.pitch_deg {
                        let pose = grid_pose(p, yaw.to_radians(), pitch.to_radians());
                        for q in robot.ik_tcp(&pose, 0.0).solutions() {
                            if let Ok(c) = assess(robot, scene, criteria, &q) {
                                out.push(c);
                            }
                        }
                    }
                }
            }
        }
    }
    out.sort_by(|a, b| b.score.total_cmp(&a.score));
    out
}

/// `q` in degrees rounded to 0.1°, as `[homes]` writes it.
pub fn rounded_degrees(q: &Joints) -> [f64; 6] {
    q.map(|x| (x.to_degrees() * 10.0).round() / 10.0)
}
