//! Weighted recursive coordinate bisection (Berger & Bokhari 1987; LAMMPS `balance rcb`): the
//! point set is cut by a plane normal to the longest side of its bounding box, at the weighted
//! quantile that gives each side weight in proportion to its number of parts, recursively,
//! until every part is one rank. The cuts form a tree, so that any point (a DE that moved) has
//! an owner and every rank a box (its sub-domain: unbounded on the outer sides).

use crate::core::vec3::V3;

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Leaf(u32),
    Cut {
        axis: usize,
        at: f64,
        below: Box<Node>,
        above: Box<Node>,
    },
}

/// A partition of space into `parts` boxes.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    root: Node,
    boxes: Vec<[V3; 2]>,
}

impl Partition {
    /// Cuts `points` with `weights` (> 0) into `parts` ≥ 1 sub-domains. Deterministic: ties
    /// are broken by point index.
    pub fn rcb(points: &[V3], weights: &[f64], parts: usize) -> Partition {
        assert!(parts >= 1 && points.len() == weights.len());
        let mut idx: Vec<u32> = (0..points.len() as u32).collect();
        let inf = f64::INFINITY;
        let mut boxes = vec![[[-inf; 3], [inf; 3]]; parts];
        let root = split(
            points,
            weights,
            &mut idx,
            0,
            parts as u32,
            [[-inf; 3], [inf; 3]],
            &mut boxes,
        );
        Partition { root, boxes }
    }

    /// Number of sub-domains.
    pub fn parts(&self) -> usize {
        self.boxes.len()
    }

    /// The sub-domain holding `p` (a point on a cut belongs to the upper side).
    pub fn owner(&self, p: V3) -> usize {
        let mut n = &self.root;
        loop {
            match n {
                Node::Leaf(r) => return *r as usize,
                Node::Cut {
                    axis,
                    at,
                    below,
                    above,
                } => n = if p[*axis] < *at { below } else { above },
            }
        }
    }

    /// Box of sub-domain `r`: [lower corner, upper corner] (infinite on the outer sides).
    pub fn bounds(&self, r: usize) -> [V3; 2] {
        self.boxes[r]
    }

    /// Distance from `p` to the box of sub-domain `r` (0 inside) [m].
    pub fn distance(&self, r: usize, p: V3) -> f64 {
        let [lo, hi] = self.boxes[r];
        let mut d2 = 0.0;
        for k in 0..3 {
            let e = (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0);
            d2 += e * e;
        }
        d2.sqrt()
    }
}

fn split(
    pts: &[V3],
    w: &[f64],
    idx: &mut [u32],
    first: u32,
    parts: u32,
    bounds: [V3; 2],
    boxes: &mut [[V3; 2]],
) -> Node {
    if parts == 1 || idx.len() < 2 {
        // an empty or single-point region still gives every rank a box (possibly empty)
        for r in first..first + parts {
            boxes[r as usize] = bounds;
        }
        return Node::Leaf(first);
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &i in idx.iter() {
        for k in 0..3 {
            lo[k] = lo[k].min(pts[i as usize][k]);
            hi[k] = hi[k].max(pts[i as usize][k]);
        }
    }
    let axis = (0..3).fold(0, |a, k| if hi[k] - lo[k] > hi[a] - lo[a] { k } else { a });
    idx.sort_by(|&a, &b| {
        pts[a as usize][axis]
            .total_cmp(&pts[b as usize][axis])
            .then(a.cmp(&b))
    });
    let below_parts = parts / 2;
    let total: f64 = idx.iter().map(|&i| w[i as usize]).sum();
    let target = total * below_parts as f64 / parts as f64;
    let mut acc = 0.0;
    let mut m = 0;
    while m < idx.len() - 1 && acc + 0.5 * w[idx[m] as usize] < target {
        acc += w[idx[m] as usize];
        m += 1;
    }
    let m = m.max(1);
    let at = 0.5 * (pts[idx[m - 1] as usize][axis] + pts[idx[m] as usize][axis]);
    let (mut b_lo, mut b_hi) = (bounds, bounds);
    b_lo[1][axis] = at;
    b_hi[0][axis] = at;
    let (left, right) = idx.split_at_mut(m);
    let below = split(pts, w, left, first, below_parts, b_lo, boxes);
    let above = split(
        pts,
        w,
        right,
        first + below_parts,
        parts - below_parts,
        b_hi,
        boxes,
    );
    Node::Cut {
        axis,
        at,
        below: Box::new(below),
        above: Box::new(above),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(n: usize) -> Vec<V3> {
        let mut p = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    p.push([i as f64 * 2.0, j as f64, k as f64 * 0.5]);
                }
            }
        }
        p
    }

    #[test]
    fn balanced_parts_and_owners_agree_with_boxes() {
        let p = lattice(10);
        for parts in 1..=7 {
            let part = Partition::rcb(&p, &vec![1.0; p.len()], parts);
            let mut count = vec![0usize; parts];
            for &x in &p {
                let r = part.owner(x);
                count[r] += 1;
                assert_eq!(part.distance(r, x), 0.0);
            }
            let (mn, mx) = (*count.iter().min().unwrap(), *count.iter().max().unwrap());
            assert!(
                mx as f64 <= 1.25 * (p.len() as f64 / parts as f64) + 100.0,
                "{parts}: {count:?}"
            );
            assert!(mn > 0, "{parts}: {count:?}");
        }
    }

    #[test]
    fn weights_move_the_cut() {
        let p: Vec<V3> = (0..100).map(|i| [i as f64, 0.0, 0.0]).collect();
        // the right half is 3 times heavier: the cut moves right of the middle's weight
        let w: Vec<f64> = (0..100).map(|i| if i < 50 { 1.0 } else { 3.0 }).collect();
        let part = Partition::rcb(&p, &w, 2);
        let left: f64 = p
            .iter()
            .zip(&w)
            .filter(|(x, _)| part.owner(**x) == 0)
            .map(|(_, w)| w)
            .sum();
        assert!((left - 100.0).abs() <= 3.0, "left weight {left} of 200");
        assert!(part.distance(0, [80.0, 0.0, 0.0]) > 10.0);
    }
}
