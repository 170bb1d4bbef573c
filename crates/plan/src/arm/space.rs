//! The arm's space: the state validity checker and the certified motion
//! validator of a UR-structured arm among obstacles.
//!
//! A configuration is valid when the arm keeps `margin` from every obstacle
//! (the obstacles other than the branch being cut keep the larger
//! `clearance` when one is asked for: the optimiser's 60 mm) and `2·margin`
//! between the parts of each self-collision pair. Its *certificate* is the
//! slack of those conditions: the smallest of (distance − required) over the
//! obstacles and (self-distance / 2 − margin) over the pairs; valid means a
//! slack ≥ 0.
//!
//! A path is a list of configurations joined by straight joint-space motions.
//! [`ArmSpace::edge_is_valid`] *proves* such a motion valid: along it no point
//! of the arm moves farther than the robot's motion bound M, so from the
//! obstacle slacks s_a, s_b at the two ends the slack everywhere between is
//! at least (s_a + s_b − M)/2. The self-collision pairs are bounded apart,
//! by the frame f their nearer-the-base body moves with: in frame f that
//! body stands still and the other moves at most M_f (the bound with only
//! the joints after f moving, [`Robot::motion_bounds_from`]), so a pair's
//! half-distance slack changes at most M_f/2 — for the forearm and the
//! cutter, which the folded UR5e keeps a few centimetres apart, only the
//! wrist joints count. M is the smallest of three bounds on how fast any
//! point moves along the motion, each valid over all of it: the sums of
//! each joint's reach (over all configurations) times its step
//! ([`Robot::motion_bounds_from`] with [`Robot::reach`]) and the parts'
//! velocities through the joint axes plus a second-order term
//! ([`Robot::motion_bounds_at`], where the joints' motions partly cancel;
//! about half the former on the short pieces a proof bisects to) from
//! either end. The latter is a first-order speed at its end that grows by
//! at most a second-order A per unit of the motion's parameter away from
//! it, so what the proof uses in place of M is the integral over the motion
//! of the smallest speed bound there, min(R, V_a + A·s, V_b + A·(1 − s))
//! ([`kinoplan_ur5::robot::travel_bound`]; about 3A/4 below M when the ends'
//! V agree): the slacks cover the motion when s_a + s_b is at least that
//! whole travel, in the world and in each pair's frame alike. Where a bound
//! is not met the motion is bisected, down to [`MAX_EDGE_DEPTH`] levels. The
//! first-order speeds V are homogeneous in the step, so a half takes half of
//! its whole's V at their common end (plus a bound on what the midpoint's
//! rounding can add, `half_step_rounding`) and the two halves share the one
//! at the midpoint: one V computed per bisection instead of four.
//!
//! The branch being cut (the *target*) is met according to [`Contact`]: as an
//! ordinary obstacle for every part (the approach), or through the jaws' slot
//! (the insertion and the cut: the jaws meet it only through their blades).
//!
//! Why a configuration is invalid is data ([`Blocker`]), rendered to words
//! only by the programs, through [`Blocker::display`] and a [`PartNames`].

use std::cell::RefCell;
use std::collections::VecDeque;
use std::f64::consts::FRAC_PI_3;

use super::lerp;

use kinoplan_geom::{ObstacleId, ObstacleSet, Vec3};
use kinoplan_ur5::collision::ArmGeometry;
use kinoplan_ur5::{Among, Axes, Body, ClearanceTerm, Joints, Pose, Robot};

/// How far above the smallest value so far the reports' sampled minima
/// measure each sample, m: what lets them skip the samples after it that
/// cannot go below (see `ArmSpace::min_along`).
pub const SKIP_WINDOW: f64 = 0.02;

/// Bisection depth at which an edge still undecided is rejected.
pub const MAX_EDGE_DEPTH: usize = 24;

/// Pieces of a motion proved breadth first before the newest go first
/// ([`ArmSpace::edge_is_valid`]).
const BREADTH_FIRST: usize = 64;

/// How the arm may meet the target (the branch being cut).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Not at all: an obstacle for every part, the whole jaw box included.
    Obstacle,
    /// Through the jaws' slot: the jaws meet it through their blades only.
    Slot,
}

/// The arm among obstacles: validity of configurations and of motions.
///
/// `Sync`, as OMPL asks of its checkers: one space may serve threads that
/// plan at once. The arm's world geometry of a query lives in a scratch
/// buffer of the calling thread, reused from query to query.
#[derive(Debug)]
pub struct ArmSpace<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The obstacles.
    pub obstacles: &'a ObstacleSet,
    /// The branch being cut, if any (an index into `obstacles`).
    pub target: Option<usize>,
    /// How the arm may meet the target.
    pub contact: Contact,
    /// Distance every obstacle (the target included) keeps from the arm, and
    /// half the distance every self-collision pair keeps, m.
    pub margin: f64,
    /// Distance the obstacles other than the target keep from the arm
    /// (≥ `margin`), m.
    pub clearance: f64,
}

thread_local! {
    /// The calling thread's buffer for the arm's world geometry.
    static SCRATCH: RefCell<ArmGeometry> = RefCell::new(ArmGeometry::default());
    /// The calling thread's buffers for a motion proof
    /// ([`ArmSpace::edge_is_valid`]).
    static PROOF: RefCell<ProofBuffers> = RefCell::default();
    /// Configurations whose arm geometry this thread has placed in the
    /// scene (see [`configurations_evaluated`]).
    static EVALUATED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// How many configurations the calling thread has evaluated against a scene
/// so far: every query of an [`ArmSpace`] that places the arm's parts at a
/// configuration and measures them (a validity check, a certificate of the
/// motion validator, a slack or clearance value, one term of a gradient)
/// counts one. The count is the planners' work in the unit of the issue's
/// clearance kernel, the same from run to run for the same seed (unlike
/// their time); a study takes the difference around what it measures.
/// Queries on other threads count on theirs.
pub fn configurations_evaluated() -> u64 {
    EVALUATED.with(|n| n.get())
}

/// Count one configuration evaluated on the calling thread (see
/// [`configurations_evaluated`]).
fn count_evaluation() {
    EVALUATED.with(|n| n.set(n.get() + 1));
}

/// Bounds on how the arm's points move along a motion (parameter s ∈ [0,
/// 1]), m: `frames[f]` bounds the speed (per unit s, so also the travel over
/// any part, times its length) of every point that moves with frame f or a
/// later one, relative to frame f (`frames[0]` in the world);
/// [`Bounds::travel`] bounds the same points' whole travel over the motion
/// (at most `frames[f]`).
#[derive(Debug, Clone, Copy)]
struct Bounds {
    frames: [f64; 7],
    /// What a travel tighter than `frames` is integrated from, if any.
    speeds: Option<Speeds>,
}

/// The parts of the speed bounds a travel is integrated from
/// ([`kinoplan_ur5::robot::travel_bound`]), per frame: the reach sums', the
/// first-order parts at the two ends and the second-order part.
#[derive(Debug, Clone, Copy)]
struct Speeds {
    reach: [f64; 7],
    from_a: [f64; 7],
    from_b: [f64; 7],
    change: [f64; 7],
}

impl Bounds {
    /// Uniform bounds: the travel is the speed bound.
    fn uniform(frames: [f64; 7]) -> Self {
        Self {
            frames,
            speeds: None,
        }
    }

    /// The bound on the whole travel in frame `f`, m: computed on demand,
    /// since a test the speed bound `frames[f]` passes needs none.
    fn travel(&self, f: usize) -> f64 {
        match &self.speeds {
            None => self.frames[f],
            Some(s) => {
                kinoplan_ur5::robot::travel_bound(s.reach[f], s.from_a[f], s.from_b[f], s.change[f])
                    .min(self.frames[f])
            }
        }
    }
}

/// A motion's joint steps both ways (b − a and a − b), formed once for the
/// bounds from either end.
struct Steps {
    ab: Joints,
    ba: Joints,
}

impl Steps {
    fn between(a: &Joints, b: &Joints) -> Self {
        Self {
            ab: std::array::from_fn(|i| b[i] - a[i]),
            ba: std::array::from_fn(|i| a[i] - b[i]),
        }
    }
}

/// A motion proof's working memory: the configurations of the pieces still
/// to prove, each with its certificate (~0.6 kB) stored once and counted by
/// the pieces that end at it, a slot reused once none does (so the memory
/// stays bounded by the queue, as when each piece carried copies); the
/// free slots; the pieces, their ends by slot.
#[derive(Default)]
struct ProofBuffers {
    ends: Vec<End>,
    free: Vec<u32>,
    pieces: VecDeque<Piece>,
}

/// One end of the pieces of a motion proof.
struct End {
    q: Joints,
    cert: Certificate,
    /// The pieces that end here.
    refs: u32,
    /// For a bisection's midpoint: the first-order part of the joint axes'
    /// bounds here ([`Robot::first_order_bounds`]) along the step of the
    /// half that needed it first, shared with the other half.
    first: std::cell::Cell<Option<[f64; 7]>>,
    /// How much the two halves' steps from here can differ in that part, m
    /// (what the other half adds to it).
    rounding: f64,
}

/// A piece of a motion still to prove: its ends by slot, its bisection
/// depth, and what is known of the first-order parts of the joint axes'
/// bounds at each end along its step.
#[derive(Clone, Copy)]
struct Piece {
    a: u32,
    b: u32,
    depth: u32,
    first: [Known; 2],
}

/// What a piece knows of the first-order part of the joint axes' bounds at
/// one of its ends ([`Robot::first_order_bounds`]).
#[derive(Clone, Copy)]
enum Known {
    /// Nothing: computed when needed.
    Fresh,
    /// A bound on it: half its whole's at that end, which is exact for the
    /// exact half step, plus what the midpoint's rounding can add.
    Inherited([f64; 7]),
    /// The midpoint's, shared by the two halves ([`End::first`]).
    Shared,
}

impl ProofBuffers {
    /// A new end, referenced by no piece yet; `rounding` as [`End::rounding`].
    fn add(&mut self, q: Joints, cert: Certificate, rounding: f64) -> u32 {
        let end = End {
            q,
            cert,
            refs: 0,
            first: std::cell::Cell::new(None),
            rounding,
        };
        match self.free.pop() {
            Some(i) => {
                self.ends[i as usize] = end;
                i
            }
            None => {
                self.ends.push(end);
                (self.ends.len() - 1) as u32
            }
        }
    }

    /// Queue `piece`.
    fn push(&mut self, piece: Piece) {
        self.ends[piece.a as usize].refs += 1;
        self.ends[piece.b as usize].refs += 1;
        self.pieces.push_back(piece);
    }

    /// A popped piece is done with its ends.
    fn release(&mut self, i: u32, j: u32) {
        for k in [i, j] {
            let refs = &mut self.ends[k as usize].refs;
            *refs -= 1;
            if *refs == 0 {
                self.free.push(k);
            }
        }
    }
}

/// How far the first-order part of the joint axes' bounds
/// ([`Robot::first_order_bounds`]) along a half of the motion p → q, split
/// at its computed midpoint `mid` (`lerp(p, q, 0.5)`), can exceed half of
/// the whole's at the same end, m; the two halves' parts at the midpoint
/// differ by at most twice it. The part is even and homogeneous in the step,
/// so the exact half step would give exactly half; each half's computed
/// step (mid − p, q − mid) differs from half of the computed q − p by the
/// rounding of the midpoint and of the subtractions, at most 2^-52 of
/// |q_j − p_j| + |mid_j| in joint j, which
/// [`Robot::first_order_step_sensitivity`] turns into metres. It lets a
/// proof's halves take half of their whole's parts instead of computing
/// them again (a bound no smaller than what they would compute).
fn half_step_rounding(robot: &Robot, p: &Joints, q: &Joints, mid: &Joints) -> f64 {
    let delta: [f64; 6] =
        std::array::from_fn(|j| f64::EPSILON * ((q[j] - p[j]).abs() + mid[j].abs()));
    robot.first_order_step_sensitivity(&delta)
}

/// One sampled minimum's walk back along a motion ([`ArmSpace::min_along`]):
/// the smallest value so far and the sample it needs next (0: none on this
/// motion).
#[derive(Debug, Clone, Copy)]
struct Walk {
    best: f64,
    next: usize,
}

impl Walk {
    /// Take `v`, measured at sample k of n (each `step` of the motion bound
    /// apart), and choose the next sample: those that stay above `best`
    /// while `v − s·step` exceeds it by 1 µm are skipped, and as far again
    /// as `speed_back()` (the joint axes' speed bound for the motion back to
    /// its start, per unit of its parameter) allows, when that is farther.
    fn take(
        &mut self,
        v: f64,
        k: usize,
        n: usize,
        step: f64,
        speed_back: &mut impl FnMut() -> f64,
    ) {
        self.best = self.best.min(v);
        let mut skip = 0;
        if self.best > 0.0 && step > 0.0 {
            let margin = v - self.best - 1e-6;
            if margin > step {
                skip = (margin / step).floor().min(n as f64) as usize;
            }
            if margin > 0.0 && k > 1 {
                let speed = speed_back();
                if speed > 0.0 {
                    let by_axes = (margin / speed * k as f64).floor().min(k as f64);
                    skip = skip.max(by_axes as usize);
                }
            }
        }
        self.next = k.saturating_sub(1 + skip);
    }
}

/// Run `f` on the arm's world geometry at the DH `frames` (in the thread's
/// scratch buffer). `f` must not start another geometry query.
fn with_geometry<R>(robot: &Robot, frames: &[Pose; 7], f: impl FnOnce(&ArmGeometry) -> R) -> R {
    count_evaluation();
    SCRATCH.with(|s| {
        let mut g = s.borrow_mut();
        robot.collision.geometry_into(frames, &mut g);
        f(&g)
    })
}

/// What the motion validator knows about one configuration: its certificate
/// (the validity slack, see the module documentation) and the joint axes
/// there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate {
    /// How far every point of the arm may move before the configuration
    /// could become invalid (capped), m; negative when invalid: the smaller
    /// of the obstacles' and the pairs' parts, computed as
    /// [`ArmSpace::certificate_value`] computes it.
    pub slack: f64,
    /// The obstacles' part of the slack (capped), m.
    pub obstacles: f64,
    /// The self-collision pairs' part, by the frame their nearer-the-base
    /// body moves with (see [`kinoplan_ur5::CollisionModel::self_clearance_by_frame_below`]):
    /// half the nearest approach less the margin (capped), m.
    pub pairs: [f64; 7],
    /// The joint axes and the parts' sphere centres (see
    /// [`Robot::motion_bounds_at`]).
    pub axes: Axes,
}

/// The distance term that sets a certificate's value, and how the value
/// follows from its distance d: d − `need` for an obstacle, d/2 − margin for
/// a self-collision pair (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlackTerm {
    /// The term.
    pub term: ClearanceTerm,
    /// The distance an obstacle term must keep, m (unused for pairs).
    pub need: f64,
}

impl<'a> ArmSpace<'a> {
    /// A space for `robot` among `obstacles`, `margin` from everything; the
    /// `target`, if any, may sit in the jaws' slot ([`Contact::Slot`]).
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
            contact: Contact::Slot,
            margin,
            clearance: margin,
        }
    }

    /// This space with the target met as `contact`.
    pub fn with_contact(mut self, contact: Contact) -> Self {
        self.contact = contact;
        self
    }

    /// This space with the obstacles other than the target kept at least
    /// `clearance` (≥ the margin) from the arm.
    pub fn with_clearance(mut self, clearance: f64) -> Self {
        self.clearance = clearance.max(self.margin);
        self
    }

    /// The target as the slot may hold it.
    fn slot(&self) -> Option<usize> {
        self.target.filter(|_| self.contact == Contact::Slot)
    }

    /// What every part must keep from the obstacles other than the target
    /// (from every obstacle when there is no target), m: the `need` that
    /// the validity checker applies to them.
    pub fn others_margin(&self) -> f64 {
        match self.target {
            Some(_) => self.clearance.max(self.margin),
            None => self.clearance,
        }
    }

    /// The smallest slack over the obstacles, capped at `cap`, with the
    /// part and obstacle that set it (`None` when above the cap).
    fn obstacle_slack(&self, g: &ArmGeometry, cap: f64) -> (f64, Option<(Body, ObstacleId, f64)>) {
        let c = &self.robot.collision;
        let found = |n: kinoplan_ur5::ArmClearance, need: f64| {
            (n.distance - need, n.obstacle.map(|o| (n.body, o, need)))
        };
        match self.target {
            Some(t) if self.clearance > self.margin => {
                let (so, wo) = found(
                    c.clearance_among_below(
                        g,
                        self.obstacles,
                        Among::AllBut(t),
                        cap + self.clearance,
                    ),
                    self.clearance,
                );
                let only = Among::Only {
                    index: t,
                    slot: self.contact == Contact::Slot,
                };
                let (st, wt) = found(
                    c.clearance_among_below(g, self.obstacles, only, so.min(cap) + self.margin),
                    self.margin,
                );
                if wt.is_some() && st < so {
                    (st, wt)
                } else {
                    (so.min(cap), wo)
                }
            }
            _ => {
                let need = self.others_margin();
                found(
                    c.clearance_among_below(
                        g,
                        self.obstacles,
                        Among::All { slot: self.slot() },
                        cap + need,
                    ),
                    need,
                )
            }
        }
    }

    /// The certificate (validity slack) at `q`, capped at `cap`.
    pub fn certificate_value(&self, q: &Joints, cap: f64) -> f64 {
        with_geometry(self.robot, &self.robot.dh.frames(q), |g| {
            self.slack_of(g, cap)
        })
    }

    /// [`Self::certificate_value`] with the term that sets it: `None` when
    /// the value is the cap, or set by the walls.
    pub fn certificate_term(&self, q: &Joints, cap: f64) -> (f64, Option<SlackTerm>) {
        with_geometry(self.robot, &self.robot.dh.frames(q), |g| {
            self.slack_term_of(g, cap)
        })
    }

    /// The slack of one term at `q`, as the certificate would have it if
    /// that term were the smallest, m: the term's distance less its
    /// requirement. Smooth where the certificate is only piecewise so.
    pub fn term_slack(&self, q: &Joints, t: &SlackTerm) -> f64 {
        with_geometry(self.robot, &self.robot.dh.frames(q), |g| {
            let d = self
                .robot
                .collision
                .term_distance(g, self.obstacles, t.term);
            match t.term {
                ClearanceTerm::Pair(..) => d / 2.0 - self.margin,
                ClearanceTerm::Obstacle { .. } => d - t.need,
            }
        })
    }

    /// The gradient of [`Self::term_slack`] at `q`, by joint (m per rad),
    /// from the term's nearest points
    /// ([`kinoplan_ur5::CollisionModel::term_witnesses`]): a point p moving
    /// with frame f moves at ∂p/∂θ_j = z_j × (p − o_j) for the joints j < f
    /// that move that frame (z_j, o_j the axis and origin of DH frame j), and
    /// the distance changes at the normal's component of that. `None` where
    /// the nearest points have no closed form (the caller then differences).
    pub fn term_slack_gradient(&self, q: &Joints, t: &SlackTerm) -> Option<[f64; 6]> {
        let frames = self.robot.dh.frames(q);
        let witnesses = with_geometry(self.robot, &frames, |g| {
            self.robot
                .collision
                .term_witnesses(g, self.obstacles, t.term)
        })?;
        let scale = match t.term {
            ClearanceTerm::Pair(..) => 0.5,
            ClearanceTerm::Obstacle { .. } => 1.0,
        };
        let mut grad = [0.0; 6];
        for (f, w) in witnesses {
            for (j, g) in grad.iter_mut().enumerate().take(f) {
                let frame = &frames[j];
                let z = frame.rotation.matrix().column(2).into_owned();
                *g += scale
                    * w.normal
                        .dot(&z.cross(&(w.point - frame.translation.vector)));
            }
        }
        Some(grad)
    }

    fn slack_of(&self, g: &ArmGeometry, cap: f64) -> f64 {
        self.slack_term_of(g, cap).0
    }

    fn slack_term_of(&self, g: &ArmGeometry, cap: f64) -> (f64, Option<SlackTerm>) {
        let (env, near) = self.obstacle_slack(g, cap);
        let env = env.min(cap);
        let pair = self
            .robot
            .collision
            .self_clearance_below(g, 2.0 * (env + self.margin));
        let own = pair.distance / 2.0 - self.margin;
        // Without a pair below its bound, `own` is `env` up to the rounding
        // of (env + margin) − margin: the value may be an ulp below `env`,
        // the term is the obstacles'.
        if let (true, Some((a, b))) = (own < env, pair.pair) {
            let term = SlackTerm {
                term: ClearanceTerm::Pair(a, b),
                need: 0.0,
            };
            (own, Some(term))
        } else {
            let term = near.and_then(|(body, id, need)| match id {
                ObstacleId::Shape(o) => Some(SlackTerm {
                    term: ClearanceTerm::Obstacle {
                        body,
                        obstacle: o,
                        slot: body == Body::Jaws && self.slot() == Some(o),
                    },
                    need,
                }),
                ObstacleId::Walls => None,
            });
            (env.min(own), term)
        }
    }

    /// The common preconditions of a planning query: `home` valid and at least
    /// one goal. Returns home's certificate.
    pub(crate) fn check_query(
        &self,
        home: &Joints,
        goals: &[Joints],
    ) -> Result<Certificate, crate::PlanError> {
        let cert = self.certificate(home, f64::INFINITY);
        if cert.slack < 0.0 || !self.robot.within_limits(home) {
            return Err(crate::PlanError::InvalidStart {
                clearance: cert.slack + self.margin,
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

    /// The certificate at `q` capped at `cap`, with the joint axes there.
    /// Its `slack` is [`Self::certificate_value`]'s.
    pub fn certificate(&self, q: &Joints, cap: f64) -> Certificate {
        self.certificate_unless(q, cap, false)
            .expect("a certificate is always completed when not asked to stop")
    }

    /// [`Self::certificate`] when `q` is valid by it (its slack is at least
    /// zero), otherwise `None`, found with less work: the self-collision
    /// pairs are not measured once the obstacles' part of the slack is
    /// negative, and the reach and joint axes not once the slack is. The
    /// planners ask this of the configurations they would drop when
    /// invalid (a new node, a motion's ends, a bisection midpoint), most of
    /// which are invalid where a search is hemmed in; the same
    /// certificate, bit for bit, when there is one.
    pub fn valid_certificate(&self, q: &Joints, cap: f64) -> Option<Certificate> {
        self.certificate_unless(q, cap, true)
    }

    /// The certificate at `q` capped at `cap`; `None` as soon as its slack is
    /// known to be negative, when `stop_if_invalid`.
    fn certificate_unless(
        &self,
        q: &Joints,
        cap: f64,
        stop_if_invalid: bool,
    ) -> Option<Certificate> {
        let frames = self.robot.dh.frames(q);
        with_geometry(self.robot, &frames, |g| {
            let env = self.obstacle_slack(g, cap).0.min(cap);
            if stop_if_invalid && env < 0.0 {
                return None;
            }
            let upper = 2.0 * (cap + self.margin);
            let by_frame = self.robot.collision.self_clearance_by_frame_below(g, upper);
            // The overall nearest pair, as `slack_of` measures it (below its
            // bound every distance is exact in both, above it both give it).
            let nearest = by_frame.iter().fold(upper, |m, &d| m.min(d));
            let own = nearest.min(2.0 * (env + self.margin)) / 2.0 - self.margin;
            let slack = env.min(own);
            if stop_if_invalid && slack < 0.0 {
                return None;
            }
            Some(Certificate {
                slack,
                obstacles: env,
                pairs: by_frame.map(|d| (d / 2.0 - self.margin).min(cap)),
                axes: self.robot.axes_at(&frames),
            })
        })
    }

    /// Upper bound on how far any point of the arm moves along the motion
    /// a → b, from what is known at both ends.
    pub fn motion_bound(&self, a: &Joints, b: &Joints, ca: &Certificate, cb: &Certificate) -> f64 {
        let steps = Steps::between(a, b);
        let reach = self.reach_bounds(&steps);
        self.tighter_bounds(&steps, ca, cb, reach).frames[0]
    }

    /// The reach sums' part of the motion bounds: uniform speed bounds (see
    /// [`Bounds`]) no smaller than the full ones, the cheaper part. They are
    /// the robot's reach from each joint axis over all configurations times
    /// the joint's step ([`Robot::motion_bounds_from`] with
    /// [`Robot::reach`]), the same from either end. A configuration's own
    /// reach ([`Robot::reach_at`], which the certificates carried before the
    /// joint axes' bounds took over the short pieces) proved 0.02–0.3% fewer
    /// configurations on the shipped studies, for 11% of a proof's
    /// instructions.
    fn reach_bounds(&self, steps: &Steps) -> Bounds {
        Bounds::uniform(
            self.robot
                .motion_bounds_from(&self.robot.reach(), &steps.ab),
        )
    }

    /// The motion bounds from their reach part `reach`
    /// ([`Self::reach_bounds`]): that, or the joint axes' bounds from either
    /// end where they are tighter.
    fn tighter_bounds(
        &self,
        steps: &Steps,
        ca: &Certificate,
        cb: &Certificate,
        reach: Bounds,
    ) -> Bounds {
        self.tighter_bounds_from(steps, reach, || {
            [
                self.robot.first_order_bounds(&ca.axes, &steps.ab),
                self.robot.first_order_bounds(&cb.axes, &steps.ba),
            ]
        })
        .0
    }

    /// [`Self::tighter_bounds`] with the first-order parts of the joint
    /// axes' bounds at the two ends ([`Robot::first_order_bounds`] along
    /// `steps.ab` at a, `steps.ba` at b, or bounds on them) from `first`,
    /// called only when they are needed; returns them too when it is.
    fn tighter_bounds_from(
        &self,
        steps: &Steps,
        reach: Bounds,
        first: impl FnOnce() -> [[f64; 7]; 2],
    ) -> (Bounds, Option<[[f64; 7]; 2]>) {
        // The axes' bounds are at least their second-order part: on long
        // motions, where that alone reaches the reach sums', they are not
        // computed (the same speed bounds; their travel could be a little
        // lower, which on the shipped studies proves no more pieces: the
        // configurations counted are the same with them always computed).
        let change = self.robot.speed_change_bounds(&steps.ab);
        if change.iter().zip(&reach.frames).all(|(a, r)| a >= r) {
            return (reach, None);
        }
        let firsts = first();
        let axes_a = Robot::with_speed_change(&firsts[0], &change);
        let axes_b = Robot::with_speed_change(&firsts[1], &change);
        let frames: [f64; 7] =
            std::array::from_fn(|f| reach.frames[f].min(axes_a[f]).min(axes_b[f]));
        // In each frame the speed bound from an end grows from its
        // first-order part V at that end by at most A per unit of the
        // parameter, so the speed at s is at most
        // min(R, V_a + A·s, V_b + A·(1 − s)); its integral bounds every
        // point's whole travel.
        let speeds = Speeds {
            reach: reach.frames,
            from_a: std::array::from_fn(|f| axes_a[f] - change[f]),
            from_b: std::array::from_fn(|f| axes_b[f] - change[f]),
            change,
        };
        let bounds = Bounds {
            frames,
            speeds: Some(speeds),
        };
        (bounds, Some(firsts))
    }

    /// The first-order part of the joint axes' bounds at `end` along `step`
    /// (the piece's step from there), from what the piece knows of it.
    fn first_order_at(&self, known: Known, end: &End, step: &Joints) -> [f64; 7] {
        match known {
            Known::Fresh => self.robot.first_order_bounds(&end.cert.axes, step),
            Known::Inherited(f) => f,
            Known::Shared => match end.first.get() {
                Some(f) => f.map(|v| v + end.rounding),
                None => {
                    let f = self.robot.first_order_bounds(&end.cert.axes, step);
                    end.first.set(Some(f));
                    f
                }
            },
        }
    }

    /// Is the motion between two configurations with certificates `cp`,
    /// `cq` proved valid by the bounds `m`? The obstacles' slack changes at
    /// most as fast as the arm moves: it is at least sp − D(0, s) and at
    /// least sq − D(s, 1) at s, with D(s₁, s₂) the integral of the world
    /// speed bound over [s₁, s₂] (how far any point can move there); some s
    /// splits the whole travel T = D(0, 1) into D(0, s) = min(sp, T) and the
    /// rest, so sp + sq ≥ T covers the motion. A pair's half-distance
    /// changes at most half as fast as its farther body moves relative to
    /// the nearer one's frame f: the same with half the travel in frame f.
    /// Whatever the uniform bounds prove this proves (each travel is at
    /// most its uniform bound), so only the number of bisections changes.
    fn proved(cp: &Certificate, cq: &Certificate, m: &Bounds) -> bool {
        // A sum that covers the speed bound covers the travel (never
        // larger), which is then not integrated.
        let covers = |sum: f64, f: usize, share: f64| {
            sum >= m.frames[f] * share || sum >= m.travel(f) * share
        };
        covers(cp.obstacles + cq.obstacles, 0, 1.0)
            && (0..7).all(|f| covers(cp.pairs[f] + cq.pairs[f], f, 0.5))
    }

    /// Distance from the arm at `q` to the obstacles, the target met as
    /// [`Self::contact`] says, capped at `cap`, m: what the reports show.
    pub fn obstacle_clearance(&self, q: &Joints, cap: f64) -> f64 {
        self.clearance_among(q, self.everything(), cap)
    }

    /// Distance from the arm at `q` to the obstacles other than the target,
    /// capped at `cap`, m: the quantity the paper's 60 mm constraint is about.
    pub fn clearance_to_others(&self, q: &Joints, cap: f64) -> f64 {
        self.clearance_among(q, self.others(), cap)
    }

    /// [`Self::obstacle_clearance`] of the arm placed as `g` (the shapes
    /// [`Robot::geometry`] gives at a configuration), for a caller that
    /// measures several things of one configuration. Not counted in
    /// [`configurations_evaluated`]:
    /// for checks of a plan, not for planning.
    pub fn obstacle_clearance_of(&self, g: &ArmGeometry, cap: f64) -> f64 {
        self.robot
            .collision
            .clearance_among_below(g, self.obstacles, self.everything(), cap)
            .distance
    }

    /// [`Self::clearance_to_others`] of the arm placed as `g`, as
    /// [`Self::obstacle_clearance_of`].
    pub fn clearance_to_others_of(&self, g: &ArmGeometry, cap: f64) -> f64 {
        self.robot
            .collision
            .clearance_among_below(g, self.obstacles, self.others(), cap)
            .distance
    }

    fn clearance_among(&self, q: &Joints, among: Among, cap: f64) -> f64 {
        self.clearance_among_at(&self.robot.dh.frames(q), among, cap)
    }

    /// [`Self::clearance_among`] at the DH frames of a configuration.
    fn clearance_among_at(&self, frames: &[Pose; 7], among: Among, cap: f64) -> f64 {
        with_geometry(self.robot, frames, |g| {
            self.robot
                .collision
                .clearance_among_below(g, self.obstacles, among, cap)
                .distance
        })
    }

    /// What [`Self::obstacle_clearance`] measures against.
    fn everything(&self) -> Among {
        Among::All { slot: self.slot() }
    }

    /// What [`Self::clearance_to_others`] measures against.
    fn others(&self) -> Among {
        match self.target {
            Some(t) => Among::AllBut(t),
            None => Among::All { slot: None },
        }
    }

    /// Within limits and valid (slack ≥ 0)?
    pub fn is_valid(&self, q: &Joints) -> bool {
        self.robot.within_limits(q) && self.certificate_value(q, 1e-3) >= 0.0
    }

    /// Is the straight joint-space motion from `a` to `b` valid everywhere?
    /// Both ends must be valid.
    pub fn edge_is_valid(&self, a: &Joints, b: &Joints) -> bool {
        let m = self.robot.motion_bound(a, b);
        let Some(ca) = self.valid_certificate(a, m) else {
            return false;
        };
        let Some(cb) = self.valid_certificate(b, m) else {
            return false;
        };
        self.edge_is_valid_from(a, b, &ca, &cb)
    }

    /// One step of a chain of motions: is the straight motion from `from`
    /// (whose certificate, at any cap, is `cf`) to `q` valid? Returns `q`'s
    /// certificate when it is (capped at the motion bound of this step), to
    /// prove the next step from: a chain of n steps computes n + 1
    /// certificates instead of 2n. Sound as [`Self::edge_is_valid`] is (the
    /// same proof; `cf` capped lower than that method's cap may need more
    /// bisection, and so could only meet [`MAX_EDGE_DEPTH`] sooner).
    pub fn certify_step(&self, from: &Joints, cf: &Certificate, q: &Joints) -> Option<Certificate> {
        let c = self.valid_certificate(q, self.robot.motion_bound(from, q))?;
        self.edge_is_valid_from(from, q, cf, &c).then_some(c)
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
        if ca.slack < 0.0
            || cb.slack < 0.0
            || !self.robot.within_limits(a)
            || !self.robot.within_limits(b)
        {
            return false;
        }
        // The pieces still to prove. The answer does not depend on the order
        // (a motion is valid exactly when every piece of its bisection tree is
        // proved), so the coarse levels go first, breadth first: a motion
        // through an obstacle meets it at a coarse midpoint instead of after
        // proving everything to its left. Beyond `BREADTH_FIRST` pieces the
        // newest goes first (depth first), which bounds the queue by that
        // plus the depth. A piece names its ends by index into `ends` (each
        // configuration with its certificate, stored once: a certificate is
        // ~0.6 kB, and copying two with every piece was ~3% of planning).
        PROOF.with(|buffers| {
            let buf = &mut *buffers.borrow_mut();
            buf.ends.clear();
            buf.free.clear();
            buf.pieces.clear();
            let (ia, ib) = (buf.add(*a, *ca, 0.0), buf.add(*b, *cb, 0.0));
            buf.push(Piece {
                a: ia,
                b: ib,
                depth: 0,
                first: [Known::Fresh; 2],
            });
            while let Some(piece) = if buf.pieces.len() > BREADTH_FIRST {
                buf.pieces.pop_back()
            } else {
                buf.pieces.pop_front()
            } {
                let (ip, iq) = (piece.a, piece.b);
                let (ep, eq) = (&buf.ends[ip as usize], &buf.ends[iq as usize]);
                let (p, cp, q, cq) = (&ep.q, &ep.cert, &eq.q, &eq.cert);
                // Each slack along the motion is at least max(sp − M·s, sq − M·(1 − s))
                // with M its bound. The reach sums' bounds are never below
                // the full ones, so a piece they prove is proved, and the
                // axes' bounds (the costlier part) are only computed for
                // the pieces left: the same verdicts.
                let steps = Steps::between(p, q);
                let reach = self.reach_bounds(&steps);
                if Self::proved(cp, cq, &reach) {
                    buf.release(ip, iq);
                    continue;
                }
                let (bounds, firsts) = self.tighter_bounds_from(&steps, reach, || {
                    [
                        self.first_order_at(piece.first[0], ep, &steps.ab),
                        self.first_order_at(piece.first[1], eq, &steps.ba),
                    ]
                });
                let m = bounds.frames[0];
                if Self::proved(cp, cq, &bounds) {
                    buf.release(ip, iq);
                    continue;
                }
                if piece.depth as usize >= MAX_EDGE_DEPTH {
                    return false;
                }
                let mid = lerp(p, q, 0.5);
                let Some(cm) = self.valid_certificate(&mid, m) else {
                    return false;
                };
                // The halves' first-order parts at this piece's ends are
                // half of its own but for the midpoint's rounding, and the
                // two halves' parts at the midpoint agree but for twice it.
                let rounding = half_step_rounding(self.robot, p, q, &mid);
                let half = |f: [f64; 7]| Known::Inherited(f.map(|v| 0.5 * v + rounding));
                let (to_p, to_q) = match firsts {
                    Some([fp, fq]) => (half(fp), half(fq)),
                    None => (Known::Fresh, Known::Fresh),
                };
                let im = buf.add(mid, cm, 2.0 * rounding);
                let depth = piece.depth + 1;
                buf.push(Piece {
                    a: ip,
                    b: im,
                    depth,
                    first: [to_p, Known::Shared],
                });
                buf.push(Piece {
                    a: im,
                    b: iq,
                    depth,
                    first: [Known::Shared, to_q],
                });
                buf.release(ip, iq);
                // The queue holds at most `BREADTH_FIRST` pieces plus one
                // per level beyond, each with two ends.
                debug_assert!(buf.ends.len() <= 2 * (BREADTH_FIRST + MAX_EDGE_DEPTH + 2));
            }
            true
        })
    }

    /// Every edge of `path` valid?
    pub fn path_is_valid(&self, path: &[Joints]) -> bool {
        path.iter().all(|q| self.robot.within_limits(q))
            && path.windows(2).all(|w| self.edge_is_valid(&w[0], &w[1]))
    }

    /// TCP position at `q`, m ([`Robot::tcp_position`]).
    pub fn tcp(&self, q: &Joints) -> Vec3 {
        self.robot.tcp_position(q)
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
    /// from below: each last piece falls at most ~1 µm short of its arc, so
    /// the measure is within about 3e-5 relative plus 5 µm of the arc
    /// (the test `tcp_measure_is_the_arc_length`).
    pub fn tcp_edge_length(&self, a: &Joints, b: &Joints) -> f64 {
        self.tcp_edge_length_placed(a, self.tcp(a), b, self.tcp(b))
    }

    /// [`Self::tcp_edge_length`] with the TCP positions at both ends given
    /// (`pa` = [`Self::tcp`]`(a)`, `pb` = `tcp(b)`, which a simplifier keeps
    /// per waypoint): the same arithmetic, so the same value bit for bit
    /// when they are those positions, two forward kinematics fewer.
    ///
    /// The pieces' midpoints are placed without trigonometry: with h a
    /// piece's half step, sin m = (sin a + sin b) / (2 cos h) and
    /// cos m = (cos a + cos b) / (2 cos h) at its midpoint m, and the pieces
    /// of one depth d share h = (b − a) / 2^(d+1), whose cosine follows from
    /// the depth above by cos(h/2) = √((1 + cos h) / 2). Where a joint's
    /// half step exceeds π/3 (so that 2 cos h < 1) the midpoint's
    /// trigonometry is computed instead, down to the depth where none does.
    /// Either way each midpoint's position is the forward kinematics of its
    /// configuration to rounding (about 1e-15 m).
    pub fn tcp_edge_length_placed(&self, a: &Joints, pa: Vec3, b: &Joints, pb: Vec3) -> f64 {
        const DEPTHS: usize = 13;
        /// What every piece of one measure shares: the joints' 1/(2 cos h)
        /// by depth, computed as the recursion first reaches each depth,
        /// and the first depth whose half steps are all within π/3.
        struct Halves {
            factor: [[f64; 6]; DEPTHS],
            cos: [f64; 6],
            known: usize,
            direct_until: usize,
        }
        impl Halves {
            /// The factors at `depth` (≥ `direct_until`); `cos` holds the
            /// half steps' cosines at depth `known`, the first not yet known.
            fn at(&mut self, depth: usize) -> &[f64; 6] {
                while self.known <= depth {
                    self.factor[self.known] = self.cos.map(|c| 0.5 / c);
                    self.cos = self.cos.map(|c| ((1.0 + c) / 2.0).sqrt());
                    self.known += 1;
                }
                &self.factor[depth]
            }
        }
        /// One end of a piece: its configuration, the (sin, cos) of each
        /// joint there, the TCP position.
        type End = (Joints, [(f64, f64); 6], Vec3);
        fn piece(space: &ArmSpace, h: &mut Halves, a: &End, b: &End, depth: usize) -> f64 {
            let q = lerp(&a.0, &b.0, 0.5);
            let sc: [(f64, f64); 6] = if depth < h.direct_until {
                q.map(f64::sin_cos)
            } else {
                let k = h.at(depth);
                std::array::from_fn(|j| {
                    ((a.1[j].0 + b.1[j].0) * k[j], (a.1[j].1 + b.1[j].1) * k[j])
                })
            };
            let m: End = (q, sc, space.robot.tcp_position_sc(&sc));
            let chord = (b.2 - a.2).norm();
            let split = (m.2 - a.2).norm() + (b.2 - m.2).norm();
            if depth >= 12 || (split - chord <= 1e-6 && depth >= 2) {
                split
            } else {
                piece(space, h, a, &m, depth + 1) + piece(space, h, &m, b, depth + 1)
            }
        }
        let half: [f64; 6] = std::array::from_fn(|j| (b[j] - a[j]) / 2.0);
        let widest = half.iter().fold(0.0f64, |m, h| m.max(h.abs()));
        // The depth from which every half step, widest / 2^d, is within π/3.
        let mut direct_until = 0;
        while direct_until < DEPTHS && widest / f64::powi(2.0, direct_until as i32) > FRAC_PI_3 {
            direct_until += 1;
        }
        let mut h = Halves {
            factor: [[0.0; 6]; DEPTHS],
            cos: half.map(|x| (x / f64::powi(2.0, direct_until as i32)).cos()),
            known: direct_until,
            direct_until,
        };
        let end = |q: &Joints, p: Vec3| -> End { (*q, q.map(f64::sin_cos), p) };
        piece(self, &mut h, &end(a, pa), &end(b, pb), 0)
    }

    /// Is [`Self::tcp_edge_length`]`(a, b)` certainly above `bound`? A cheap
    /// test, for rejecting a motion by its length before measuring it.
    ///
    /// The TCP's chords over eight equal pieces of the motion sum to less
    /// than the measured length: that measure splits every piece at least
    /// twice more, so its pieces refine these eight, and by the triangle
    /// inequality a refinement's chords sum to no less. `true` only when the
    /// sum exceeds `bound` by more than 1 nm (far above the rounding of
    /// either sum), so `true` implies `tcp_edge_length(a, b) > bound`.
    pub fn tcp_edge_length_exceeds(&self, a: &Joints, b: &Joints, bound: f64) -> bool {
        self.tcp_edge_length_exceeds_placed(a, self.tcp(a), b, self.tcp(b), bound)
    }

    /// [`Self::tcp_edge_length_exceeds`] with the TCP positions at both ends
    /// given, as [`Self::tcp_edge_length_placed`] takes them: the same
    /// answer when they are those positions.
    pub fn tcp_edge_length_exceeds_placed(
        &self,
        a: &Joints,
        pa: Vec3,
        b: &Joints,
        pb: Vec3,
        bound: f64,
    ) -> bool {
        const PIECES: usize = 8;
        let mut prev = pa;
        let mut sum = 0.0;
        for k in 1..=PIECES {
            let p = if k == PIECES {
                pb
            } else {
                self.tcp(&lerp(a, b, k as f64 / PIECES as f64))
            };
            sum += (p - prev).norm();
            if sum > bound + 1e-9 {
                return true;
            }
            prev = p;
        }
        false
    }

    /// Sampled minimum distance to the obstacles along `path` (the target
    /// met as [`Self::contact`] says), m, for reports, not for validity:
    /// every motion sampled so that no point of the arm moves more than 2 mm
    /// between samples.
    pub fn min_clearance_along(&self, path: &[Joints]) -> f64 {
        let among = self.everything();
        self.min_along(path, |fr, cap| self.clearance_among_at(fr, among, cap))
    }

    /// As [`Self::min_clearance_along`], to the obstacles other than the
    /// target: the paper's 60 mm quantity.
    pub fn min_clearance_to_others_along(&self, path: &[Joints]) -> f64 {
        let among = self.others();
        self.min_along(path, |fr, cap| self.clearance_among_at(fr, among, cap))
    }

    /// [`Self::min_clearance_along`] and [`Self::min_clearance_to_others_along`]
    /// of one path in one walk: the same two minima (each measured at the
    /// samples, and with the caps, it would have alone), each sample's frames
    /// computed once for both. Everything is the nearer of the others and
    /// the target (met as [`Self::contact`] says), so where both need a
    /// sample the others are measured once, below the larger cap, and the
    /// target alone beside them.
    pub fn min_clearances_along(&self, path: &[Joints]) -> (f64, f64) {
        let Some(t) = self.target else {
            // Without a target, everything is the others.
            let v = self.min_clearance_along(path);
            return (v, v);
        };
        let only = Among::Only {
            index: t,
            slot: self.slot().is_some(),
        };
        let c = &self.robot.collision;
        let [everything, others] = self.min_along_each(path, |frames, [all, rest]| {
            with_geometry(self.robot, frames, |g| {
                let cap = all
                    .unwrap_or(f64::NEG_INFINITY)
                    .max(rest.unwrap_or(f64::NEG_INFINITY));
                let o = c
                    .clearance_among_below(g, self.obstacles, Among::AllBut(t), cap)
                    .distance;
                // Each as its own query would give it: exact below its cap,
                // the cap itself above.
                let all = all.map_or(f64::NAN, |cap| {
                    let target = c
                        .clearance_among_below(g, self.obstacles, only, cap)
                        .distance;
                    o.min(target).min(cap)
                });
                [all, rest.map_or(f64::NAN, |cap| o.min(cap))]
            })
        });
        (everything, others)
    }

    /// The smallest certificate (validity slack) along `path`, sampled as
    /// [`Self::min_clearance_along`] (for choosing among paths, not for
    /// validity).
    pub fn min_slack_along(&self, path: &[Joints]) -> f64 {
        self.min_along(path, |fr, cap| {
            with_geometry(self.robot, fr, |g| self.slack_of(g, cap))
        })
    }

    /// The smallest `f(frames, cap)` over samples q every 2 mm of arm
    /// motion (`frames` q's DH frames, computed once per sample for `f` and
    /// the skip), `f` being exact below `cap` and at least `cap` otherwise
    /// (never above the true value), and changing no faster than the arm
    /// moves (a distance
    /// or a slack: 1-Lipschitz in the largest displacement of any point of
    /// the arm).
    ///
    /// Only samples that could lower the smallest value so far, `best`, are
    /// measured: each is measured below `best` + [`SKIP_WINDOW`], and when
    /// it is `v` there, the next samples, each at most `step` farther along
    /// the motion bound, keep more than `best` while `v − s·step` exceeds
    /// `best` by 1 µm, so they are skipped; as far again as the joint axes'
    /// speed bound at the sample ([`Robot::motion_bounds_at`] for the motion
    /// back to the window's start) allows, when that is farther. The skipped
    /// samples are all separated (only while `best` > 0), where `f` is exact
    /// to 1e-9, so
    /// measuring them would not have lowered `best`: the minimum is the one
    /// over every sample. The samples are visited from the end of the path
    /// back (the planners' paths end next to the tree, where the minimum
    /// is, so `best` is small early and most of the way back is skipped);
    /// they are the same configurations in either order.
    fn min_along(&self, path: &[Joints], f: impl Fn(&[Pose; 7], f64) -> f64) -> f64 {
        let [m] = self.min_along_each(path, |fr, [cap]| [cap.map_or(f64::NAN, |c| f(fr, c))]);
        m
    }

    /// [`Self::min_along`] of several functions over the same samples at
    /// once: `f(frames, caps)` measures function i below `caps[i]` where
    /// that is given (its value is ignored elsewhere). Each minimum walks
    /// the samples as [`Self::min_along`] would alone (the same samples,
    /// the same skips, so the same minimum); a sample two of them need has
    /// its frames, and its joint axes' speed bound, computed once.
    fn min_along_each<const N: usize>(
        &self,
        path: &[Joints],
        f: impl Fn(&[Pose; 7], [Option<f64>; N]) -> [f64; N],
    ) -> [f64; N] {
        let at = |q: &Joints, caps: [f64; N]| f(&self.robot.dh.frames(q), caps.map(Some));
        if path.len() < 2 {
            return path
                .first()
                .map_or([f64::INFINITY; N], |q| at(q, [f64::INFINITY; N]));
        }
        let mut walks = [Walk {
            best: f64::INFINITY,
            next: 0,
        }; N];
        for w in path.windows(2).rev() {
            let bound = self.robot.motion_bound(&w[0], &w[1]);
            let n = ((bound / 0.002).ceil() as usize).clamp(1, 20_000);
            let step = bound / n as f64;
            // Samples k = n, n − 1, …, 1 of this motion (k = n is its end),
            // each where some walk needs it next.
            walks.iter_mut().for_each(|walk| walk.next = n);
            while let Some(k) = walks.iter().map(|walk| walk.next).max().filter(|&k| k >= 1) {
                let q = lerp(&w[0], &w[1], k as f64 / n as f64);
                let frames = self.robot.dh.frames(&q);
                let caps = walks.map(|walk| (walk.next == k).then_some(walk.best + SKIP_WINDOW));
                let values = f(&frames, caps);
                // The joint axes' bound at this sample (usually ~2× tighter
                // than `step`'s): along the motion back to w[0] every point
                // moves at most this per unit of its parameter.
                let mut speed = None;
                let mut speed_back = || {
                    *speed.get_or_insert_with(|| {
                        let dq: [f64; 6] = std::array::from_fn(|j| w[0][j] - q[j]);
                        let axes = self.robot.axes_at(&frames);
                        self.robot.motion_bounds_at(&axes, &dq)[0]
                    })
                };
                for (walk, (cap, v)) in walks.iter_mut().zip(caps.iter().zip(values)) {
                    if cap.is_some() {
                        walk.take(v, k, n, step, &mut speed_back);
                    }
                }
            }
        }
        let last = at(&path[0], walks.map(|walk| walk.best + SKIP_WINDOW));
        std::array::from_fn(|i| walks[i].best.min(last[i]))
    }

    /// What blocks configuration `q` (`None` if it is valid): the first of
    /// a joint limit, a self-collision, an obstacle closer than it must be,
    /// or a self-clearance below twice the margin.
    pub fn blocker(&self, q: &Joints) -> Option<Blocker> {
        let r = self.robot;
        if let Some(i) = (0..6).find(|&i| q[i] < r.limits[i].0 || q[i] > r.limits[i].1) {
            return Some(Blocker::JointLimit {
                joint: i + 1,
                angle: q[i],
            });
        }
        count_evaluation();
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
        let (slack, worst) = self.obstacle_slack(&g, f64::INFINITY);
        if slack < 0.0
            && let Some((body, obstacle, need)) = worst
        {
            return Some(Blocker::Obstacle {
                body,
                obstacle: Some(obstacle),
                distance: slack + need,
                margin: need,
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
    /// An obstacle's name by its id: [`Self::obstacle`], or the walls.
    fn obstacle_of(&self, id: ObstacleId) -> String {
        match id {
            ObstacleId::Shape(i) => self.obstacle(i),
            ObstacleId::Walls => "the workspace walls".to_string(),
        }
    }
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
                let what = obstacle.map_or_else(|| "nothing".to_string(), |o| n.obstacle_of(o));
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

#[cfg(test)]
mod sync_tests {
    /// The validity checker may be shared across threads (OMPL's contract).
    #[test]
    fn arm_space_is_sync_and_send() {
        fn shared<T: Sync + Send>() {}
        shared::<super::ArmSpace<'static>>();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::TAU;

    use crate::arm::test_robot as robot;

    proptest! {
        #![proptest_config(kinoplan_testkit::proptest_config(512))]

        /// What the motion proof takes for its halves' first-order bounds
        /// is no smaller than what it would compute for them: at each end
        /// of a motion, the half's (along the half's own computed step) is
        /// at most half the whole's plus [`half_step_rounding`], and at the
        /// midpoint the two halves' differ by at most twice that; for steps
        /// from 1e-9 to 1 rad at joint values up to a turn either way (a
        /// tiny step far from zero is where the midpoint's rounding is
        /// largest against the step). Fails with the rounding left out
        /// (checked: the tiny steps).
        #[test]
        fn halves_take_at_least_their_first_order_bounds(
            p in prop::array::uniform6(-TAU..TAU),
            dir in prop::array::uniform6(-1.0..1.0f64),
            scale in prop::sample::select(vec![1e-9, 1e-6, 1e-3, 1.0]),
        ) {
            let r = robot();
            let q: Joints = std::array::from_fn(|j| p[j] + dir[j] * scale);
            let mid = lerp(&p, &q, 0.5);
            let rounding = half_step_rounding(&r, &p, &q, &mid);
            let axes = |x: &Joints| r.axes_at(&r.dh.frames(x));
            let (whole, left, right) =
                (Steps::between(&p, &q), Steps::between(&p, &mid), Steps::between(&mid, &q));
            let (at_p, at_q, at_mid) = (axes(&p), axes(&q), axes(&mid));
            let halved = |f: [f64; 7]| f.map(|v| 0.5 * v + rounding);
            let pairs = [
                (r.first_order_bounds(&at_p, &left.ab), halved(r.first_order_bounds(&at_p, &whole.ab))),
                (r.first_order_bounds(&at_q, &right.ba), halved(r.first_order_bounds(&at_q, &whole.ba))),
                (
                    r.first_order_bounds(&at_mid, &right.ab),
                    r.first_order_bounds(&at_mid, &left.ba).map(|v| v + 2.0 * rounding),
                ),
                (
                    r.first_order_bounds(&at_mid, &left.ba),
                    r.first_order_bounds(&at_mid, &right.ab).map(|v| v + 2.0 * rounding),
                ),
            ];
            for (k, (needed, taken)) in pairs.iter().enumerate() {
                for f in 0..7 {
                    prop_assert!(needed[f] <= taken[f], "case {} frame {}: {} > {}", k, f, needed[f], taken[f]);
                }
            }
        }
    }
}
