//! Nearest-neighbour search for tree planners: an incremental k-d tree kept
//! balanced.
//!
//! Exact nearest and radius queries in K dimensions under the Euclidean metric.
//! Points are inserted one at a time (as a planner's tree grows) and never
//! removed. A new point whose coordinate equals a node's goes right; a
//! rebuilt subtree splits equal coordinates by insertion order, so any
//! number of them is fine (level flight keeps z exactly constant, which
//! defeats bucketed k-d trees such as kiddo's mutable tree: it refuses to
//! split a bucket of 32 equal values). The invariant the queries rely on is
//! only left ≤ node ≤ right on the node's axis.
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
}

const NONE: u32 = u32::MAX;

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
        let node = &mut self.nodes[top as usize];
        node.left = l;
        node.right = r;
        node.size = size;
        top
    }

    /// The item nearest to `q` and its squared distance; `None` if empty.
    /// Ties go to the point inserted first.
    ///
    /// A subtree is skipped when the squared distance from `q` to its
    /// region, bounded below by the per-axis offsets to the splitting planes
    /// passed on the way down (Arya and Mount's incremental distance), exceeds
    /// the best so far; the single-axis bound alone visits most of a tree
    /// for a query far from its points, as a planner's uniform samples
    /// often are.
    pub fn nearest(&self, q: &[f64; K]) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best = (NONE, f64::INFINITY, u32::MAX);
        self.nearest_rec(self.root, 0, q, &mut best, &mut [0.0; K], 0.0);
        Some((best.0, best.1))
    }

    /// `off[j]` is a lower bound on |p_j − q_j| for every point p below
    /// `node`, and `rd` = Σ off[j]².
    fn nearest_rec(
        &self,
        node: u32,
        depth: usize,
        q: &[f64; K],
        best: &mut (u32, f64, u32),
        off: &mut [f64; K],
        rd: f64,
    ) {
        if node == NONE {
            return;
        }
        let n = &self.nodes[node as usize];
        let d = dist2(&n.point, q);
        if d < best.1 || (d == best.1 && node < best.2) {
            *best = (n.item, d, node);
        }
        let axis = depth % K;
        let diff = q[axis] - n.point[axis];
        let (near, far) = if diff < 0.0 {
            (n.left, n.right)
        } else {
            (n.right, n.left)
        };
        self.nearest_rec(near, depth + 1, q, best, off, rd);
        // Every point of the far side is at least |diff| away on this axis;
        // the other axes keep their bounds. Equal bounds are visited (ties).
        let old = off[axis];
        let rd_far = rd - old * old + diff * diff;
        if far != NONE && rd_far <= best.1 {
            off[axis] = diff;
            self.nearest_rec(far, depth + 1, q, best, off, rd_far);
            off[axis] = old;
        }
    }

    /// Every item within distance `radius` of `q` (inclusive), appended to
    /// `out` in the order the points were inserted (whatever the tree's
    /// shape). Subtrees are pruned by the same incremental distance as
    /// [`KdTree::nearest`].
    pub fn within(&self, q: &[f64; K], radius: f64, out: &mut Vec<u32>) {
        if self.nodes.is_empty() {
            return;
        }
        let start = out.len();
        self.within_rec(self.root, 0, q, radius * radius, out, &mut [0.0; K], 0.0);
        out[start..].sort_unstable();
        for k in &mut out[start..] {
            *k = self.nodes[*k as usize].item;
        }
    }

    /// Node indices (insertion order) within `r2` of `q` below `node`;
    /// `off` and `rd` as in [`KdTree::nearest_rec`].
    #[allow(clippy::too_many_arguments)]
    fn within_rec(
        &self,
        node: u32,
        depth: usize,
        q: &[f64; K],
        r2: f64,
        out: &mut Vec<u32>,
        off: &mut [f64; K],
        rd: f64,
    ) {
        if node == NONE {
            return;
        }
        let n = &self.nodes[node as usize];
        if dist2(&n.point, q) <= r2 {
            out.push(node);
        }
        let axis = depth % K;
        let diff = q[axis] - n.point[axis];
        let (near, far) = if diff < 0.0 {
            (n.left, n.right)
        } else {
            (n.right, n.left)
        };
        self.within_rec(near, depth + 1, q, r2, out, off, rd);
        let old = off[axis];
        let rd_far = rd - old * old + diff * diff;
        if far != NONE && rd_far <= r2 {
            off[axis] = diff;
            self.within_rec(far, depth + 1, q, r2, out, off, rd_far);
            off[axis] = old;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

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
