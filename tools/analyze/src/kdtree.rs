//! A static k-d tree over points of one dimension (Bentley, Comm. ACM 18 (1975) 509–517; exact
//! nearest-neighbour search with bounds-overlap pruning: Friedman, Bentley & Finkel, ACM TOMS 3 (1977)
//! 209–226), with the two queries delay-embedding methods need: the nearest neighbour outside a temporal
//! exclusion window (Theiler, Phys. Rev. A 34 (1986) 2427) and farther than a floor, and all neighbours
//! within a radius.

/// Points per leaf.
const LEAF: usize = 12;

#[derive(Debug, Clone)]
enum Node {
    Leaf { start: usize, end: usize },
    Split { axis: usize, value: f64, left: usize, right: usize },
}

/// A k-d tree over `n` points of dimension `dim` stored row-major.
#[derive(Debug, Clone)]
pub struct KdTree {
    dim: usize,
    coords: Vec<f64>,
    order: Vec<usize>,
    nodes: Vec<Node>,
}

/// Which neighbours a query may return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exclusion {
    /// Points with |j − i| ≤ `window` are not neighbours of i.
    pub window: usize,
    /// Points with index ≥ `limit` are not neighbours.
    pub limit: usize,
    /// Points closer than this (Euclidean) are not neighbours.
    pub min_distance: f64,
}

impl KdTree {
    /// Build over `coords` (row-major, `coords.len() / dim` points).
    pub fn new(coords: Vec<f64>, dim: usize) -> Self {
        let n = coords.len().checked_div(dim).unwrap_or(0);
        let mut t = Self { dim, coords, order: (0..n).collect(), nodes: Vec::new() };
        if n > 0 {
            t.build(0, n);
        }
        t
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether the tree is empty.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Point `i`.
    pub fn point(&self, i: usize) -> &[f64] {
        &self.coords[i * self.dim..(i + 1) * self.dim]
    }

    fn build(&mut self, start: usize, end: usize) -> usize {
        let id = self.nodes.len();
        if end - start <= LEAF {
            self.nodes.push(Node::Leaf { start, end });
            return id;
        }
        // split on the axis of largest spread, at the median
        let mut best = (0, f64::NEG_INFINITY);
        for axis in 0..self.dim {
            let (lo, hi) =
                self.order[start..end].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
                    let v = self.coords[p * self.dim + axis];
                    (lo.min(v), hi.max(v))
                });
            if hi - lo > best.1 {
                best = (axis, hi - lo);
            }
        }
        let axis = best.0;
        let mid = start + (end - start) / 2;
        let (coords, dim) = (&self.coords, self.dim);
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            coords[a * dim + axis].total_cmp(&coords[b * dim + axis])
        });
        let value = self.coords[self.order[mid] * self.dim + axis];
        self.nodes.push(Node::Leaf { start: 0, end: 0 });
        let left = self.build(start, mid);
        let right = self.build(mid, end);
        self.nodes[id] = Node::Split { axis, value, left, right };
        id
    }

    fn dist2(&self, q: &[f64], p: usize) -> f64 {
        let row = &self.coords[p * self.dim..(p + 1) * self.dim];
        q.iter().zip(row).map(|(a, b)| (a - b) * (a - b)).sum()
    }

    /// The nearest neighbour of point `i` allowed by `ex`, with its distance.
    pub fn nearest(&self, i: usize, ex: &Exclusion) -> Option<(usize, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let q: Vec<f64> = self.point(i).to_vec();
        let floor2 = ex.min_distance * ex.min_distance;
        let mut best = (usize::MAX, f64::INFINITY);
        let mut stack = vec![(0usize, 0.0f64)];
        while let Some((node, bound2)) = stack.pop() {
            if bound2 >= best.1 {
                continue;
            }
            match self.nodes[node] {
                Node::Leaf { start, end } => {
                    for &p in &self.order[start..end] {
                        if p >= ex.limit || p.abs_diff(i) <= ex.window {
                            continue;
                        }
                        let d2 = self.dist2(&q, p);
                        if d2 < best.1 && d2 >= floor2 {
                            best = (p, d2);
                        }
                    }
                }
                Node::Split { axis, value, left, right } => {
                    let diff = q[axis] - value;
                    let (near, far) = if diff < 0.0 { (left, right) } else { (right, left) };
                    stack.push((far, bound2.max(diff * diff)));
                    stack.push((near, bound2));
                }
            }
        }
        (best.0 != usize::MAX).then(|| (best.0, best.1.sqrt()))
    }

    /// All neighbours of point `i` within `radius` allowed by `ex`, appended to `out`.
    pub fn within(&self, i: usize, radius: f64, ex: &Exclusion, out: &mut Vec<usize>) {
        if self.nodes.is_empty() {
            return;
        }
        let q: Vec<f64> = self.point(i).to_vec();
        let r2 = radius * radius;
        let floor2 = ex.min_distance * ex.min_distance;
        let mut stack = vec![0usize];
        while let Some(node) = stack.pop() {
            match self.nodes[node] {
                Node::Leaf { start, end } => {
                    for &p in &self.order[start..end] {
                        if p >= ex.limit || p.abs_diff(i) <= ex.window {
                            continue;
                        }
                        let d2 = self.dist2(&q, p);
                        if d2 <= r2 && d2 >= floor2 {
                            out.push(p);
                        }
                    }
                }
                Node::Split { axis, value, left, right } => {
                    let diff = q[axis] - value;
                    if diff - radius <= 0.0 {
                        stack.push(left);
                    }
                    if diff + radius >= 0.0 {
                        stack.push(right);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_and_within_match_brute_force() {
        let mut s = 12345u64;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 500;
        let dim = 3;
        let coords: Vec<f64> = (0..n * dim).map(|_| next()).collect();
        let t = KdTree::new(coords.clone(), dim);
        let ex = Exclusion { window: 3, limit: 450, min_distance: 0.01 };
        for i in (0..n).step_by(7) {
            let d = |j: usize| {
                (0..dim).map(|k| (coords[i * dim + k] - coords[j * dim + k]).powi(2)).sum::<f64>().sqrt()
            };
            let brute = (0..450)
                .filter(|&j: &usize| j.abs_diff(i) > 3 && d(j) >= 0.01)
                .min_by(|&a, &b| d(a).total_cmp(&d(b)))
                .map(|j| (j, d(j)));
            assert_eq!(t.nearest(i, &ex), brute);
            let mut got = Vec::new();
            t.within(i, 0.2, &ex, &mut got);
            got.sort_unstable();
            let want: Vec<usize> =
                (0..450usize).filter(|&j| j.abs_diff(i) > 3 && d(j) <= 0.2 && d(j) >= 0.01).collect();
            assert_eq!(got, want);
        }
    }
}
