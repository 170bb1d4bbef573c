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
    let c = space.certificate(&q, bound);
    if c.slack < 0.0 || !space.edge_is_valid_from(&from, &q, &t.cert[near], &c) {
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
    let mut stats = PlanStats::default();
    let mut forward = true; // `start` is the tree extended first
    while stats.iterations < settings.max_iterations {
        if stats.iterations % 32 == 0 && term.expired() {
            break;
        }
        stats.iterations += 1;
        let sample: Joints = uniform_in_joint_box(&lo, &hi, rng);
        let (a, b) = if forward {
            (&mut start, &mut goal)
        } else {
            (&mut goal, &mut start)
        };
        let new = match extend(space, a, &sample, settings.step) {
            Step::Trapped => {
                forward = !forward;
                continue;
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
            match extend(space, b, &target, settings.step) {
                Step::Reached(i) => break Some(i),
                Step::Advanced(_) => continue,
                Step::Trapped => break None,
            }
        };
        if let Some(j) = joined {
            let (s_end, g_end) = if forward { (new, j) } else { (j, new) };
            let mut path = start.to_root(s_end);
            path.reverse();
            let tail = goal.to_root(g_end);
            path.extend(tail.into_iter().skip(1));
            stats.nodes = start.q.len() + goal.q.len();
            stats.elapsed = term.elapsed();
            return Ok(PlanResult {
                cost: space.tcp_length(&path),
                path,
                stats,
            });
        }
        forward = !forward;
    }
    stats.nodes = start.q.len() + goal.q.len();
    stats.elapsed = term.elapsed();
    Err(PlanError::NoPath {
        budget: if term.expired() {
            term.budget()
        } else {
            Budget::Iterations(settings.max_iterations)
        },
        stats,
    })
}
