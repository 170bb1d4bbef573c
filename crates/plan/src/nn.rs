//! Nearest-neighbour search for tree planners: an incremental k-d tree.
//!
//! Exact nearest and radius queries in K dimensions under the Euclidean metric.
//! Points are inserted one at a time (as a planner's tree grows) and never
//! removed. Ties on a splitting coordinate go to the right subtree, so any
//! number of equal coordinates is fine (level flight keeps z exactly constant,
//! which defeats bucketed k-d trees such as kiddo's mutable tree: it refuses to
//! split a bucket of 32 equal values).

/// One stored point.
#[derive(Debug, Clone)]
struct KdNode<const K: usize> {
    point: [f64; K],
    item: u32,
    left: u32,
    right: u32,
}

const NONE: u32 = u32::MAX;

/// An incremental k-d tree over `[f64; K]` points carrying `u32` items.
#[derive(Debug, Clone, Default)]
pub struct KdTree<const K: usize> {
    nodes: Vec<KdNode<K>>,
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
        Self { nodes: Vec::new() }
    }

    /// An empty tree with room for `n` points.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            nodes: Vec::with_capacity(n),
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
    }

    /// Insert `point` with `item`.
    pub fn insert(&mut self, point: [f64; K], item: u32) {
        let new = self.nodes.len() as u32;
        self.nodes.push(KdNode {
            point,
            item,
            left: NONE,
            right: NONE,
        });
        if new == 0 {
            return;
        }
        let mut cur = 0usize;
        let mut depth = 0usize;
        loop {
            let axis = depth % K;
            let go_left = point[axis] < self.nodes[cur].point[axis];
            let next = if go_left {
                self.nodes[cur].left
            } else {
                self.nodes[cur].right
            };
            if next == NONE {
                if go_left {
                    self.nodes[cur].left = new;
                } else {
                    self.nodes[cur].right = new;
                }
                return;
            }
            cur = next as usize;
            depth += 1;
        }
    }

    /// The item nearest to `q` and its squared distance; `None` if empty.
    /// Ties go to the point inserted first.
    pub fn nearest(&self, q: &[f64; K]) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best = (NONE, f64::INFINITY, u32::MAX);
        self.nearest_rec(0, 0, q, &mut best);
        Some((best.0, best.1))
    }

    fn nearest_rec(&self, node: u32, depth: usize, q: &[f64; K], best: &mut (u32, f64, u32)) {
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
        self.nearest_rec(near, depth + 1, q, best);
        if diff * diff <= best.1 {
            self.nearest_rec(far, depth + 1, q, best);
        }
    }

    /// Every item within distance `radius` of `q` (inclusive), appended to
    /// `out` in insertion order of the tree walk (deterministic).
    pub fn within(&self, q: &[f64; K], radius: f64, out: &mut Vec<u32>) {
        if self.nodes.is_empty() {
            return;
        }
        let r2 = radius * radius;
        let mut stack: Vec<(u32, usize)> = vec![(0, 0)];
        while let Some((node, depth)) = stack.pop() {
            if node == NONE {
                continue;
            }
            let n = &self.nodes[node as usize];
            if dist2(&n.point, q) <= r2 {
                out.push(n.item);
            }
            let axis = depth % K;
            let diff = q[axis] - n.point[axis];
            if diff < 0.0 {
                stack.push((n.left, depth + 1));
                if diff * diff <= r2 {
                    stack.push((n.right, depth + 1));
                }
            } else {
                stack.push((n.right, depth + 1));
                if diff * diff <= r2 {
                    stack.push((n.left, depth + 1));
                }
            }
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
        fn matches_linear_scan(points in prop::collection::vec((0..20i32, 0..20i32, 0..3i32), 1..300), q in (0..20i32, 0..20i32, 0..3i32), r in 0.0..8.0f64) {
            // Integer grids make many equal coordinates and exact ties.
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
    }
}
