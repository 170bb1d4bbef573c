//! Nearest-neighbour search for tree planners: an incremental k-d tree kept
//! balanced.
//!
//! Exact nearest and radius queries in K dimensions under the Euclidean metric.
//! Points are inserted one at a time (as a planner's tree grows) and never
//! removed. A new point whose coordinate equals a node's goes right; a
//! rebuilt subtree splits equal coordinates by insertion order, so any
//! number of them is fine (level flight keeps z exactly constant, which
//! defeats bucketed k-d trees such as kiddo's mutable tree: it refuses to
//! split a bucket of 32 equal values). The invariants the queries rely on
//! are left ≤ node ≤ right on the node's axis, and each node's bounding box
//! holding its subtree's points (grown by insertions, recomputed by
//! rebuilds); queries prune by the boxes.
//!
//! A planner inserts points next to points it already has, the worst order
//! for a plain incremental k-d tree: its depth, and so every query, grew with
//! the tree (RRT* in open space: 4.2 µs per sample at 10 000 nodes, 11.9 µs
//! at 160 000). The tree is therefore kept α-weight-balanced like a
//! scapegoat tree: when an insertion lands deeper than log_{1/α} n, the
//! highest unbalanced subtree on its path (a child holding more than α of
//! it) is rebuilt around medians. Insertion is amortised O(log² n), queries
//! stay O(log n) deep. Results never depend on the tree's shape: `nearest`
//! breaks ties by insertion order and `within` reports in insertion order.

/// One stored point.
#[derive(Debug, Clone)]
struct KdNode<const K: usize> {
    point: [f64; K],
    item: u32,
    left: u32,
    right: u32,
    /// Points in the subtree rooted here, this one included.
    size: u32,
    /// The bounding box of the subtree's points (tight: grown by every
    /// insertion below, recomputed by a rebuild).
    lo: [f64; K],
    hi: [f64; K],
}

/// Grow the box `lo`–`hi` to hold the box `a`–`b`.
#[inline]
fn grow_box<const K: usize>(lo: &mut [f64; K], hi: &mut [f64; K], a: &[f64; K], b: &[f64; K]) {
    for (l, x) in lo.iter_mut().zip(a) {
        *l = l.min(*x);
    }
    for (h, x) in hi.iter_mut().zip(b) {
        *h = h.max(*x);
    }
}

/// Squared distance from `q` to the box `lo`–`hi` (0 inside).
#[inline]
fn box_dist2<const K: usize>(lo: &[f64; K], hi: &[f64; K], q: &[f64; K]) -> f64 {
    let mut s = 0.0;
    for i in 0..K {
        let d = (lo[i] - q[i]).max(q[i] - hi[i]).max(0.0);
        s += d * d;
    }
    s
}

const NONE: u32 = u32::MAX;

/// Up to this many points, [`KdTree::nearest`] scans them all: cheaper
/// than the tree's search in few points (the arm's RRT-Connect trees in 6
/// joints, ~100 nodes, where box pruning prunes little), the answer the
/// same. 128 measured best of 32–4 096 by instruction counts on both the
/// arm's `rrtconnect` (−1.6%) and the fixed-wing RRT* (−0.5%).
const LINEAR_MAX: usize = 128;

/// The weight balance kept: no child holds more than this share of its
/// parent's subtree after a rebuild is triggered.
const ALPHA: f64 = 0.75;

/// An incremental k-d tree over `[f64; K]` points carrying `u32` items.
#[derive(Debug, Clone)]
pub struct KdTree<const K: usize> {
    nodes: Vec<KdNode<K>>,
    root: u32,
    /// Reused by insertions: the path from the root.
    path: Vec<u32>,
}

impl<const K: usize> Default for KdTree<K> {
    fn default() -> Self {
        Self::new()
    }
}

#[inline]
fn dist2<const K: usize>(a: &[f64; K], b: &[f64; K]) -> f64 {
    let mut s = 0.0;
    for i in 0..K {
        let d = a[i] - b[i];
        s += d * d;
    }
    s
}

impl<const K: usize> KdTree<K> {
    /// An empty tree.
    pub fn new() -> Self {
        Self {
            nodes: Vec::new(),
            root: NONE,
            path: Vec::new(),
        }
    }

    /// An empty tree with room for `n` points.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            nodes: Vec::with_capacity(n),
            ..Self::new()
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Is the tree empty?
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Remove every point.
    pub fn clear(&mut self) {
        self.nodes.clear();
        self.root = NONE;
    }

    /// The depth of the deepest point (the root is at depth 0; −1 when
    /// empty): at most about log_{1/α} n + 1.
    pub fn depth(&self) -> i64 {
        let mut deepest = -1;
        let mut stack = vec![(self.root, 0i64)];
        while let Some((n, d)) = stack.pop() {
            if n == NONE {
                continue;
            }
            deepest = deepest.max(d);
            let k = &self.nodes[n as usize];
            stack.push((k.left, d + 1));
            stack.push((k.right, d + 1));
        }
        deepest
    }

    fn size_of(&self, n: u32) -> u32 {
        if n == NONE {
            0
        } else {
            self.nodes[n as usize].size
        }
    }

    /// Insert `point` with `item`.
    pub fn insert(&mut self, point: [f64; K], item: u32) {
        let new = self.nodes.len() as u32;
        self.nodes.push(KdNode {
            point,
            item,
            left: NONE,
            right: NONE,
            size: 1,
            lo: point,
            hi: point,
        });
        if self.root == NONE {
            self.root = new;
            return;
        }
        let mut path = std::mem::take(&mut self.path);
        path.clear();
        let mut cur = self.root;
        let mut depth = 0usize;
        loop {
            path.push(cur);
            let node = &mut self.nodes[cur as usize];
            node.size += 1;
            grow_box(&mut node.lo, &mut node.hi, &point, &point);
            let axis = depth % K;
            let go_left = point[axis] < node.point[axis];
            let next = if go_left { node.left } else { node.right };
            if next == NONE {
                if go_left {
                    node.left = new;
                } else {
                    node.right = new;
                }
                break;
            }
            cur = next;
            depth += 1;
        }
        // The new point is at depth path.len(); too deep for α-balance?
        let n = self.nodes.len() as f64;
        let limit = (n.ln() / (1.0 / ALPHA).ln()).floor() as usize + 1;
        if path.len() > limit {
            // The highest unbalanced ancestor on the path: rebuild it.
            for (d, &a) in path.iter().enumerate() {
                let node = &self.nodes[a as usize];
                let heavier = self.size_of(node.left).max(self.size_of(node.right));
                if heavier as f64 > ALPHA * node.size as f64 {
                    let parent = (d > 0).then(|| path[d - 1]);
                    self.rebuild(a, d, parent);
                    break;
                }
            }
        }
        self.path = path;
    }

    /// Rebuild the subtree rooted at `top` (at depth `depth`, below
    /// `parent`) around medians.
    fn rebuild(&mut self, top: u32, depth: usize, parent: Option<u32>) {
        let mut members = Vec::with_capacity(self.nodes[top as usize].size as usize);
        let mut stack = vec![top];
        while let Some(n) = stack.pop() {
            if n == NONE {
                continue;
            }
            members.push(n);
            let k = &self.nodes[n as usize];
            stack.push(k.left);
            stack.push(k.right);
        }
        let new_top = self.build(&mut members, depth);
        match parent {
            None => self.root = new_top,
            Some(p) => {
                let pn = &mut self.nodes[p as usize];
                if pn.left == top {
                    pn.left = new_top;
                } else {
                    pn.right = new_top;
                }
            }
        }
    }

    /// Link `members` into a balanced subtree at `depth`; returns its root.
    /// Every point left of a node is at or below it on the node's axis and
    /// every point right at or above, which is all the queries need; equal
    /// coordinates are split by insertion order, so a plane of them (level
    /// flight) still halves.
    fn build(&mut self, members: &mut [u32], depth: usize) -> u32 {
        if members.is_empty() {
            return NONE;
        }
        let axis = depth % K;
        members.sort_unstable_by(|a, b| {
            self.nodes[*a as usize].point[axis]
                .total_cmp(&self.nodes[*b as usize].point[axis])
                .then(a.cmp(b))
        });
        let mid = members.len() / 2;
        let top = members[mid];
        let (left, rest) = members.split_at_mut(mid);
        let right = &mut rest[1..];
        let size = (left.len() + right.len() + 1) as u32;
        let l = self.build(left, depth + 1);
        let r = self.build(right, depth + 1);
        let (mut lo, mut hi) = (
            self.nodes[top as usize].point,
            self.nodes[top as usize].point,
        );
        for c in [l, r] {
            if c != NONE {
                let k = &self.nodes[c as usize];
                grow_box(&mut lo, &mut hi, &k.lo, &k.hi);
            }
        }
        let node = &mut self.nodes[top as usize];
        node.left = l;
        node.right = r;
        node.size = size;
        node.lo = lo;
        node.hi = hi;
        top
    }

    /// The item nearest to `q` and its squared distance; `None` if empty.
    /// Ties go to the point inserted first.
    ///
    /// A subtree is skipped when the distance from `q` to the bounding box
    /// of its points exceeds the best so far, and of two children the one
    /// whose box is nearer is searched first. (The split planes alone bound
    /// a subtree by a region that is unbounded at the tree's surface, so a
    /// query far from the points, as a planner's uniform samples often are,
    /// visited a share of the surface: n^(2/3) nodes.)
    pub fn nearest(&self, q: &[f64; K]) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        if self.nodes.len() <= LINEAR_MAX {
            return Some(self.nearest_linear(q));
        }
        let mut best = (NONE, f64::INFINITY, u32::MAX);
        self.nearest_rec(self.root, q, &mut best);
        Some((best.0, best.1))
    }

    /// [`KdTree::nearest`] by scanning every point in insertion order (the
    /// first of equals wins, the tree's tie rule), for a non-empty tree.
    fn nearest_linear(&self, q: &[f64; K]) -> (u32, f64) {
        // From the first point, so that even all-infinite distances (points
        // near f64::MAX) give the tree's answer, the first inserted.
        let first = &self.nodes[0];
        let mut best = (first.item, dist2(&first.point, q));
        for n in &self.nodes[1..] {
            let d = dist2(&n.point, q);
            if d < best.1 {
                best = (n.item, d);
            }
        }
        best
    }

    fn nearest_rec(&self, node: u32, q: &[f64; K], best: &mut (u32, f64, u32)) {
        #[cfg(test)]
        visits::VISITS.with(|v| v.set(v.get() + 1));
        let n = &self.nodes[node as usize];
        let d = dist2(&n.point, q);
        if d < best.1 || (d == best.1 && node < best.2) {
            *best = (n.item, d, node);
        }
        let bound = |c: u32| {
            if c == NONE {
                f64::INFINITY
            } else {
                let k = &self.nodes[c as usize];
                box_dist2(&k.lo, &k.hi, q)
            }
        };
        let (bl, br) = (bound(n.left), bound(n.right));
        let ((a, ba), (b, bb)) = if bl <= br {
            ((n.left, bl), (n.right, br))
        } else {
            ((n.right, br), (n.left, bl))
        };
        // Equal bounds are visited (ties).
        if a != NONE && ba <= best.1 {
            self.nearest_rec(a, q, best);
            if b != NONE && bb <= best.1 {
                self.nearest_rec(b, q, best);
            }
        }
    }

    /// Every item within distance `radius` of `q` (inclusive), appended to
    /// `out` in the order the points were inserted (whatever the tree's
    /// shape). Subtrees are pruned by their bounding boxes, as in
    /// [`KdTree::nearest`].
    pub fn within(&self, q: &[f64; K], radius: f64, out: &mut Vec<u32>) {
        if self.nodes.is_empty() {
            return;
        }
        let start = out.len();
        let r2 = radius * radius;
        let root = &self.nodes[self.root as usize];
        if box_dist2(&root.lo, &root.hi, q) <= r2 {
            self.within_rec(self.root, q, r2, out);
        }
        out[start..].sort_unstable();
        for k in &mut out[start..] {
            *k = self.nodes[*k as usize].item;
        }
    }

    /// Node indices (insertion order) within `r2` of `q` below `node`, whose
    /// box is already known to come within it.
    fn within_rec(&self, node: u32, q: &[f64; K], r2: f64, out: &mut Vec<u32>) {
        let n = &self.nodes[node as usize];
        if dist2(&n.point, q) <= r2 {
            out.push(node);
        }
        for c in [n.left, n.right] {
            if c != NONE {
                let k = &self.nodes[c as usize];
                if box_dist2(&k.lo, &k.hi, q) <= r2 {
                    self.within_rec(c, q, r2, out);
                }
            }
        }
    }
}

/// Nodes visited by [`KdTree::nearest`] on this thread (tests only): the
/// work of a query, whatever the machine's caches do to its time.
#[cfg(test)]
pub(crate) mod visits {
    thread_local! {
        pub(crate) static VISITS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};

    use super::visits::VISITS;

    /// The work of a nearest query for a tree grown as a planner grows it
    /// (each point one 15 m step from an earlier one, in 3D) and queried as
    /// RRT* queries it (uniform samples in a box much larger than the tree
    /// at first): visits per query at 1 000, 8 000 and 64 000 points grow by
    /// about ×1.8 per ×8 points (17, 30, 55), about n^0.28.
    /// Bounded by the split planes alone (regions unbounded at the tree's
    /// surface) they grew ×4 per ×8, as n^(2/3) (209, 809, 3 225).
    #[test]
    fn nearest_visits_grow_logarithmically() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut t = KdTree::<3>::new();
        let mut pts: Vec<[f64; 3]> = vec![[900.0, 900.0, 100.0]];
        t.insert(pts[0], 0);
        let mut per_query = Vec::new();
        for n in [1_000usize, 8_000, 64_000] {
            while pts.len() < n {
                let p = pts[rng.random_range(0..pts.len())];
                let (a, b): (f64, f64) = (rng.random_range(0.0..6.3), rng.random_range(-0.3..0.3));
                let q = [
                    (p[0] + 15.0 * a.cos() * b.cos()).clamp(0.0, 1800.0),
                    (p[1] + 15.0 * a.sin() * b.cos()).clamp(0.0, 1800.0),
                    (p[2] + 15.0 * b.sin()).clamp(0.0, 200.0),
                ];
                t.insert(q, pts.len() as u32);
                pts.push(q);
            }
            VISITS.with(|v| v.set(0));
            let queries = 2_000;
            for _ in 0..queries {
                let q = [
                    rng.random_range(0.0..1800.0),
                    rng.random_range(0.0..1800.0),
                    rng.random_range(0.0..200.0),
                ];
                t.nearest(&q).unwrap();
            }
            per_query.push(VISITS.with(|v| v.get()) as f64 / queries as f64);
        }
        eprintln!("visits per query at 1k / 8k / 64k points: {per_query:?}");
        // Below n^(1/3) (×2 per ×8) at every step, and few in absolute terms.
        for w in per_query.windows(2) {
            assert!(w[1] < 2.0 * w[0], "{per_query:?}");
        }
        assert!(per_query[2] < 100.0, "{per_query:?}");
    }

    proptest! {
        #![proptest_config(kinoplan_testkit::proptest_config(256))]

        #[test]
        fn matches_linear_scan(points in prop::collection::vec((0..20i32, 0..20i32, 0..3i32), 1..300), q in (-40..60i32, -40..60i32, -5..8i32), r in 0.0..8.0f64) {
            // Integer grids make many equal coordinates and exact ties;
            // queries reach far outside the points (the pruning's hard case).
            let pts: Vec<[f64; 3]> = points.iter().map(|&(x, y, z)| [x as f64, y as f64, z as f64]).collect();
            let mut t = KdTree::<3>::new();
            for (i, p) in pts.iter().enumerate() {
                t.insert(*p, i as u32);
            }
            let q = [q.0 as f64 + 0.5, q.1 as f64, q.2 as f64];
            let (item, d) = t.nearest(&q).unwrap();
            let brute = pts.iter().enumerate().map(|(i, p)| (dist2(p, &q), i)).min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))).unwrap();
            prop_assert_eq!(d, brute.0);
            prop_assert_eq!(item as usize, brute.1);
            let mut got = Vec::new();
            t.within(&q, r, &mut got);
            got.sort();
            let want: Vec<u32> = pts.iter().enumerate().filter(|(_, p)| dist2(p, &q) <= r * r).map(|(i, _)| i as u32).collect();
            prop_assert_eq!(got, want);
        }

        /// Points inserted as a planner inserts them, each next to an
        /// earlier one (a random walk, with repeated coordinates): still
        /// exact, `within` in insertion order, and the depth logarithmic.
        #[test]
        fn clustered_insertions_stay_exact_and_shallow(steps in prop::collection::vec((0..4096usize, -2..3i32, -2..3i32, -1..2i32), 1..3000), q in (0..40i32, 0..40i32, 0..8i32), r in 0.0..6.0f64) {
            let mut pts: Vec<[f64; 3]> = vec![[0.0, 0.0, 0.0]];
            for &(from, dx, dy, dz) in &steps {
                let p = pts[from % pts.len()];
                pts.push([p[0] + dx as f64, p[1] + dy as f64, p[2] + dz as f64]);
            }
            let mut t = KdTree::<3>::new();
            for (i, p) in pts.iter().enumerate() {
                t.insert(*p, i as u32);
            }
            let n = pts.len() as f64;
            let bound = (n.ln() / (1.0 / ALPHA).ln()).floor() as i64 + 2;
            prop_assert!(t.depth() <= bound, "depth {} for {} points (bound {})", t.depth(), pts.len(), bound);
            let q = [q.0 as f64 / 2.0 - 10.0, q.1 as f64 / 2.0 - 10.0, q.2 as f64 / 2.0 - 2.0];
            let (item, d) = t.nearest(&q).unwrap();
            let brute = pts.iter().enumerate().map(|(i, p)| (dist2(p, &q), i)).min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))).unwrap();
            prop_assert_eq!(d, brute.0);
            prop_assert_eq!(item as usize, brute.1);
            let mut got = Vec::new();
            t.within(&q, r, &mut got);
            let want: Vec<u32> = pts.iter().enumerate().filter(|(_, p)| dist2(p, &q) <= r * r).map(|(i, _)| i as u32).collect();
            prop_assert_eq!(got, want, "in insertion order");
        }
    }
}
