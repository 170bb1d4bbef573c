//! A static bounding-volume hierarchy over axis-aligned boxes.
//!
//! Built once by median splits along the longest axis of the centroids, stored
//! flat (children of an inner node are adjacent). Queries are branch and bound:
//! a node is opened only when the query's lower bound to its box is below the
//! best distance found so far (nearest queries) or below the margin
//! (threshold queries, which stop at the first hit).

use crate::{Aabb, Vec3};

const LEAF_SIZE: usize = 4;
/// Up to this many items, queries scan the item boxes instead of the tree.
const SMALL: usize = 16;

#[derive(Debug, Clone)]
struct Node {
    aabb: Aabb,
    /// Leaf: index of the first item in `order`. Inner: index of the left child
    /// (the right child follows it).
    first: u32,
    /// Number of items for a leaf, 0 for an inner node.
    count: u32,
}

/// A bounding-volume hierarchy over a fixed list of item boxes.
#[derive(Debug, Clone, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    /// Item boxes, in `order` (checked before an item's exact test).
    boxes: Vec<Aabb>,
}

/// A query volume that can bound its distance to a box.
pub trait BvhQuery {
    /// A lower bound on the (unsigned) distance from the query to any point of
    /// `b`; 0 when they may overlap.
    fn bound(&self, b: &Aabb) -> f64;
    /// A lower bound on the squared distance from the query to `b` (0 when
    /// they may overlap), with [`Self::may_reach`]`(b, m)` false whenever it
    /// is positive and at least `m²` (or `m` ≤ 0): a prefilter without a
    /// square root.
    fn bound2(&self, b: &Aabb) -> f64;
    /// `false` only if every shape inside `b` certainly has a signed distance
    /// ≥ `m` from the query. Shapes inside a box the query may overlap can have
    /// any negative signed distance, so such boxes are always reachable.
    fn may_reach(&self, b: &Aabb, m: f64) -> bool {
        let d = self.bound(b);
        d <= 0.0 || d < m
    }
}

/// A segment as a BVH query.
#[derive(Debug, Clone, Copy)]
pub struct SegmentQuery {
    /// First end point.
    pub a: Vec3,
    /// Second end point.
    pub b: Vec3,
    bounds: Aabb,
    /// 1/(b − a) per axis (0 where the segment is parallel to the slab).
    inv: Vec3,
}

impl SegmentQuery {
    /// The segment `[a, b]`.
    pub fn new(a: Vec3, b: Vec3) -> Self {
        let d = b - a;
        Self {
            a,
            b,
            bounds: Aabb::new(a.inf(&b), a.sup(&b)),
            inv: d.map(|x| if x != 0.0 { 1.0 / x } else { 0.0 }),
        }
    }

    /// Does the segment meet the box `[lo, hi]`? (Slab clipping with the
    /// precomputed inverse direction.)
    #[inline]
    fn hits(&self, lo: &Vec3, hi: &Vec3) -> bool {
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for i in 0..3 {
            if self.inv[i] == 0.0 {
                if self.a[i] < lo[i] || self.a[i] > hi[i] {
                    return false;
                }
            } else {
                let ta = (lo[i] - self.a[i]) * self.inv[i];
                let tb = (hi[i] - self.a[i]) * self.inv[i];
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }
}

/// Squared distance between two boxes (0 when they overlap).
#[inline]
fn box_gap2(p: &Aabb, q: &Aabb) -> f64 {
    // Branch-free (the gaps' signs are data, unpredictable): clamping at 0
    // gives the same sum, 0·0 adding nothing.
    let mut s = 0.0;
    for i in 0..3 {
        let g = (q.min[i] - p.max[i]).max(p.min[i] - q.max[i]).max(0.0);
        s += g * g;
    }
    s
}

impl BvhQuery for SegmentQuery {
    #[inline]
    fn bound(&self, b: &Aabb) -> f64 {
        box_gap2(&self.bounds, b).sqrt()
    }
    #[inline]
    fn bound2(&self, b: &Aabb) -> f64 {
        box_gap2(&self.bounds, b)
    }
    #[inline]
    fn may_reach(&self, b: &Aabb, m: f64) -> bool {
        let d2 = box_gap2(&self.bounds, b);
        if d2 > 0.0 && (m <= 0.0 || d2 >= m * m) {
            return false;
        }
        // A segment within m of the box passes through the box grown by m
        // (which contains the box's Minkowski sum with a ball of radius m).
        let g = m.max(0.0) + 1e-9;
        g.is_infinite() || self.hits(&b.min.add_scalar(-g), &b.max.add_scalar(g))
    }
}

/// An axis-aligned box as a BVH query (used for oriented boxes via their
/// bounding box).
impl BvhQuery for Aabb {
    #[inline]
    fn bound(&self, b: &Aabb) -> f64 {
        self.box_distance(b)
    }
    #[inline]
    fn bound2(&self, b: &Aabb) -> f64 {
        box_gap2(self, b)
    }
    #[inline]
    fn may_reach(&self, b: &Aabb, m: f64) -> bool {
        let d2 = box_gap2(self, b);
        d2 <= 0.0 || (m > 0.0 && d2 < m * m)
    }
}

impl Bvh {
    /// Build over the given item boxes; item `i` is reported as index `i`.
    pub fn build(boxes: &[Aabb]) -> Self {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1),
            order: (0..boxes.len() as u32).collect(),
            boxes: Vec::new(),
        };
        if boxes.is_empty() {
            return bvh;
        }
        let centers: Vec<Vec3> = boxes.iter().map(Aabb::center).collect();
        bvh.nodes.push(Node {
            aabb: Aabb::empty(),
            first: 0,
            count: 0,
        });
        bvh.split(0, 0, boxes.len(), boxes, &centers);
        bvh.boxes = bvh.order.iter().map(|&i| boxes[i as usize]).collect();
        bvh
    }

    fn split(&mut self, node: usize, start: usize, end: usize, boxes: &[Aabb], centers: &[Vec3]) {
        let items = &mut self.order[start..end];
        let aabb = items
            .iter()
            .fold(Aabb::empty(), |acc, &i| acc.union(&boxes[i as usize]));
        self.nodes[node].aabb = aabb;
        if items.len() <= LEAF_SIZE {
            self.nodes[node].first = start as u32;
            self.nodes[node].count = items.len() as u32;
            return;
        }
        let (cmin, cmax) = items.iter().fold(
            (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
            |(lo, hi), &i| (lo.inf(&centers[i as usize]), hi.sup(&centers[i as usize])),
        );
        let ext = cmax - cmin;
        let axis = ext.imax();
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |&i, &j| {
            centers[i as usize][axis].total_cmp(&centers[j as usize][axis])
        });
        let left = self.nodes.len();
        self.nodes.push(Node {
            aabb: Aabb::empty(),
            first: 0,
            count: 0,
        });
        self.nodes.push(Node {
            aabb: Aabb::empty(),
            first: 0,
            count: 0,
        });
        self.nodes[node].first = left as u32;
        self.nodes[node].count = 0;
        self.split(left, start, start + mid, boxes, centers);
        self.split(left + 1, start + mid, end, boxes, centers);
    }

    /// Minimum of `exact(i, best)` over the items, opening only nodes whose
    /// bound is below the best so far. `exact(i, best)` must return item `i`'s
    /// value when it is below `best` and any value ≥ `best` otherwise. Returns
    /// the minimum and its item, or `(upper, None)` if no item beats `upper`.
    pub fn nearest<Q: BvhQuery, F: FnMut(usize, f64) -> f64>(
        &self,
        q: &Q,
        mut exact: F,
        upper: f64,
    ) -> (f64, Option<usize>) {
        let mut best = upper;
        let mut best_item = None;
        if self.nodes.is_empty() {
            return (best, best_item);
        }
        if self.order.len() <= SMALL {
            // Few items: the node tests would cost more than they save. With
            // nothing to prune by yet, the item with the nearest box first
            // (its value prunes the others), then the rest in order.
            let n = self.order.len();
            let first = if best.is_finite() {
                0
            } else {
                (0..n)
                    .map(|k| (q.bound2(&self.boxes[k]), k))
                    .fold((f64::INFINITY, 0), |m, x| if x.0 < m.0 { x } else { m })
                    .1
            };
            for i in 0..n {
                let k = match i {
                    0 => first,
                    i if i <= first => i - 1,
                    i => i,
                };
                if q.may_reach(&self.boxes[k], best) {
                    let item = self.order[k] as usize;
                    let d = exact(item, best);
                    if d < best {
                        best = d;
                        best_item = Some(item);
                    }
                }
            }
            return (best, best_item);
        }
        let mut stack: [u32; 64] = [0; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            if !q.may_reach(&node.aabb, best) {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for k in s..s + node.count as usize {
                    if !q.may_reach(&self.boxes[k], best) {
                        continue;
                    }
                    let item = self.order[k] as usize;
                    let d = exact(item, best);
                    if d < best {
                        best = d;
                        best_item = Some(item);
                    }
                }
            } else {
                let l = node.first as usize;
                let bl = q.bound(&self.nodes[l].aabb);
                let br = q.bound(&self.nodes[l + 1].aabb);
                // Push the farther child first so the nearer one is opened first.
                let (near, far) = if bl <= br { (l, l + 1) } else { (l + 1, l) };
                stack[sp] = far as u32;
                stack[sp + 1] = near as u32;
                sp += 2;
            }
        }
        (best, best_item)
    }

    /// Is there an item `i` with `within(i, margin)`? Stops at the first one.
    pub fn any_within<Q: BvhQuery, F: FnMut(usize, f64) -> bool>(
        &self,
        q: &Q,
        mut within: F,
        margin: f64,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        if self.order.len() <= SMALL {
            return (0..self.order.len()).any(|k| {
                q.may_reach(&self.boxes[k], margin) && within(self.order[k] as usize, margin)
            });
        }
        let mut stack: [u32; 64] = [0; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            if !q.may_reach(&node.aabb, margin) {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for k in s..s + node.count as usize {
                    if q.may_reach(&self.boxes[k], margin) && within(self.order[k] as usize, margin)
                    {
                        return true;
                    }
                }
            } else {
                stack[sp] = node.first;
                stack[sp + 1] = node.first + 1;
                sp += 2;
            }
        }
        false
    }
}
