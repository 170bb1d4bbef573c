//! The arm's space: the state validity checker and the certified motion
//! validator of a UR-structured arm among obstacles.
//!
//! A path is a list of configurations joined by straight joint-space motions.
//! [`ArmSpace::edge_is_valid`] *proves* such a motion collision-free: along
//! it no point of the arm moves farther than the robot's motion bound M, so
//! from the certificates c_a, c_b at the two ends (each a lower bound on how
//! far the arm may move before it could touch anything) the clearance
//! everywhere between is at least (c_a + c_b − M)/2; where that is below the
//! margin the motion is bisected, down to [`MAX_EDGE_DEPTH`] levels.
//!
//! Why a configuration is invalid is data ([`Blocker`]), rendered to words
//! only by the programs, through [`Blocker::display`] and a [`PartNames`].

use std::cell::RefCell;

use super::lerp;

use kinoplan_geom::{ObstacleId, ObstacleSet, Vec3};
use kinoplan_ur5::collision::ArmGeometry;
use kinoplan_ur5::{Body, Joints, Robot};

/// Bisection depth at which an edge still undecided is rejected.
pub const MAX_EDGE_DEPTH: usize = 24;

/// The arm among obstacles: validity of configurations and of motions.
///
/// Not `Sync`: it keeps one scratch buffer for the arm's world geometry.
#[derive(Debug)]
pub struct ArmSpace<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The obstacles.
    pub obstacles: &'a ObstacleSet,
    /// The obstacle the jaws may touch (the branch being cut).
    pub target: Option<usize>,
    /// Clearance every valid configuration keeps, m.
    pub margin: f64,
    scratch: RefCell<ArmGeometry>,
}

/// What the motion validator knows about one configuration: its certificate
/// value (see [`ArmSpace::certificate_value`]) and the arm's reach from each
/// joint axis there (see [`Robot::reach_at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate {
    /// How far every point of the arm may move before it could come within
    /// nothing of an obstacle or of another part (capped), m.
    pub value: f64,
    /// Reach from each joint axis, m.
    pub reach: [f64; 6],
}

impl<'a> ArmSpace<'a> {
    /// A space for `robot` among `obstacles`, the jaws ignoring `target`.
    pub fn new(
        robot: &'a Robot,
        obstacles: &'a ObstacleSet,
        target: Option<usize>,
        margin: f64,
    ) -> Self {
        Self {
            robot,
            obstacles,
            target,
            margin,
            scratch: RefCell::new(ArmGeometry::default()),
        }
    }

    /// The motion validator's certificate value at `q`, capped at `cap`: the
    /// smaller of the distance to the obstacles and half the self-clearance
    /// (both parts of a self-collision pair move, so their gap closes at up to
    /// twice the motion bound), or `cap` if both exceed it. A configuration is
    /// valid when its certificate value is at least the margin: at least
    /// `margin` from the obstacles and `2·margin` from itself.
    pub fn certificate_value(&self, q: &Joints, cap: f64) -> f64 {
        let mut g = self.scratch.borrow_mut();
        let c = &self.robot.collision;
        c.geometry_into(&self.robot.dh.frames(q), &mut g);
        let env = c
            .clearance_below(&g, self.obstacles, self.target, cap)
            .distance;
        let own = c.self_clearance_below(&g, 2.0 * env).distance / 2.0;
        env.min(own)
    }

    /// The common preconditions of a planning query: `home` valid and at least
    /// one goal. Returns home's certificate.
    pub(crate) fn check_query(
        &self,
        home: &Joints,
        goals: &[Joints],
    ) -> Result<Certificate, crate::PlanError> {
        let cert = self.certificate(home, f64::INFINITY);
        if cert.value < self.margin || !self.robot.within_limits(home) {
            return Err(crate::PlanError::InvalidStart {
                clearance: cert.value,
                required: self.margin,
            });
        }
        if goals.is_empty() {
            return Err(crate::PlanError::InfeasibleGoal(
                crate::GoalFailure::NoValidGoal,
            ));
        }
        Ok(cert)
    }

    /// The certificate at `q` capped at `cap`, with the arm's reach there.
    pub fn certificate(&self, q: &Joints, cap: f64) -> Certificate {
        let mut g = self.scratch.borrow_mut();
        let c = &self.robot.collision;
        let frames = self.robot.dh.frames(q);
        c.geometry_into(&frames, &mut g);
        let env = c
            .clearance_below(&g, self.obstacles, self.target, cap)
            .distance;
        let own = c.self_clearance_below(&g, 2.0 * env).distance / 2.0;
        Certificate {
            value: env.min(own),
            reach: self.robot.reach_at(&frames, &g),
        }
    }

    /// Upper bound on how far any point of the arm moves along the motion
    /// a → b, from what is known at both ends.
    pub fn motion_bound(&self, a: &Joints, b: &Joints, ca: &Certificate, cb: &Certificate) -> f64 {
        let ab: Joints = std::array::from_fn(|i| b[i] - a[i]);
        let ba: Joints = std::array::from_fn(|i| a[i] - b[i]);
        self.robot
            .motion_bound_from(&ca.reach, &ab)
            .min(self.robot.motion_bound_from(&cb.reach, &ba))
    }

    /// Distance from the arm at `q` to the obstacles only (the jaws ignoring
    /// the target), capped at `cap`, m: the quantity the paper's 60 mm
    /// constraint and the reports are about.
    pub fn obstacle_clearance(&self, q: &Joints, cap: f64) -> f64 {
        let mut g = self.scratch.borrow_mut();
        let c = &self.robot.collision;
        c.geometry_into(&self.robot.dh.frames(q), &mut g);
        c.clearance_below(&g, self.obstacles, self.target, cap)
            .distance
    }

    /// Within limits and at least `margin` from everything?
    pub fn is_valid(&self, q: &Joints) -> bool {
        self.robot.within_limits(q) && self.certificate_value(q, self.margin + 1e-3) >= self.margin
    }

    /// Is the straight joint-space motion from `a` to `b` collision-free with
    /// `margin` everywhere? Both ends must be valid.
    pub fn edge_is_valid(&self, a: &Joints, b: &Joints) -> bool {
        let m = self.robot.motion_bound(a, b);
        let ca = self.certificate(a, m + self.margin);
        let cb = self.certificate(b, m + self.margin);
        self.edge_is_valid_from(a, b, &ca, &cb)
    }

    /// [`Self::edge_is_valid`] with what is known at the ends (certificates no
    /// larger than the true ones, e.g. capped).
    pub(crate) fn edge_is_valid_from(
        &self,
        a: &Joints,
        b: &Joints,
        ca: &Certificate,
        cb: &Certificate,
    ) -> bool {
        if ca.value < self.margin
            || cb.value < self.margin
            || !self.robot.within_limits(a)
            || !self.robot.within_limits(b)
        {
            return false;
        }
        let mut stack = vec![(*a, *b, *ca, *cb, 0usize)];
        while let Some((p, q, cp, cq, depth)) = stack.pop() {
            let m = self.motion_bound(&p, &q, &cp, &cq);
            // Clearance along the motion is at least max(cp − M·s, cq − M·(1 − s)).
            if 0.5 * (cp.value + cq.value - m) >= self.margin {
                continue;
            }
            if depth >= MAX_EDGE_DEPTH {
                return false;
            }
            let mid = lerp(&p, &q, 0.5);
            let cm = self.certificate(&mid, m + self.margin);
            if cm.value < self.margin {
                return false;
            }
            stack.push((mid, q, cm, cq, depth + 1));
            stack.push((p, mid, cp, cm, depth + 1));
        }
        true
    }

    /// Every edge of `path` valid?
    pub fn path_is_valid(&self, path: &[Joints]) -> bool {
        path.iter().all(|q| self.robot.within_limits(q))
            && path.windows(2).all(|w| self.edge_is_valid(&w[0], &w[1]))
    }

    /// TCP position at `q`, m.
    pub fn tcp(&self, q: &Joints) -> Vec3 {
        self.robot.tcp_pose(q).translation.vector
    }

    /// Length of the curve the TCP follows along `path` (straight joint-space
    /// motions), m, by subdivision until each piece moves the TCP ≤ 1 mm.
    pub fn tcp_length(&self, path: &[Joints]) -> f64 {
        path.windows(2)
            .map(|w| self.tcp_edge_length(&w[0], &w[1]))
            .sum()
    }

    /// Length of the TCP curve along one straight joint-space motion, m.
    ///
    /// Adaptive: every piece is split at least twice, then while its two
    /// halves' chords exceed its own chord by more than 1 µm (at most 12
    /// levels). The curve is smooth, so the sum converges to the arc length
    /// from below, to about 1e-5 relative.
    pub fn tcp_edge_length(&self, a: &Joints, b: &Joints) -> f64 {
        fn piece(
            space: &ArmSpace,
            a: &Joints,
            b: &Joints,
            pa: Vec3,
            pb: Vec3,
            depth: usize,
        ) -> f64 {
            let m = lerp(a, b, 0.5);
            let pm = space.tcp(&m);
            let chord = (pb - pa).norm();
            let split = (pm - pa).norm() + (pb - pm).norm();
            if depth >= 12 || (split - chord <= 1e-6 && depth >= 2) {
                split
            } else {
                piece(space, a, &m, pa, pm, depth + 1) + piece(space, &m, b, pm, pb, depth + 1)
            }
        }
        piece(self, a, b, self.tcp(a), self.tcp(b), 0)
    }

    /// Sampled minimum distance to the obstacles along `path`, m (for
    /// reports, not for validity): every motion sampled so that no point of
    /// the arm moves more than 2 mm between samples.
    pub fn min_clearance_along(&self, path: &[Joints]) -> f64 {
        let mut best = f64::INFINITY;
        for w in path.windows(2) {
            let n =
                ((self.robot.motion_bound(&w[0], &w[1]) / 0.002).ceil() as usize).clamp(1, 20_000);
            for k in 0..=n {
                best =
                    best.min(self.obstacle_clearance(
                        &lerp(&w[0], &w[1], k as f64 / n as f64),
                        f64::INFINITY,
                    ));
            }
        }
        if path.len() == 1 {
            best = self.obstacle_clearance(&path[0], f64::INFINITY);
        }
        best
    }

    /// What blocks configuration `q` (`None` if it is valid): the first of
    /// a joint limit, a self-collision, an obstacle within the margin, or a
    /// self-clearance below twice the margin.
    pub fn blocker(&self, q: &Joints) -> Option<Blocker> {
        let r = self.robot;
        if let Some(i) = (0..6).find(|&i| q[i] < r.limits[i].0 || q[i] > r.limits[i].1) {
            return Some(Blocker::JointLimit {
                joint: i + 1,
                angle: q[i],
            });
        }
        let g = r.collision.geometry(&r.dh.frames(q));
        let own = r.collision.self_clearance(&g);
        if own.distance < 0.0 {
            let (a, b) = own.pair.expect("a pair");
            return Some(Blocker::SelfCollision {
                a,
                b,
                distance: own.distance,
            });
        }
        let env = r.collision.clearance(&g, self.obstacles, self.target);
        if env.distance < self.margin {
            return Some(Blocker::Obstacle {
                body: env.body,
                obstacle: env.obstacle,
                distance: env.distance,
                margin: self.margin,
            });
        }
        if own.distance / 2.0 < self.margin {
            let (a, b) = own.pair.expect("a pair");
            return Some(Blocker::SelfClearance {
                a,
                b,
                distance: own.distance,
            });
        }
        None
    }
}

/// Why a configuration is not valid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Blocker {
    /// A joint is outside its limits.
    JointLimit {
        /// Joint number, 1-based.
        joint: usize,
        /// Its angle, rad.
        angle: f64,
    },
    /// Two parts of the arm overlap.
    SelfCollision {
        /// One part.
        a: Body,
        /// The other part.
        b: Body,
        /// Their signed distance (negative), m.
        distance: f64,
    },
    /// A part comes closer to an obstacle than the margin (or into it).
    Obstacle {
        /// The part.
        body: Body,
        /// The obstacle.
        obstacle: Option<ObstacleId>,
        /// Signed distance, m (negative: penetration).
        distance: f64,
        /// The margin required, m.
        margin: f64,
    },
    /// Two parts are closer than twice the margin.
    SelfClearance {
        /// One part.
        a: Body,
        /// The other part.
        b: Body,
        /// Their distance, m.
        distance: f64,
    },
}

/// Names of the arm's parts and of the obstacles, for rendering a
/// [`Blocker`] in words.
pub trait PartNames {
    /// The part's name, e.g. `wrist3` or `jaws`.
    fn part(&self, body: Body) -> String;
    /// The obstacle's name, e.g. `branch 7` or `the trunk`.
    fn obstacle(&self, index: usize) -> String;
}

impl Blocker {
    /// The blocker in words, with the parts and obstacles named by `names`.
    pub fn display<'a>(&'a self, names: &'a dyn PartNames) -> BlockerDisplay<'a> {
        BlockerDisplay {
            blocker: self,
            names,
        }
    }
}

/// A [`Blocker`] with the names to render it: see [`Blocker::display`].
pub struct BlockerDisplay<'a> {
    blocker: &'a Blocker,
    names: &'a dyn PartNames,
}

impl std::fmt::Display for BlockerDisplay<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.names;
        match *self.blocker {
            Blocker::JointLimit { joint, angle } => write!(
                f,
                "joint {joint} at {:.1}° is outside its limits",
                angle.to_degrees()
            ),
            Blocker::SelfCollision { a, b, distance } => write!(
                f,
                "self-collision: {} and {} overlap by {:.0} mm",
                n.part(a),
                n.part(b),
                -distance * 1000.0
            ),
            Blocker::Obstacle {
                body,
                obstacle,
                distance,
                margin,
            } => {
                let what = match obstacle {
                    Some(ObstacleId::Shape(i)) => n.obstacle(i),
                    Some(ObstacleId::Walls) => "the workspace walls".to_string(),
                    None => "nothing".to_string(),
                };
                let body = n.part(body);
                if distance < 0.0 {
                    write!(
                        f,
                        "the {body} hits {what} ({:.0} mm deep)",
                        -distance * 1000.0
                    )
                } else {
                    write!(
                        f,
                        "the {body} passes {:.1} mm from {what} (needs {:.0} mm)",
                        distance * 1000.0,
                        margin * 1000.0
                    )
                }
            }
            Blocker::SelfClearance { a, b, distance } => write!(
                f,
                "self-clearance: {} and {} are {:.1} mm apart",
                n.part(a),
                n.part(b),
                distance * 1000.0
            ),
        }
    }
}
