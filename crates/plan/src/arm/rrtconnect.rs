//! RRT-Connect (Kuffner & LaValle 2000) in joint space: one tree from home,
//! one from all goal configurations; each iteration extends one tree one step
//! towards a random sample and then greedily connects the other tree to the
//! new node; the trees swap roles. Every motion is proved valid by
//! [`ArmSpace::edge_is_valid`]. This is what OMPL and VAMP users expect as a
//! default; the path is then shortened by [`crate::arm::smooth`].
//!
//! Samples are uniform in the box spanning home and the goals in joint space,
//! grown by `sample_margin` radians per joint and clipped to the limits (the
//! UR5e's ±360° would otherwise waste most samples on wrapped copies).

use kinoplan_ur5::Joints;
use kinoplan_ur5::ik::displacement;
use rand::Rng;

use crate::arm::{ArmSpace, Certificate, lerp};
use crate::nn::KdTree;
use crate::sampling::uniform_in_joint_box;
use crate::tree::to_root;
use crate::{Budget, PlanError, PlanResult, PlanStats, Termination};

/// Settings of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct RrtConnectSettings {
    /// Largest joint-space step (Euclidean, rad).
    pub step: f64,
    /// Iteration budget.
    pub max_iterations: usize,
    /// Sampling box margin around home and the goals, rad per joint.
    pub sample_margin: f64,
}

impl Default for RrtConnectSettings {
    fn default() -> Self {
        Self {
            step: 0.15,
            max_iterations: 4000,
            sample_margin: 0.8,
        }
    }
}

struct Tree {
    q: Vec<Joints>,
    cert: Vec<Certificate>,
    parent: Vec<Option<usize>>,
    kd: KdTree<6>,
}

impl Tree {
    fn new() -> Self {
        Self {
            q: Vec::new(),
            cert: Vec::new(),
            parent: Vec::new(),
            kd: KdTree::new(),
        }
    }
    fn add(&mut self, q: Joints, c: Certificate, parent: Option<usize>) -> usize {
        let i = self.q.len();
        self.q.push(q);
        self.cert.push(c);
        self.parent.push(parent);
        self.kd.insert(q, i as u32);
        i
    }
    /// The configurations from node `i` back to this tree's root.
    fn to_root(&self, i: usize) -> Vec<Joints> {
        to_root(i, |k| self.parent[k])
            .into_iter()
            .map(|k| self.q[k])
            .collect()
    }
}

enum Step {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

fn extend(space: &ArmSpace, t: &mut Tree, target: &Joints, step: f64) -> Step {
    let Some((near, _)) = t.kd.nearest(target) else {
        return Step::Trapped;
    };
    let near = near as usize;
    let from = t.q[near];
    let d = displacement(&from, target);
    let (q, reached) = if d <= step {
        (*target, true)
    } else {
        (lerp(&from, target, step / d), false)
    };
    let bound = space.robot.motion_bound(&from, &q);
    let Some(c) = space.valid_certificate(&q, bound) else {
        return Step::Trapped;
    };
    if !space.edge_is_valid_from(&from, &q, &t.cert[near], &c) {
        return Step::Trapped;
    }
    let i = t.add(q, c, Some(near));
    if reached {
        Step::Reached(i)
    } else {
        Step::Advanced(i)
    }
}

/// Plan from `home` to any of `goals`; the path runs home → goal.
pub fn solve<R: Rng + ?Sized>(
    space: &ArmSpace,
    home: &Joints,
    goals: &[Joints],
    settings: &RrtConnectSettings,
    rng: &mut R,
    term: &Termination,
) -> Result<PlanResult<Joints>, PlanError> {
    let mut search = Search::new(space, home, goals, settings)?;
    loop {
        match search.step(rng, term) {
            Progress::Searching => {}
            Progress::Found(r) => return Ok(r),
            Progress::Failed(e) => return Err(e),
        }
    }
}

/// What one [`Search::step`] came to.
#[derive(Debug)]
pub enum Progress {
    /// No path yet; the search can go on.
    Searching,
    /// A path home → goal, with the search's statistics.
    Found(PlanResult<Joints>),
    /// The budget (iterations, or the termination's) is spent: the
    /// failure [`solve`] reports.
    Failed(PlanError),
}

/// An RRT-Connect search advanced one iteration at a time, so that a caller
/// can run several side by side (each with its own random stream) and stop
/// at the first that finds a path. [`solve`] is this search stepped until it
/// ends; stepping it to the end gives exactly what [`solve`] gives.
pub struct Search<'s> {
    space: &'s ArmSpace<'s>,
    start: Tree,
    goal: Tree,
    lo: Joints,
    hi: Joints,
    step: f64,
    max_iterations: usize,
    /// Whether `start` is the tree extended next.
    forward: bool,
    stats: PlanStats,
}

impl<'s> Search<'s> {
    /// A search from `home` to any of `goals` (both checked as [`solve`]
    /// checks them).
    pub fn new(
        space: &'s ArmSpace<'s>,
        home: &Joints,
        goals: &[Joints],
        settings: &RrtConnectSettings,
    ) -> Result<Self, PlanError> {
        let home_cert = space.check_query(home, goals)?;
        let mut start = Tree::new();
        start.add(*home, home_cert, None);
        let mut goal = Tree::new();
        for g in goals {
            goal.add(*g, space.certificate(g, f64::INFINITY), None);
        }
        let limits = &space.robot.limits;
        let (mut lo, mut hi) = (*home, *home);
        for g in goals {
            for j in 0..6 {
                lo[j] = lo[j].min(g[j]);
                hi[j] = hi[j].max(g[j]);
            }
        }
        for j in 0..6 {
            lo[j] = (lo[j] - settings.sample_margin).max(limits[j].0);
            hi[j] = (hi[j] + settings.sample_margin).min(limits[j].1);
        }
        Ok(Self {
            space,
            start,
            goal,
            lo,
            hi,
            step: settings.step,
            max_iterations: settings.max_iterations,
            forward: true,
            stats: PlanStats::default(),
        })
    }

    /// One iteration: extend one tree towards a sample drawn from `rng`,
    /// then connect the other tree to the new node. Once this has returned
    /// [`Progress::Found`] or [`Progress::Failed`] the search is over.
    pub fn step<R: Rng + ?Sized>(&mut self, rng: &mut R, term: &Termination) -> Progress {
        let space = self.space;
        if self.stats.iterations >= self.max_iterations
            || (self.stats.iterations.is_multiple_of(32) && term.expired())
        {
            return Progress::Failed(self.failure(term));
        }
        self.stats.iterations += 1;
        let sample: Joints = uniform_in_joint_box(&self.lo, &self.hi, rng);
        let (a, b) = if self.forward {
            (&mut self.start, &mut self.goal)
        } else {
            (&mut self.goal, &mut self.start)
        };
        let new = match extend(space, a, &sample, self.step) {
            Step::Trapped => {
                self.forward = !self.forward;
                return Progress::Searching;
            }
            Step::Reached(i) | Step::Advanced(i) => i,
        };
        let target = a.q[new];
        // Connect: extend b towards the new node until reached or trapped
        // (or out of time: a connect with a small step can be long).
        let mut steps = 0usize;
        let joined = loop {
            steps += 1;
            if steps.is_multiple_of(32) && term.expired() {
                break None;
            }
            match extend(space, b, &target, self.step) {
                Step::Reached(i) => break Some(i),
                Step::Advanced(_) => continue,
                Step::Trapped => break None,
            }
        };
        let Some(j) = joined else {
            self.forward = !self.forward;
            return Progress::Searching;
        };
        let (s_end, g_end) = if self.forward { (new, j) } else { (j, new) };
        let mut path = self.start.to_root(s_end);
        path.reverse();
        let tail = self.goal.to_root(g_end);
        path.extend(tail.into_iter().skip(1));
        Progress::Found(PlanResult {
            cost: space.tcp_length(&path),
            path,
            stats: self.stats_so_far(term),
        })
    }

    /// The statistics so far (iterations, nodes of both trees, the time
    /// `term` has measured): a finished search's are its result's.
    pub fn stats_so_far(&self, term: &Termination) -> PlanStats {
        PlanStats {
            nodes: self.start.q.len() + self.goal.q.len(),
            elapsed: term.elapsed(),
            ..self.stats
        }
    }

    fn failure(&self, term: &Termination) -> PlanError {
        PlanError::NoPath {
            budget: if term.expired() {
                term.budget()
            } else {
                Budget::Iterations(self.max_iterations)
            },
            stats: self.stats_so_far(term),
        }
    }
}
