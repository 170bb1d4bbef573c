//! Turn-constrained 3D RRT*, the fixed-wing paper's baseline (its reference \[21\]).
//!
//! Tree nodes carry a position, the unit direction they were entered with, and
//! their cost (path length from the start). One iteration:
//!
//! 1. sample a point uniformly in the workspace (shrunk by the safety radius),
//!    or the destination with probability `goal_bias`;
//! 2. **steer** from the nearest node (k-d tree) one step of r_s towards it,
//!    the yaw change clipped to ±θ_max and the pitch change to ±φ_max relative
//!    to that node's incoming direction (and the pitch to the climb bound);
//!    the new segment must keep the vehicle sphere clear;
//! 3. **choose parent** among the nodes within `neighbor_radius` (the paper:
//!    r_s): the cheapest whose edge to the new node is clear, at least r_s long,
//!    and admissible for the turn at that parent;
//! 4. **rewire** each neighbour m through the new node when that is cheaper and
//!    every turn stays admissible: the turn at the new node *and* the turns
//!    into all of m's children (m's incoming direction changes). Costs of m's
//!    subtree are updated.
//!
//! After `max_nodes` nodes (the paper: 1 000), the path is the cheapest
//! start→node→destination where the node can fly straight to the destination
//! (segment clear, turn and climb admissible). When no node can, the attempt is
//! re-run from scratch with the generator's continuing stream, up to
//! `max_reruns` times, as the paper does.

use kinoplan_fixedwing::{Scenario, Vec3, direction, wrap_angle, yaw_pitch};
use kinoplan_geom::Aabb;
use rand::{Rng, RngExt};

use crate::fw::space::FwSpace;
use crate::nn::KdTree;
use crate::sampling::uniform_in_box;
use crate::tree::to_root;
use crate::{Budget, PlanError, PlanResult, PlanStats, Termination};

/// Settings of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct RrtStarSettings {
    /// Tree nodes per attempt (the paper: 1 000).
    pub max_nodes: usize,
    /// Probability of sampling the destination.
    pub goal_bias: f64,
    /// Re-runs after a failed attempt.
    pub max_reruns: usize,
    /// Choose-parent and rewire radius, m (the paper: r_s).
    pub neighbor_radius: f64,
    /// Samples per attempt before the attempt gives up filling its tree.
    pub max_samples: usize,
}

impl Default for RrtStarSettings {
    /// The paper's baseline for the paper's vehicle (r_s = 15 m): 1 000
    /// nodes, 5 % goal bias, up to 100 re-runs, neighbours within r_s, at
    /// most 20 samples per node.
    fn default() -> Self {
        Self {
            max_nodes: 1000,
            goal_bias: 0.05,
            max_reruns: 100,
            neighbor_radius: 15.0,
            max_samples: 20_000,
        }
    }
}

/// A node of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeNode {
    /// Position, m.
    pub pos: Vec3,
    /// Unit direction of the edge into this node (the initial heading at the root).
    pub incoming: Vec3,
    /// Parent index (`None` at the root).
    pub parent: Option<u32>,
    /// Path length from the start, m.
    pub cost: f64,
    /// Children indices.
    pub children: Vec<u32>,
    /// `yaw_pitch(incoming)`, kept with it (steering needs it every sample).
    yaw_pitch: (f64, f64),
}

impl TreeNode {
    /// A node entered with unit direction `incoming`.
    fn new(pos: Vec3, incoming: Vec3, parent: Option<u32>, cost: f64) -> Self {
        Self {
            pos,
            incoming,
            parent,
            cost,
            children: Vec::new(),
            yaw_pitch: yaw_pitch(&incoming),
        }
    }
}

/// A turn-constrained RRT* tree in a scenario.
#[derive(Debug, Clone)]
pub struct Tree<'a> {
    space: FwSpace<'a>,
    nodes: Vec<TreeNode>,
    kd: KdTree<3>,
    scratch: Vec<u32>,
}

impl<'a> Tree<'a> {
    /// A tree holding only the start, entered with the initial heading.
    pub fn new(s: &'a Scenario, capacity: usize) -> Self {
        // Grown as needed beyond a modest start: `capacity` comes from a
        // user's node budget.
        let mut kd = KdTree::with_capacity(capacity.min(1 << 16));
        kd.insert(s.start.into(), 0);
        Self {
            space: FwSpace::new(s),
            nodes: vec![TreeNode::new(s.start, s.start_heading, None, 0.0)],
            kd,
            scratch: Vec::new(),
        }
    }

    /// The nodes; index 0 is the root.
    pub fn nodes(&self) -> &[TreeNode] {
        &self.nodes
    }

    /// The space the tree grows in.
    pub fn space(&self) -> &FwSpace<'a> {
        &self.space
    }

    /// One step of r_s from node `near` towards `target`, the heading change
    /// clipped to the turn limits and the pitch to the climb bound.
    pub(crate) fn steer(&self, near: u32, target: &Vec3) -> Vec3 {
        let v = self.space.vehicle();
        let n = &self.nodes[near as usize];
        let (yaw0, pitch0) = n.yaw_pitch;
        let (yaw_t, pitch_t) = yaw_pitch(&(target - n.pos));
        let cap = self.space.pitch_cap();
        let yaw = yaw0 + wrap_angle(yaw_t - yaw0).clamp(-v.theta_max(), v.theta_max());
        let pitch = pitch_t
            .clamp(pitch0 - v.phi_max(), pitch0 + v.phi_max())
            .clamp(-cap, cap);
        n.pos + direction(yaw, pitch) * v.step()
    }

    /// Add a node at `pos` reached from `near` (already checked), choosing the
    /// cheapest admissible parent among the neighbours, then rewire. Returns
    /// the new node's index.
    pub(crate) fn extend(&mut self, near: u32, pos: Vec3, radius: f64) -> u32 {
        let mut neighbors = std::mem::take(&mut self.scratch);
        neighbors.clear();
        self.kd.within(&pos.into(), radius, &mut neighbors);
        let mut parent = near;
        let mut cost =
            self.nodes[near as usize].cost + (pos - self.nodes[near as usize].pos).norm();
        for &c in &neighbors {
            if c == near {
                continue;
            }
            let cn = &self.nodes[c as usize];
            let through = cn.cost + (pos - cn.pos).norm();
            if through < cost
                && self
                    .space
                    .motion_is_valid(&cn.incoming, &cn.pos, &pos, false)
            {
                parent = c;
                cost = through;
            }
        }
        let idx = self.nodes.len() as u32;
        let incoming = (pos - self.nodes[parent as usize].pos).normalize();
        self.nodes
            .push(TreeNode::new(pos, incoming, Some(parent), cost));
        self.nodes[parent as usize].children.push(idx);
        self.kd.insert(pos.into(), idx);
        for &m in &neighbors {
            if m != parent && m != 0 {
                self.try_rewire(m, idx);
            }
        }
        self.scratch = neighbors;
        idx
    }

    /// Re-parent node `m` under node `via` if that is cheaper and keeps every
    /// turn admissible: at `via`, and from m's new incoming direction into each
    /// of m's children. Returns whether it did.
    pub(crate) fn try_rewire(&mut self, m: u32, via: u32) -> bool {
        let (mn, vn) = (&self.nodes[m as usize], &self.nodes[via as usize]);
        let d = mn.pos - vn.pos;
        let len = d.norm();
        let new_cost = vn.cost + len;
        if new_cost >= mn.cost - 1e-12 || mn.parent.is_none() {
            return false;
        }
        // `via` cannot be a descendant of m: its cost would exceed m's.
        if !self
            .space
            .motion_is_valid(&vn.incoming, &vn.pos, &mn.pos, false)
        {
            return false;
        }
        for &k in &mn.children {
            let to_child = self.nodes[k as usize].pos - mn.pos;
            if !self.space.turn_is_admissible(&d, &to_child) {
                return false;
            }
        }
        let old_parent = mn.parent.unwrap();
        let delta = new_cost - mn.cost;
        self.nodes[old_parent as usize].children.retain(|&c| c != m);
        self.nodes[via as usize].children.push(m);
        let node = &mut self.nodes[m as usize];
        node.parent = Some(via);
        node.incoming = d / len;
        node.yaw_pitch = yaw_pitch(&node.incoming);
        // Shift the costs of m's subtree.
        let mut stack = vec![m];
        while let Some(k) = stack.pop() {
            let n = &mut self.nodes[k as usize];
            n.cost += delta;
            stack.extend_from_slice(&n.children);
        }
        true
    }

    /// The cheapest path start → node → destination over the nodes that can
    /// fly straight to the destination, if any.
    pub fn best_path(&self) -> Option<(Vec<Vec3>, f64)> {
        let s = self.space.scenario();
        let mut order: Vec<(f64, u32)> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.cost + (s.goal - n.pos).norm(), i as u32))
            .collect();
        // A total order (ties by index), so the unstable sort is exact.
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (total, last) = order.into_iter().find(|&(_, i)| {
            let n = &self.nodes[i as usize];
            self.space.reaches_goal(&n.pos, &n.incoming)
        })?;
        let mut path: Vec<Vec3> =
            to_root(last as usize, |k| self.nodes[k].parent.map(|p| p as usize))
                .into_iter()
                .rev()
                .map(|k| self.nodes[k].pos)
                .collect();
        path.push(s.goal);
        Some((path, total))
    }
}

fn sample<R: Rng + ?Sized>(s: &Scenario, goal_bias: f64, rng: &mut R) -> Vec3 {
    if rng.random::<f64>() < goal_bias {
        return s.goal;
    }
    let r = s.vehicle.safety_radius;
    let free = Aabb::new(
        s.workspace.min.add_scalar(r),
        s.workspace.max.add_scalar(-r),
    );
    uniform_in_box(&free, rng)
}

/// Grow one tree of up to `max_nodes` nodes (one attempt). Returns the tree
/// and the number of samples drawn; stops early when `term` expires.
pub fn grow<'a, R: Rng + ?Sized>(
    s: &'a Scenario,
    settings: &RrtStarSettings,
    rng: &mut R,
    term: &Termination,
) -> (Tree<'a>, usize) {
    let mut tree = Tree::new(s, settings.max_nodes);
    let mut samples = 0;
    while tree.nodes.len() < settings.max_nodes && samples < settings.max_samples {
        if samples % 64 == 0 && term.expired() {
            break;
        }
        samples += 1;
        let x = sample(s, settings.goal_bias, rng);
        let Some((near, _)) = tree.kd.nearest(&x.into()) else {
            break;
        };
        let pos = tree.steer(near, &x);
        if !tree
            .space
            .segment_is_clear(&tree.nodes[near as usize].pos, &pos)
        {
            continue;
        }
        tree.extend(near, pos, settings.neighbor_radius);
    }
    (tree, samples)
}

/// Plan with turn-constrained RRT*: attempts of `max_nodes` nodes, re-run up
/// to `max_reruns` times until one yields a path.
pub fn solve<R: Rng + ?Sized>(
    s: &Scenario,
    settings: &RrtStarSettings,
    rng: &mut R,
    term: &Termination,
) -> Result<PlanResult<Vec3>, PlanError> {
    let mut stats = PlanStats::default();
    for attempt in 0..=settings.max_reruns {
        let (tree, samples) = grow(s, settings, rng, term);
        stats.iterations += samples;
        stats.nodes += tree.nodes.len();
        stats.restarts = attempt;
        if let Some((path, cost)) = tree.best_path() {
            stats.elapsed = term.elapsed();
            return Ok(PlanResult { path, cost, stats });
        }
        if term.expired() {
            stats.elapsed = term.elapsed();
            return Err(PlanError::NoPath {
                budget: term.budget(),
                stats,
            });
        }
    }
    stats.elapsed = term.elapsed();
    Err(PlanError::NoPath {
        budget: Budget::Restarts(settings.max_reruns),
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_fixedwing::Vehicle;

    /// The paper's airframe with a 20° climb bound.
    fn climbing() -> Vehicle {
        Vehicle {
            max_climb: Some(20f64.to_radians()),
            ..Vehicle::paper()
        }
    }

    fn open_scenario() -> Scenario {
        crate::fw::open_box(
            Vec3::new(1000.0, 1000.0, 200.0),
            climbing(),
            Vec3::new(100.0, 100.0, 100.0),
            Vec3::new(900.0, 900.0, 100.0),
        )
    }

    /// Issue 10's "O(log n) per iteration": the work of the nearest query
    /// (k-d tree nodes visited) as the tree grows from 10 000 to 80 000
    /// nodes in an open 1.8 km × 1.8 km × 200 m box (scenario 1's), uniform
    /// samples, no goal bias. log n grows ×1.23 over that range, n^(1/3)
    /// ×2: measured ×1.09 (40.6 → 44.1 visits; pruning by the split planes
    /// alone, 89 → 83). Wall time per sample grows more (about ×2 in
    /// `cargo bench -p kinoplan-study --bench planners -- rrtstar_growth`):
    /// the tree outgrows the caches.
    #[test]
    fn nearest_work_per_sample_grows_as_log_n() {
        use rand::SeedableRng;
        let s = crate::fw::open_box(
            Vec3::new(1800.0, 1800.0, 200.0),
            climbing(),
            Vec3::new(30.0, 30.0, 30.0),
            Vec3::new(1700.0, 1700.0, 30.0),
        );
        let visits = |n: usize| {
            let set = RrtStarSettings {
                max_nodes: n,
                goal_bias: 0.0,
                max_reruns: 0,
                neighbor_radius: s.vehicle.step(),
                max_samples: 100 * n,
            };
            crate::nn::visits::VISITS.with(|v| v.set(0));
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
            let (tree, samples) = grow(&s, &set, &mut rng, &Termination::none());
            assert_eq!(tree.nodes().len(), n);
            crate::nn::visits::VISITS.with(|v| v.get()) as f64 / samples as f64
        };
        let (small, large) = (visits(10_000), visits(80_000));
        eprintln!("visits per nearest: {small:.1} at 10 000 nodes, {large:.1} at 80 000");
        assert!(large < 1.4 * small, "{small} → {large}");
        // The subtrees' bounding boxes: half the split planes' visits.
        assert!(large < 60.0, "{large}");
    }

    fn yawed(deg: f64) -> Vec3 {
        direction(deg.to_radians(), 0.0)
    }

    /// Builds root → A → B with a sharp (but admissible) left turn at A, then
    /// offers A a cheaper parent N whose edge would turn A's heading right:
    /// the turn A → B would then exceed θ_max, so the rewire must be refused.
    #[test]
    fn rewiring_never_breaks_a_childs_turn() {
        let s = open_scenario();
        let mut t = Tree::new(&s, 16);
        let r_s = 15.0;
        let root = s.start;
        // A: 30 m ahead of the start, reached through an intermediate node.
        let p1 = root + yawed(0.0) * r_s;
        let i1 = t.extend(0, p1, 0.0);
        let a = p1 + yawed(0.0) * r_s;
        let ia = t.extend(i1, a, 0.0);
        // B: 18° left of A's heading (θ_max ≈ 19.1°).
        let b = a + yawed(18.0) * r_s;
        let ib = t.extend(ia, b, 0.0);
        for k in [i1, ia, ib] {
            let (n, p) = (
                &t.nodes[k as usize],
                &t.nodes[t.nodes[k as usize].parent.unwrap() as usize],
            );
            assert!(t.space.motion_is_valid(&p.incoming, &p.pos, &n.pos, false));
        }
        // N: placed so that N → A is 15 m and heads 10° to the right, and
        // N is cheaper to reach (a direct node from the root, costing less).
        let n_pos = a - yawed(-10.0) * r_s;
        let n = {
            let idx = t.nodes.len() as u32;
            t.nodes
                .push(TreeNode::new(n_pos, yawed(-10.0), Some(0), 1.0));
            t.nodes[0].children.push(idx);
            idx
        };
        let before = t.nodes.clone();
        // The edge N → A itself is admissible, and cheaper...
        assert!(t.space.motion_is_valid(&yawed(-10.0), &n_pos, &a, false));
        assert!(t.nodes[n as usize].cost + r_s < t.nodes[ia as usize].cost);
        // ...but A's heading would change by −10°, making the turn into B 28°.
        assert!(!t.try_rewire(ia, n));
        assert_eq!(
            t.nodes, before,
            "a refused rewire leaves the tree unchanged"
        );

        // Without the child B the same rewire is allowed, and costs update.
        t.nodes[ia as usize].children.clear();
        t.nodes[ib as usize].parent = None;
        assert!(t.try_rewire(ia, n));
        assert_eq!(t.nodes[ia as usize].parent, Some(n));
        assert!((t.nodes[ia as usize].cost - (1.0 + r_s)).abs() < 1e-9);
        assert!((t.nodes[ia as usize].incoming - yawed(-10.0)).norm() < 1e-12);
    }

    #[test]
    fn steer_clips_to_the_turn_limits() {
        let s = open_scenario();
        let t = Tree::new(&s, 4);
        // Target straight behind and above: the step turns by exactly θ_max, φ_max.
        let p = t.steer(0, &(s.start + Vec3::new(-100.0, 1.0, 100.0)));
        let d = p - s.start;
        assert!((d.norm() - 15.0).abs() < 1e-9);
        let (yaw, pitch) = yaw_pitch(&d);
        assert!((yaw - s.vehicle.theta_max()).abs() < 1e-12);
        assert!((pitch - s.vehicle.phi_max()).abs() < 1e-12);
        assert!(s.vehicle.turn_is_admissible(&s.start_heading, &d));
    }
}
