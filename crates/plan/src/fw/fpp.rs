//! FPP, the fixed-wing paper's "simulated vehicle" planner (Algorithms 1–3 of
//! `fixed-wing-3d-path-planner.txt`).
//!
//! * **Algorithm 1** ([`motion_points`]): at a new node n with incoming
//!   direction V (for the first node, the initial heading) of yaw ψ and pitch
//!   θ, draw q directions ψ_j = ψ + (2u−1)·θ_max, θ_j = θ + (2u'−1)·φ_max and
//!   the candidates p_n + r_s·d(ψ_j, θ_j) on the node's sensing sphere. A
//!   candidate is a *motion point* when the segment from p_n keeps the vehicle
//!   sphere (radius r) clear of every obstacle and wall. Motion points are kept
//!   sorted by distance to the destination D.
//! * **Algorithm 2** (the move in [`solve`]): take the open node nearest to D,
//!   pop its motion point nearest to D, spawn a node there with that parent
//!   (unless a node already stands there). A node without motion points is
//!   closed; when no node is open, the search restarts from scratch with the
//!   generator's continuing (fresh) stream.
//! * **Algorithm 3** (the loop in [`solve`]): stop when a new node n can fly
//!   straight to D: segment n→D safe and the turn from V(n) to D − n within
//!   θ_max / φ_max. The path is read back through the parents.
//!
//! Implementation notes that keep the paper's behaviour exact:
//! * candidates are drawn at spawn time, in the paper's order, but their
//!   segment test is done lazily when popped: the node then pops its next
//!   nearest candidate, exactly as if the unsafe ones had been filtered first
//!   (same nodes, same random stream), at a fraction of the cost;
//! * pitch draws are clipped to the climb bound `max_climb` where one is set
//!   (the paper has none), and to ±85° otherwise so that yaw stays defined;
//! * a node's candidate steps (each r_s long) are tested against the
//!   obstacles that can come within the safety radius of the ball of r_s
//!   around it ([`FwSpace::near`], found once per node expanded): the same
//!   exact test, on the few shapes that can matter;
//! * the candidates are sorted by integer keys with the order of a stable
//!   `total_cmp` sort (ties in draw order), as the paper's list is kept.
//!
//! One optional improvement, [`Merge`]: a node within a small distance *and*
//! heading of an existing node is treated as that node (a duplicate), which
//! stops the greedy search from re-expanding the same pocket in front of an
//! obstacle. With `merge: None` the paper's exact duplicate test is used.
//!
//! Two more, for completeness, on restarts only (the first attempt stays the
//! paper's algorithm exactly): the paper restarts from scratch, so a restart
//! repeats the greedy dead end with new draws of the same kind.
//! * [`FppSettings::resample`]: from the first restart on, a node also gets
//!   the six hardest turns (ψ ± θ_max at θ − φ_max, θ, θ + φ_max) as
//!   candidates, and a node whose candidates are used up draws fresh ones
//!   (up to `resample` times, and once per restart so far) before it is
//!   closed.
//! * [`FppSettings::refine_merge_from`]: from that restart on, restarts cycle
//!   the merge grid through finer resolutions, each finer attempt bounded by
//!   the nodes of all attempts before it.
//!
//! On the first 3 000 generated stress scenarios (`cargo xtask stress`) FPP
//! then solves every scenario RRT* solves (on the first 1 000: 11 it did not
//! with neither, 4 with the resampling and only the two level extremes); on
//! the next 1 000, run later, all but 3 (see the README).

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

use kinoplan_fixedwing::{Scenario, Vec3, direction, yaw_pitch};
use rand::{Rng, RngExt};

use crate::fw::space::FwSpace;
use crate::tree::to_root;
use crate::{Budget, PlanError, PlanResult, PlanStats, Termination};

/// Node merging: a duplicate is a node within `distance` of an existing node
/// whose incoming direction is within `heading` of that node's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Merge {
    /// Distance, m (> 0).
    pub distance: f64,
    /// Heading difference, radians.
    pub heading: f64,
}

impl Merge {
    /// Distance and heading both multiplied by `factor`.
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            distance: self.distance * factor,
            heading: self.heading * factor,
        }
    }
}

/// Settings of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct FppSettings {
    /// q: candidates drawn per node (paper value lost; default 16).
    pub motion_points: usize,
    /// Total nodes over all restarts.
    pub max_nodes: usize,
    /// Restarts allowed after the first attempt.
    pub max_restarts: usize,
    /// Node merging, or `None` for the paper's exact duplicate test.
    pub merge: Option<Merge>,
    /// Beyond the paper, from the first restart on: a node whose motion
    /// points are used up draws q fresh ones, up to this many times (and at
    /// most once per restart so far), before it is closed. The first
    /// attempt is the paper's algorithm exactly; a restart no longer repeats
    /// the same greedy dead end with the same few candidates per node. With
    /// `resample > 0` every node of a restart also gets the six hardest
    /// turns as candidates.
    pub resample: usize,
    /// Beyond the paper: from this restart on (0: never), the merge grid is
    /// refined on restarts, its distance and heading cycling through
    /// [`REFINE_SCALES`] (×0.7, ×0.49, ×1, ×0.7, …), and a refined attempt
    /// ends after as many nodes as all attempts before it together (at
    /// least [`REFINED_ATTEMPT_MIN_NODES`]), so the finer search cannot spend
    /// the whole node budget in one pocket. A coarse merge can join the only
    /// state that threads a gap with a neighbour that cannot (stress
    /// scenario 418); the earlier restarts stay coarse, as they solve the
    /// common hard case faster.
    pub refine_merge_from: usize,
}

impl Default for FppSettings {
    /// The defaults of the scenario file's `[fpp]` table, with merging at
    /// r_s / 2 and θ_max / 2 for the paper's vehicle (r_s = 15 m, θ_max = 1/3).
    fn default() -> Self {
        Self {
            motion_points: 16,
            max_nodes: 200_000,
            max_restarts: 50,
            merge: Some(Merge {
                distance: 7.5,
                heading: 1.0 / 6.0,
            }),
            resample: 8,
            refine_merge_from: 10,
        }
    }
}

impl FppSettings {
    /// The paper's exact algorithm: no merging and no resampling, otherwise
    /// the given budgets.
    pub fn paper_exact(mut self) -> Self {
        self.merge = None;
        self.resample = 0;
        self.refine_merge_from = 0;
        self
    }
}

struct Node {
    pos: Vec3,
    /// Unit incoming direction (the initial heading for the root).
    incoming: Vec3,
    parent: Option<u32>,
    /// Unchecked candidates, sorted by distance to D, farthest first (pop = nearest).
    candidates: Vec<Vec3>,
    /// Times its candidates were drawn afresh ([`FppSettings::resample`]).
    resamples: usize,
}

/// Open-list entry: a node with motion points left, ordered nearest to D
/// first (ties broken by the lower node index).
#[derive(PartialEq)]
struct OpenNode {
    /// Distance from the node to D, m.
    to_goal: f64,
    /// The node's index.
    node: u32,
}
impl Eq for OpenNode {}
impl PartialOrd for OpenNode {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for OpenNode {
    fn cmp(&self, o: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        o.to_goal
            .total_cmp(&self.to_goal)
            .then(o.node.cmp(&self.node))
    }
}

/// A multiply-rotate hasher for small integer keys (the grid cells and
/// position bits are not attacker-controlled, so SipHash buys nothing here).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut w = [0u8; 8];
            w[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(w));
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
}

type FastBuild = BuildHasherDefault<CellHasher>;

/// A grid cell or a position's bits as a hash key, hashed as one word (the
/// derived hash of a `[i64; 3]` goes through the byte-slice path).
#[derive(Clone, Copy, PartialEq, Eq)]
struct Key([u64; 3]);

impl std::hash::Hash for Key {
    fn hash<H: Hasher>(&self, state: &mut H) {
        let [x, y, z] = self.0;
        state.write_u64(
            x.wrapping_mul(0x9e37_79b9_7f4a_7c15)
                ^ y.wrapping_mul(0xc2b2_ae3d_27d4_eb4f).rotate_left(21)
                ^ z.wrapping_mul(0x1656_67b1_9e37_79f9).rotate_left(42),
        );
    }
}

/// Duplicate detection: exact positions (the paper) or a merge grid.
enum Duplicates {
    Exact(HashSet<Key, FastBuild>),
    Grid {
        merge: Merge,
        cos_heading: f64,
        /// The grid's cell size, m: twice the merge distance, so that the
        /// ball of that radius around a node meets 2×2×2 cells (3 per axis at
        /// a boundary).
        size: f64,
        /// Per cell, the last entry of the nodes whose balls meet it: a node
        /// is listed in every cell its ball meets, so a query looks in the
        /// cell of its point only.
        heads: HashMap<Key, u32, FastBuild>,
        /// The cells' lists: (node, previous entry of the same cell or
        /// `u32::MAX`).
        entries: Vec<(u32, u32)>,
    },
}

impl Duplicates {
    fn new(merge: Option<Merge>) -> Self {
        match merge {
            None => Duplicates::Exact(HashSet::default()),
            Some(m) => Duplicates::Grid {
                merge: m,
                cos_heading: m.heading.cos(),
                size: 2.0 * m.distance,
                heads: HashMap::default(),
                entries: Vec::new(),
            },
        }
    }

    /// Empty, for merging `merge` (kept allocations when it is unchanged).
    fn reset(&mut self, merge: Option<Merge>) {
        match self {
            Duplicates::Exact(s) if merge.is_none() => s.clear(),
            Duplicates::Grid {
                merge: m,
                heads,
                entries,
                ..
            } if Some(*m) == merge => {
                heads.clear();
                entries.clear();
            }
            _ => *self = Self::new(merge),
        }
    }

    fn bits(p: &Vec3) -> Key {
        Key([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
    }

    fn cell(p: &Vec3, size: f64) -> [i64; 3] {
        [p.x, p.y, p.z].map(|v| floor_i64(v / size))
    }

    fn key(c: [i64; 3]) -> Key {
        Key(c.map(|v| v as u64))
    }

    /// Is there already a node like (`p`, `heading`)?
    fn contains(&self, nodes: &[Node], p: &Vec3, heading: &Vec3) -> bool {
        match self {
            Duplicates::Exact(s) => s.contains(&Self::bits(p)),
            Duplicates::Grid {
                merge,
                cos_heading,
                size,
                heads,
                entries,
            } => {
                let Some(&head) = heads.get(&Self::key(Self::cell(p, *size))) else {
                    return false;
                };
                let mut e = head;
                while e != u32::MAX {
                    let (i, before) = entries[e as usize];
                    let n = &nodes[i as usize];
                    if (n.pos - p).norm_squared() <= merge.distance * merge.distance
                        && n.incoming.dot(heading) >= *cos_heading
                    {
                        return true;
                    }
                    e = before;
                }
                false
            }
        }
    }

    /// Record node `index` at `p`.
    fn insert(&mut self, p: &Vec3, index: u32) {
        match self {
            Duplicates::Exact(s) => {
                s.insert(Self::bits(p));
            }
            Duplicates::Grid {
                merge,
                size,
                heads,
                entries,
                ..
            } => {
                // Every cell the ball of radius `distance` around p meets is
                // among those spanned by p ± distance (2×2×2, a third per
                // axis only at a boundary), and a point within `distance` of
                // p lies in one of them; the reach is padded by 1e-9 of
                // itself so that rounding cannot put such a point outside.
                let reach = merge.distance * (1.0 + 1e-9);
                let lo = Self::cell(&p.add_scalar(-reach), *size);
                let hi = Self::cell(&p.add_scalar(reach), *size);
                for x in lo[0]..=hi[0] {
                    for y in lo[1]..=hi[1] {
                        for z in lo[2]..=hi[2] {
                            let head = heads.entry(Self::key([x, y, z])).or_insert(u32::MAX);
                            entries.push((index, *head));
                            *head = (entries.len() - 1) as u32;
                        }
                    }
                }
            }
        }
    }
}

/// ⌊v⌋ as an integer (saturating, as `as` casts do), without a libm call
/// on targets without a rounding instruction.
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// `x`'s place in the order of [`f64::total_cmp`], as an unsigned integer.
#[inline]
fn total_order_key(x: f64) -> u64 {
    let b = x.to_bits() as i64;
    ((b ^ (((b >> 63) as u64) >> 1) as i64) as u64) ^ (1 << 63)
}

/// The points of `draws` sorted by their distances, farthest first, equal
/// distances in draw order: the order of a stable sort by
/// [`f64::total_cmp`], found by a stable sort of integer keys (`keys` is
/// scratch).
fn farthest_first(draws: &[(f64, Vec3)], keys: &mut Vec<(u64, u32)>) -> Vec<Vec3> {
    keys.clear();
    keys.extend(
        draws
            .iter()
            .enumerate()
            .map(|(k, (d, _))| (!total_order_key(*d), k as u32)),
    );
    keys.sort_by_key(|&(d, _)| d);
    keys.iter().map(|&(_, k)| draws[k as usize].1).collect()
}

/// Algorithm 1's draws: the `q` candidates of a node at `pos` with incoming
/// unit direction `incoming`, each with its distance to the destination, in
/// draw order (appended to `out`).
fn draw<R: Rng + ?Sized>(
    space: &FwSpace,
    pos: &Vec3,
    incoming: &Vec3,
    q: usize,
    rng: &mut R,
    out: &mut Vec<(f64, Vec3)>,
) {
    let s = space.scenario();
    let v = &s.vehicle;
    let (yaw, pitch) = yaw_pitch(incoming);
    let cap = space.pitch_cap();
    let (theta_max, phi_max, r_s) = (v.theta_max(), v.phi_max(), v.step());
    let lo = (pitch - phi_max).max(-cap);
    let hi = (pitch + phi_max).min(cap);
    out.extend((0..q).map(|_| {
        let u: f64 = rng.random();
        let w: f64 = rng.random();
        let yaw_j = yaw + (2.0 * u - 1.0) * theta_max;
        let pitch_j = if hi > lo { lo + w * (hi - lo) } else { lo };
        let p = pos + direction(yaw_j, pitch_j) * r_s;
        ((p - s.goal).norm(), p)
    }));
}

/// Algorithm 1: draw the `q` candidate motion points of a node at `pos` with
/// incoming unit direction `incoming`, sorted farthest-from-`goal` first.
///
/// The segment test is left to the caller (done lazily when a candidate is
/// popped); every candidate returned is at distance r_s and within the turn
/// and climb limits.
pub fn motion_points<R: Rng + ?Sized>(
    space: &FwSpace,
    pos: &Vec3,
    incoming: &Vec3,
    q: usize,
    rng: &mut R,
) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(q);
    draw(space, pos, incoming, q, rng, &mut out);
    farthest_first(&out, &mut Vec::new())
}

/// Algorithm 1's draws, and from the first restart on (`extremes`) also the
/// six hardest turns: yaw ψ ± θ_max, each at pitch θ − φ_max, θ and
/// θ + φ_max (clipped to the climb bound), the corners and side midpoints of
/// the admissible turn box. Escaping a wall ahead needs a run of them, which
/// uniform draws rarely give (RRT*'s clipped steering gives them whenever
/// its sample lies behind): a start 34 m from a wall, heading into it,
/// turns away in time only by turning and climbing at both limits at once
/// (stress scenario 340).
///
/// Sorted as one list, farthest first, equal distances in draw order (the
/// extremes after the draws): the order of sorting the draws and then
/// sorting again with the extremes appended, as the paper's list is kept.
fn candidates<R: Rng + ?Sized>(
    space: &FwSpace,
    pos: &Vec3,
    incoming: &Vec3,
    q: usize,
    extremes: bool,
    rng: &mut R,
    scratch: &mut Scratch,
) -> Vec<Vec3> {
    let c = &mut scratch.draws;
    c.clear();
    draw(space, pos, incoming, q, rng, c);
    if extremes {
        let s = space.scenario();
        let (yaw, pitch) = yaw_pitch(incoming);
        let cap = space.pitch_cap();
        let (theta, phi, r_s) = (s.vehicle.theta_max(), s.vehicle.phi_max(), s.vehicle.step());
        for side in [-1.0, 1.0] {
            for dp in [-phi, 0.0, phi] {
                let p = pos + direction(yaw + side * theta, (pitch + dp).clamp(-cap, cap)) * r_s;
                c.push(((p - s.goal).norm(), p));
            }
        }
    }
    farthest_first(c, &mut scratch.keys)
}

/// Buffers [`candidates`] reuses from node to node.
#[derive(Default)]
struct Scratch {
    draws: Vec<(f64, Vec3)>,
    keys: Vec<(u64, u32)>,
}

/// The merge resolutions a refined search cycles through
/// ([`FppSettings::refine_merge_from`]): factors on the merge distance and
/// heading, starting with the second.
pub const REFINE_SCALES: [f64; 3] = [1.0, 0.7, 0.49];

/// The least node budget of one refined attempt
/// ([`FppSettings::refine_merge_from`]).
pub const REFINED_ATTEMPT_MIN_NODES: usize = 1024;

/// The merge-grid factor of the attempt after `restarts` restarts
/// ([`FppSettings::refine_merge_from`]).
fn refine_scale(settings: &FppSettings, restarts: usize) -> f64 {
    let from = settings.refine_merge_from;
    if from == 0 || restarts < from || settings.merge.is_none() {
        return 1.0;
    }
    REFINE_SCALES[(restarts - from + 1) % REFINE_SCALES.len()]
}

/// Plan a flyable path from the scenario's start to its destination.
///
/// Returns the waypoints (start, the nodes, destination), their length and the
/// search statistics; or [`PlanError::NoPath`] naming the budget that ran out
/// (`max_nodes`, `max_restarts`, or `term`'s time limit, whichever is first).
pub fn solve<R: Rng + ?Sized>(
    s: &Scenario,
    settings: &FppSettings,
    rng: &mut R,
    term: &Termination,
) -> Result<PlanResult<Vec3>, PlanError> {
    let space = FwSpace::new(s);
    let r = s.vehicle.safety_radius;
    if !space.state_is_valid(&s.start) {
        return Err(PlanError::InvalidStart {
            clearance: space.clearance(&s.start),
            required: r,
        });
    }
    if !space.state_is_valid(&s.goal) {
        return Err(PlanError::InvalidGoal {
            clearance: space.clearance(&s.goal),
            required: r,
        });
    }
    let q = settings.motion_points;
    let mut stats = PlanStats::default();
    let mut nodes: Vec<Node> = Vec::new();
    let mut open: BinaryHeap<OpenNode> = BinaryHeap::new();
    let mut dups = Duplicates::new(settings.merge);
    let mut scratch = Scratch::default();
    // The obstacles near the node being expanded (it is often expanded
    // several times in a row), for its candidates' segment tests.
    let mut near: (Option<u32>, Vec<usize>) = (None, Vec::new());

    let finish = |nodes: &[Node], last: u32, stats: PlanStats| {
        let mut path: Vec<Vec3> = to_root(last as usize, |k| nodes[k].parent.map(|p| p as usize))
            .into_iter()
            .rev()
            .map(|k| nodes[k].pos)
            .collect();
        path.push(s.goal);
        let cost = path.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        PlanResult {
            path,
            cost,
            stats: PlanStats {
                elapsed: term.elapsed(),
                ..stats
            },
        }
    };

    'attempt: loop {
        // Beyond the paper, from the first restart on (the first attempt is
        // the paper's algorithm exactly).
        let later = settings.resample > 0 && stats.restarts > 0;

        // Algorithm 3: the first node at the start, with the initial heading.
        nodes.clear();
        open.clear();
        // Node indices start again: the cached neighbourhood is not theirs.
        near.0 = None;
        // Beyond the paper: a finer merge grid on some later restarts, each
        // such attempt bounded by the nodes of all attempts before it.
        let scale = refine_scale(settings, stats.restarts);
        let attempt_nodes = if scale < 1.0 {
            stats.nodes.max(REFINED_ATTEMPT_MIN_NODES)
        } else {
            usize::MAX
        };
        dups.reset(settings.merge.map(|m| m.scaled(scale)));
        let root = Node {
            pos: s.start,
            incoming: s.start_heading,
            parent: None,
            candidates: candidates(
                &space,
                &s.start,
                &s.start_heading,
                q,
                later,
                rng,
                &mut scratch,
            ),
            resamples: 0,
        };
        dups.insert(&root.pos, 0);
        nodes.push(root);
        stats.nodes += 1;
        if space.reaches_goal(&s.start, &s.start_heading) {
            return Ok(finish(&nodes, 0, stats));
        }
        open.push(OpenNode {
            to_goal: (s.start - s.goal).norm(),
            node: 0,
        });

        loop {
            if stats.nodes >= settings.max_nodes {
                stats.elapsed = term.elapsed();
                return Err(PlanError::NoPath {
                    budget: Budget::Nodes(settings.max_nodes),
                    stats,
                });
            }
            if stats.iterations % 64 == 0 && term.expired() {
                stats.elapsed = term.elapsed();
                return Err(PlanError::NoPath {
                    budget: term.budget(),
                    stats,
                });
            }
            // Algorithm 2: the open node nearest to D and its nearest safe
            // motion point.
            let top = if nodes.len() < attempt_nodes {
                open.peek()
            } else {
                None
            };
            let Some(&OpenNode { node: best, .. }) = top else {
                if stats.restarts >= settings.max_restarts {
                    stats.elapsed = term.elapsed();
                    return Err(PlanError::NoPath {
                        budget: Budget::Restarts(settings.max_restarts),
                        stats,
                    });
                }
                stats.restarts += 1;
                continue 'attempt;
            };
            stats.iterations += 1;
            let parent = &mut nodes[best as usize];
            let from = parent.pos;
            if near.0 != Some(best) {
                space.near(&from, s.vehicle.step(), &mut near.1);
                near.0 = Some(best);
            }
            let mut next = None;
            while let Some(c) = parent.candidates.pop() {
                if space.segment_is_clear_among(&from, &c, &near.1) {
                    next = Some(c);
                    break;
                }
            }
            if parent.candidates.is_empty() {
                let allowed = settings.resample.min(stats.restarts);
                if parent.resamples < allowed {
                    parent.resamples += 1;
                    let (pos, incoming) = (parent.pos, parent.incoming);
                    nodes[best as usize].candidates =
                        candidates(&space, &pos, &incoming, q, later, rng, &mut scratch);
                } else {
                    open.pop();
                }
            }
            let Some(p) = next else { continue };
            let incoming = (p - from).normalize();
            if dups.contains(&nodes, &p, &incoming) {
                continue;
            }
            let idx = nodes.len() as u32;
            let candidates = candidates(&space, &p, &incoming, q, later, rng, &mut scratch);
            nodes.push(Node {
                pos: p,
                incoming,
                parent: Some(best),
                candidates,
                resamples: 0,
            });
            dups.insert(&p, idx);
            stats.nodes += 1;
            if space.reaches_goal(&p, &incoming) {
                return Ok(finish(&nodes, idx, stats));
            }
            open.push(OpenNode {
                to_goal: (p - s.goal).norm(),
                node: idx,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_fixedwing::{Vehicle, wrap_angle};
    use rand::SeedableRng;

    fn open_scenario() -> Scenario {
        crate::fw::open_box(
            Vec3::repeat(200.0),
            Vehicle::paper(),
            Vec3::repeat(20.0),
            Vec3::repeat(180.0),
        )
    }

    #[test]
    fn extremes_are_the_six_hardest_admissible_turns() {
        let s = open_scenario();
        let space = FwSpace::new(&s);
        let (theta, phi) = (s.vehicle.theta_max(), s.vehicle.phi_max());
        let (yaw0, pitch0) = (0.3, 0.05);
        let incoming = direction(yaw0, pitch0);
        let pos = Vec3::repeat(100.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut scratch = Scratch::default();
        let c = candidates(&space, &pos, &incoming, 4, true, &mut rng, &mut scratch);
        assert_eq!(c.len(), 4 + 6);
        for p in &c {
            assert!(space.motion_is_valid(&incoming, &pos, p, false), "{p:?}");
        }
        let mut corners = Vec::new();
        for p in &c {
            let (yaw, pitch) = yaw_pitch(&(p - pos));
            let (dy, dp) = (wrap_angle(yaw - yaw0), pitch - pitch0);
            if (dy.abs() - theta).abs() < 1e-9 {
                corners.push(((dy / theta).round() as i32, (dp / phi).round() as i32));
                assert!((dp / phi - (dp / phi).round()).abs() < 1e-9, "{dp}");
            }
        }
        corners.sort();
        assert_eq!(
            corners,
            [(-1, -1), (-1, 0), (-1, 1), (1, -1), (1, 0), (1, 1)]
        );
        // Farthest from the destination first: the pop is the nearest.
        let d: Vec<f64> = c.iter().map(|p| (p - s.goal).norm()).collect();
        assert!(d.windows(2).all(|w| w[0] >= w[1]));
        let plain = candidates(&space, &pos, &incoming, 4, false, &mut rng, &mut scratch);
        assert_eq!(plain.len(), 4);
    }

    /// The integer sort gives the order of the paper's list, a stable sort
    /// by `total_cmp`, farthest first, ties included (and signed zeros and
    /// infinities ordered as `total_cmp` orders them): the solver's searches
    /// are the same as with that sort.
    #[test]
    fn farthest_first_is_the_stable_sort_by_distance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let values = [
            0.0,
            -0.0,
            1.0,
            2.5,
            2.5e300,
            f64::INFINITY,
            -3.0,
            f64::MIN_POSITIVE,
        ];
        let mut keys = Vec::new();
        for _ in 0..2000 {
            let n = rng.random_range(0..24usize);
            // Few distinct distances, so that ties are common.
            let draws: Vec<(f64, Vec3)> = (0..n)
                .map(|k| {
                    let d = values[rng.random_range(0..values.len())];
                    (d, Vec3::new(k as f64, 0.0, 0.0))
                })
                .collect();
            let mut sorted = draws.clone();
            sorted.sort_by(|a, b| b.0.total_cmp(&a.0));
            let expected: Vec<Vec3> = sorted.into_iter().map(|(_, p)| p).collect();
            assert_eq!(farthest_first(&draws, &mut keys), expected);
        }
    }

    /// The merge grid answers as a scan of every node would: queries at
    /// random, and at points just inside and just outside a node's merge
    /// distance (where a cell boundary may fall between them).
    #[test]
    fn merge_grid_finds_every_node_within_its_reach() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let merge = Merge {
            distance: 7.5,
            heading: 1.0 / 6.0,
        };
        let unit = |rng: &mut rand_chacha::ChaCha8Rng| {
            Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize()
        };
        let mut dups = Duplicates::new(Some(merge));
        let mut nodes = Vec::new();
        for i in 0..300u32 {
            let pos = Vec3::new(
                rng.random_range(-40.0..40.0),
                rng.random_range(-40.0..40.0),
                rng.random_range(-10.0..10.0),
            );
            dups.insert(&pos, i);
            nodes.push(Node {
                pos,
                incoming: unit(&mut rng),
                parent: None,
                candidates: Vec::new(),
                resamples: 0,
            });
        }
        let brute = |p: &Vec3, h: &Vec3| {
            nodes.iter().any(|n| {
                (n.pos - p).norm_squared() <= merge.distance * merge.distance
                    && n.incoming.dot(h) >= merge.heading.cos()
            })
        };
        let (mut hits, mut misses) = (0, 0);
        for k in 0..20_000 {
            let n = &nodes[k % nodes.len()];
            let (p, h) = match k % 3 {
                0 => (
                    n.pos + unit(&mut rng) * (merge.distance * (1.0 - 1e-12)),
                    n.incoming,
                ),
                1 => (
                    n.pos + unit(&mut rng) * (merge.distance * (1.0 + 1e-12)),
                    n.incoming,
                ),
                _ => (
                    n.pos + unit(&mut rng) * rng.random_range(0.0..20.0),
                    unit(&mut rng),
                ),
            };
            let expected = brute(&p, &h);
            assert_eq!(dups.contains(&nodes, &p, &h), expected, "{p:?}");
            if expected { hits += 1 } else { misses += 1 }
        }
        assert!(hits > 5000 && misses > 2000, "{hits} {misses}");
    }

    #[test]
    fn refinement_leaves_the_first_restarts_coarse_and_cycles() {
        let s = FppSettings::default();
        assert!((0..10).all(|r| refine_scale(&s, r) == 1.0));
        assert_eq!(
            [10, 11, 12, 13].map(|r| refine_scale(&s, r)),
            [0.7, 0.49, 1.0, 0.7]
        );
        let off = FppSettings {
            refine_merge_from: 0,
            ..s.clone()
        };
        assert_eq!(refine_scale(&off, 30), 1.0);
        assert_eq!(refine_scale(&s.paper_exact(), 30), 1.0);
    }
}
