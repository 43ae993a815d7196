//! FE surfaces for contact: their faces, the faces' pinballs (Belytschko & Neal, IJNME 31:547,
//! 1991; Casadei's hierarchic pinballs, EUROPLEXUS 2003) and the closest point of a face.
//!
//! **Faces.** The surface of a solid part is its boundary faces: the triangles of its
//! tetrahedra that no other solid element shares, oriented outwards; a T10 face is split into
//! its four linear sub-triangles (corner, mid-edge nodes). A shell element is one face (3 or 4
//! nodes), covering both sides.
//!
//! **Pinballs.** A face's pinball is the sphere centred at its centroid that holds its corners:
//! what a DE must reach before the face is looked at (the broad phase of [`crate::contact`]).
//! The [`Hierarchy`] splits each sub-face of level l into 4 at level l + 1 (triangles at their
//! edge midpoints, quadrilaterals at their mid-lines), each with its own enclosing sphere whose
//! radius halves per level: the leaves follow the face within r/2^L, what pinball–pinball
//! contact between FE surfaces needs against the bumpiness of one sphere per face. A sub-face is
//! given by the weights of its corners over the face's nodes (parametric, the same for every
//! face of one shape); a point of a face is Σ w_I·x_I, and a force there goes to the face's
//! nodes in the shares w_I (Σ w_I = 1).
//!
//! **Closest point.** A DE (a sphere) meets a face at the face's point closest to its centre
//! ([`closest_on_face`]): on a flat face the contact is exactly the plane's, with no pinball
//! bumps; at an edge or a corner it is the rounded one of a sphere against a polyhedron, and
//! the faces sharing that edge or corner give one contact ([`Feature`]).

use crate::core::vec3::{cross, dot, norm2, scale, sub, V3};

/// Weights over a face's (up to 4) nodes [-].
pub type Weights = [f64; 4];

/// One face of an FE surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    /// Nodes (3 or 4 used), counter-clockwise seen from outside for solids.
    pub nodes: [u32; 4],
    /// Nodes used: 3 (triangle) or 4 (quadrilateral).
    pub corners: u8,
    /// Index of the FE part.
    pub part: u32,
    /// Id of the element the face belongs to.
    pub element: u64,
    /// The smallest pinball radius: half the shell's thickness, 0 for solids [m].
    pub min_radius: f64,
    /// Penalty stiffness of the whole face, shared by its leaves in proportion to their area
    /// ([`crate::scene::contact::ContactMethod::Penalty`]) [N/m].
    pub stiffness: f64,
}

/// The sub-faces of every level for one face shape, as weights over the face's nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Hierarchy {
    /// Corners of each sub-face, level by level: level l holds 4^l sub-faces, the children of
    /// sub-face k of level l being 4k … 4k + 3 of level l + 1.
    pub levels: Vec<Vec<Vec<Weights>>>,
}

fn mid(a: &Weights, b: &Weights) -> Weights {
    std::array::from_fn(|i| 0.5 * (a[i] + b[i]))
}

impl Hierarchy {
    /// The sub-faces of a triangle (`corners` = 3) or a quadrilateral (4) down to `depth`.
    pub fn new(corners: usize, depth: u32) -> Hierarchy {
        let unit = |i: usize| -> Weights { std::array::from_fn(|k| (k == i) as u8 as f64) };
        let mut levels = vec![vec![(0..corners).map(unit).collect::<Vec<_>>()]];
        for _ in 0..depth {
            let last = levels.last().expect("level 0");
            let mut next = Vec::with_capacity(4 * last.len());
            for f in last {
                if corners == 3 {
                    let (a, b, c) = (&f[0], &f[1], &f[2]);
                    let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
                    next.push(vec![*a, ab, ca]);
                    next.push(vec![ab, *b, bc]);
                    next.push(vec![ca, bc, *c]);
                    next.push(vec![ab, bc, ca]);
                } else {
                    let (a, b, c, d) = (&f[0], &f[1], &f[2], &f[3]);
                    let (ab, bc, cd, da) = (mid(a, b), mid(b, c), mid(c, d), mid(d, a));
                    let o = mid(&ab, &cd);
                    next.push(vec![*a, ab, o, da]);
                    next.push(vec![ab, *b, bc, o]);
                    next.push(vec![o, bc, *c, cd]);
                    next.push(vec![da, o, cd, *d]);
                }
            }
            levels.push(next);
        }
        Hierarchy { levels }
    }

    /// Depth (the leaves' level).
    pub fn depth(&self) -> usize {
        self.levels.len() - 1
    }

    /// Centre weights of sub-face `k` of level `l` (the mean of its corners': the centroid of a
    /// sub-triangle, the centre of a sub-rectangle in the bilinear map).
    pub fn centre(&self, l: usize, k: usize) -> Weights {
        let c = &self.levels[l][k];
        let n = c.len() as f64;
        std::array::from_fn(|i| c.iter().map(|w| w[i]).sum::<f64>() / n)
    }
}

/// The point of face `f` with weights `w`, its nodes at `x` [m].
#[inline]
pub fn point(f: &Face, w: &Weights, x: &[V3]) -> V3 {
    let mut p = [0.0; 3];
    for a in 0..f.corners as usize {
        let xa = x[f.nodes[a] as usize];
        for c in 0..3 {
            p[c] += w[a] * xa[c];
        }
    }
    p
}

/// Centre and radius of the pinball of face `f` (its nodes at `x`) [m].
pub fn pinball(f: &Face, x: &[V3]) -> (V3, f64) {
    let w = [1.0 / f.corners as f64; 4];
    let centre = point(f, &w, x);
    let r2 = (0..f.corners as usize)
        .map(|a| norm2(sub(x[f.nodes[a] as usize], centre)))
        .fold(0.0, f64::max);
    (centre, r2.sqrt() + f.min_radius)
}

/// Centre and radius of the pinball of sub-face `k` of level `l` of face `f` [m].
pub fn sub_pinball(f: &Face, h: &Hierarchy, l: usize, k: usize, x: &[V3]) -> (V3, f64) {
    let centre = point(f, &h.centre(l, k), x);
    let r2 = h.levels[l][k]
        .iter()
        .map(|w| norm2(sub(point(f, w, x), centre)))
        .fold(0.0, f64::max);
    (centre, r2.sqrt().max(f.min_radius))
}

/// Area of face `f` (a quadrilateral by its diagonals: ½|d₁ × d₂|) [m²].
pub fn area(f: &Face, x: &[V3]) -> f64 {
    let p = |a: usize| x[f.nodes[a] as usize];
    let av = if f.corners == 4 {
        cross(sub(p(2), p(0)), sub(p(3), p(1)))
    } else {
        cross(sub(p(1), p(0)), sub(p(2), p(0)))
    };
    0.5 * dot(av, av).sqrt()
}

/// Tetrahedron faces opposite nodes 0…3, counter-clockwise seen from outside for a tetrahedron
/// of positive volume ((x₁ − x₀)·((x₂ − x₀) × (x₃ − x₀)) > 0).
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// The mid-edge node of corners a, b of a T10 (VTK order: edges 01, 12, 02, 03, 13, 23).
pub fn tet10_mid(a: usize, b: usize) -> usize {
    match (a.min(b), a.max(b)) {
        (0, 1) => 4,
        (1, 2) => 5,
        (0, 2) => 6,
        (0, 3) => 7,
        (1, 3) => 8,
        (2, 3) => 9,
        _ => unreachable!("corners of a tetrahedron"),
    }
}

/// The linear sub-triangles of face `t` (corner numbers) of a T10 with nodes `conn`: the three
/// corner triangles and the middle one, with the orientation of `t`.
pub fn tet10_subfaces(conn: &[u32], t: [usize; 3]) -> [[u32; 3]; 4] {
    let [a, b, c] = t;
    let (ab, bc, ca) = (tet10_mid(a, b), tet10_mid(b, c), tet10_mid(c, a));
    let n = |i: usize| conn[i];
    [
        [n(a), n(ab), n(ca)],
        [n(ab), n(b), n(bc)],
        [n(ca), n(bc), n(c)],
        [n(ab), n(bc), n(ca)],
    ]
}

/// The outward unit normal of a triangle (or, by its diagonals, a quadrilateral) face [-].
pub fn normal(f: &Face, x: &[V3]) -> V3 {
    let p = |a: usize| x[f.nodes[a] as usize];
    let av = if f.corners == 4 {
        cross(sub(p(2), p(0)), sub(p(3), p(1)))
    } else {
        cross(sub(p(1), p(0)), sub(p(2), p(0)))
    };
    scale(av, 1.0 / dot(av, av).sqrt())
}

/// Which part of a face a closest point lies on: its interior, an edge (its two nodes,
/// increasing) or a corner (its node). Two faces that share an edge or a corner give a DE the
/// same point there: one contact, not two.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Feature {
    /// Inside face (index).
    Interior(u32),
    /// On the edge between two nodes.
    Edge(u32, u32),
    /// At a node.
    Corner(u32),
}

/// The point of triangle (a, b, c) closest to `p`: its barycentric weights and which corner (0,
/// 1, 2), edge ((0,1), (1,2), (0,2)) or the interior it lies on (Ericson, *Real-Time Collision
/// Detection*, 2005, §5.1.5).
pub fn closest_on_triangle(p: V3, a: V3, b: V3, c: V3) -> ([f64; 3], Region) {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ([1.0, 0.0, 0.0], Region::Corner(0));
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return ([0.0, 1.0, 0.0], Region::Corner(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return ([1.0 - v, v, 0.0], Region::Edge(0, 1));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return ([0.0, 0.0, 1.0], Region::Corner(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return ([1.0 - w, 0.0, w], Region::Edge(0, 2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return ([0.0, 1.0 - w, w], Region::Edge(1, 2));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    ([1.0 - v - w, v, w], Region::Interior)
}

/// Where on a triangle a closest point lies (corner numbers of the triangle).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// Inside.
    Interior,
    /// On the edge of two corners.
    Edge(usize, usize),
    /// At a corner.
    Corner(usize),
}

/// The point of face `fi` (nodes at `x`) closest to `p`: its weights over the face's nodes and
/// its [`Feature`]. A quadrilateral is its two triangles (0, 1, 2) and (0, 2, 3), the diagonal
/// between them inside it.
pub fn closest_on_face(f: &Face, fi: u32, p: V3, x: &[V3]) -> (Weights, Feature) {
    let node = |a: usize| f.nodes[a];
    let pt = |a: usize| x[node(a) as usize];
    let feature = |tri: [usize; 3], r: Region| -> Feature {
        match r {
            Region::Interior => Feature::Interior(fi),
            Region::Corner(k) => Feature::Corner(node(tri[k])),
            Region::Edge(i, j) => {
                let (a, b) = (tri[i], tri[j]);
                // the quadrilateral's diagonal is inside it
                if f.corners == 4 && a.abs_diff(b) == 2 {
                    Feature::Interior(fi)
                } else {
                    let (m, n) = (node(a), node(b));
                    Feature::Edge(m.min(n), m.max(n))
                }
            }
        }
    };
    let tris: &[[usize; 3]] = if f.corners == 4 {
        &[[0, 1, 2], [0, 2, 3]]
    } else {
        &[[0, 1, 2]]
    };
    let mut best: Option<(f64, Weights, Feature)> = None;
    for &t in tris {
        let (b, r) = closest_on_triangle(p, pt(t[0]), pt(t[1]), pt(t[2]));
        let mut w = [0.0; 4];
        for k in 0..3 {
            w[t[k]] += b[k];
        }
        let d = norm2(sub(p, point(f, &w, x)));
        if best.is_none_or(|(bd, _, _)| d < bd) {
            best = Some((d, w, feature(t, r)));
        }
    }
    let (_, w, feat) = best.expect("a face has a triangle");
    (w, feat)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face(corners: u8) -> (Face, Vec<V3>) {
        let x = vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let f = Face {
            nodes: [0, 1, 2, 3],
            corners,
            part: 0,
            element: 1,
            min_radius: 0.0,
            stiffness: 0.0,
        };
        (f, x)
    }

    #[test]
    fn every_level_tiles_the_face_and_its_radii_halve() {
        for corners in [3u8, 4] {
            let (f, x) = face(corners);
            let h = Hierarchy::new(corners as usize, 3);
            assert_eq!(h.depth(), 3);
            let whole = area(&f, &x);
            let mut last_r = f64::INFINITY;
            for l in 0..=3 {
                assert_eq!(h.levels[l].len(), 4usize.pow(l as u32));
                // the sub-faces' areas add up to the face's (they tile it)
                let sum: f64 = (0..h.levels[l].len())
                    .map(|k| {
                        let pts: Vec<V3> =
                            h.levels[l][k].iter().map(|w| point(&f, w, &x)).collect();
                        let sub_face = Face {
                            nodes: [0, 1, 2, 3],
                            ..f
                        };
                        area(&sub_face, &pts)
                    })
                    .sum();
                assert!(
                    (sum - whole).abs() < 1e-12 * whole,
                    "level {l}: {sum} vs {whole}"
                );
                let r = (0..h.levels[l].len())
                    .map(|k| sub_pinball(&f, &h, l, k, &x).1)
                    .fold(0.0, f64::max);
                if l > 0 {
                    assert!(
                        (r - 0.5 * last_r).abs() < 1e-12,
                        "level {l}: {r} vs {last_r}"
                    );
                }
                last_r = r;
                // the centre weights sum to 1
                for k in 0..h.levels[l].len() {
                    let w = h.centre(l, k);
                    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn a_shell_pinball_is_at_least_half_the_thickness() {
        let (mut f, x) = face(4);
        f.min_radius = 5.0;
        let h = Hierarchy::new(4, 1);
        assert_eq!(sub_pinball(&f, &h, 1, 2, &x).1, 5.0);
    }

    #[test]
    fn tetrahedron_faces_point_outwards() {
        let x = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let centroid = [0.25; 3];
        for t in TET_FACES {
            let f = Face {
                nodes: [t[0] as u32, t[1] as u32, t[2] as u32, 0],
                corners: 3,
                part: 0,
                element: 1,
                min_radius: 0.0,
                stiffness: 0.0,
            };
            let n = normal(&f, &x);
            let c = point(&f, &[1.0 / 3.0; 4], &x);
            assert!(dot(n, sub(c, centroid)) > 0.0, "face {t:?}");
        }
        // the T10's sub-triangles of a face cover its corners and mid-edge nodes once each
        let conn: Vec<u32> = (0..10).collect();
        let subs = tet10_subfaces(&conn, [1, 2, 3]);
        let mut seen: Vec<u32> = subs.iter().flatten().copied().collect();
        seen.sort();
        seen.dedup();
        assert_eq!(seen, vec![1, 2, 3, 5, 8, 9]);
    }

    #[test]
    fn the_closest_point_is_inside_on_an_edge_or_at_a_corner() {
        let (f, x) = face(4);
        // above the interior: the foot of the perpendicular
        let (w, feat) = closest_on_face(&f, 7, [0.5, 0.25, 3.0], &x);
        assert_eq!(feat, Feature::Interior(7));
        let p = point(&f, &w, &x);
        assert!(norm2(sub(p, [0.5, 0.25, 0.0])) < 1e-28, "{p:?}");
        // above the diagonal 0–2: still inside the quadrilateral
        let (_, feat) = closest_on_face(&f, 7, [1.0, 0.5, 1.0], &x);
        assert_eq!(feat, Feature::Interior(7));
        // beyond the edge 1–2 (x = 2): on it, shared with the neighbour
        let (w, feat) = closest_on_face(&f, 7, [2.5, 0.4, 1.0], &x);
        assert_eq!(feat, Feature::Edge(1, 2));
        assert!(norm2(sub(point(&f, &w, &x), [2.0, 0.4, 0.0])) < 1e-28);
        // beyond corner 3
        let (w, feat) = closest_on_face(&f, 7, [-1.0, 2.0, 0.5], &x);
        assert_eq!(feat, Feature::Corner(3));
        assert_eq!(w, [0.0, 0.0, 0.0, 1.0]);
    }
}
