//! Neighbour search: a cell grid builds Verlet lists of candidate pairs, sphere–sphere with
//! D < γ·(Ra + Rb) + skin and sphere–wall with distance < γ·R + skin (γ: interaction-range
//! factor, 1 for contacts; the concrete law's cohesive links use γ > 1). The lists are rebuilt
//! only when a displacement since the last build could have closed the skin:
//! 2·max|Δx_sphere| ≥ skin or max|Δx_sphere| + max|Δx_wall| ≥ skin. Building is O(N): counting
//! sort of the DEs into cells of side ≥ the longest candidate distance, then the 27 cells around
//! each DE. Lists come out sorted by (i, j), whatever the thread count.

use crate::core::par::CHUNK;
use crate::core::vec3::{norm2, sub, V3};
use crate::state::spheres::Wall;
use rayon::prelude::*;

/// Verlet lists and the grid scratch they are built with.
#[derive(Debug, Default)]
pub struct NeighbourList {
    /// Verlet skin [m].
    pub skin: f64,
    /// Interaction-range factor γ ≥ 1 [-].
    pub range: f64,
    /// Sphere–sphere candidates (i < j), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Sphere–wall candidates (wall, sphere), sorted.
    pub wall_pairs: Vec<[u32; 2]>,
    /// Number of builds so far.
    pub builds: u64,
    ref_pos: Vec<V3>,
    ref_wall: Vec<f64>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    cell_fill: Vec<u32>,
    chunk_pairs: Vec<Vec<[u32; 2]>>,
}

impl NeighbourList {
    /// An empty list with the given skin [m] and range factor [-].
    pub fn new(skin: f64, range: f64) -> Self {
        NeighbourList {
            skin,
            range,
            ..Default::default()
        }
    }

    /// Verlet skin [m].
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Whether the lists must be rebuilt, from the largest squared sphere displacement since
    /// the last build (computed by the integrator) and the current wall positions.
    pub fn needs_rebuild(&self, max_disp2: f64, walls: &[Wall]) -> bool {
        if self.builds == 0 {
            return true;
        }
        let dp = max_disp2.sqrt();
        let dw = walls
            .iter()
            .zip(&self.ref_wall)
            .map(|(w, r)| (w.position - r).abs())
            .fold(0.0, f64::max);
        2.0 * dp >= self.skin || dp + dw >= self.skin
    }

    /// Positions at the last build, for the integrator's displacement check.
    pub fn reference_positions(&self) -> &[V3] {
        &self.ref_pos
    }

    /// Rebuilds both lists from the current positions.
    pub fn build(&mut self, pos: &[V3], radius: &[f64], walls: &[Wall]) {
        self.builds += 1;
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(pos);
        self.ref_wall.clear();
        self.ref_wall.extend(walls.iter().map(|w| w.position));
        self.build_pairs(pos, radius);
        self.wall_pairs.clear();
        let (range, skin) = (self.range, self.skin);
        for (w, wall) in walls.iter().enumerate() {
            let ax = wall.axis as usize;
            for (i, (p, r)) in pos.iter().zip(radius).enumerate() {
                if (p[ax] - wall.position).abs() < range * r + skin {
                    self.wall_pairs.push([w as u32, i as u32]);
                }
            }
        }
    }

    fn build_pairs(&mut self, pos: &[V3], radius: &[f64]) {
        self.pairs.clear();
        let n = pos.len();
        if n < 2 {
            return;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in pos {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let rmax = radius.iter().copied().fold(0.0, f64::max);
        let reach = 2.0 * self.range * rmax + self.skin;
        // Cell side ≥ reach; grow it if the box would need more than ~2 cells per DE.
        let mut side = reach;
        let dims = |side: f64| -> [usize; 3] {
            let mut d = [1usize; 3];
            for k in 0..3 {
                d[k] = (((hi[k] - lo[k]) / side).floor() as usize + 1).max(1);
            }
            d
        };
        let mut dim = dims(side);
        while (dim[0] as f64) * (dim[1] as f64) * (dim[2] as f64) > 2.0 * n as f64 + 27.0 {
            side *= 1.26;
            dim = dims(side);
        }
        let ncell = dim[0] * dim[1] * dim[2];
        let cell_coord = |p: &V3| -> [usize; 3] {
            let mut c = [0usize; 3];
            for k in 0..3 {
                c[k] = (((p[k] - lo[k]) / side) as usize).min(dim[k] - 1);
            }
            c
        };
        let cell_index = |c: [usize; 3]| (c[2] * dim[1] + c[1]) * dim[0] + c[0];
        // Counting sort of DEs by cell (each cell's DEs in increasing order).
        self.cell_of.clear();
        self.cell_of
            .extend(pos.iter().map(|p| cell_index(cell_coord(p)) as u32));
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        self.cell_fill.clear();
        self.cell_fill.extend_from_slice(&self.cell_start[..ncell]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.cell_items[self.cell_fill[c as usize] as usize] = i as u32;
            self.cell_fill[c as usize] += 1;
        }
        let nchunks = n.div_ceil(CHUNK);
        self.chunk_pairs.resize_with(nchunks, Vec::new);
        let (range, skin) = (self.range, self.skin);
        let (cell_start, cell_items) = (&self.cell_start, &self.cell_items);
        self.chunk_pairs
            .par_iter_mut()
            .enumerate()
            .for_each(|(ch, out)| {
                out.clear();
                for i in ch * CHUNK..((ch + 1) * CHUNK).min(n) {
                    let start = out.len();
                    let c = cell_coord(&pos[i]);
                    for dz in -1i64..=1 {
                        for dy in -1i64..=1 {
                            for dx in -1i64..=1 {
                                let q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                                if (0..3).any(|k| q[k] < 0 || q[k] >= dim[k] as i64) {
                                    continue;
                                }
                                let ci = cell_index([q[0] as usize, q[1] as usize, q[2] as usize]);
                                let cell = &cell_items
                                    [cell_start[ci] as usize..cell_start[ci + 1] as usize];
                                // a cell's DEs are in increasing order: those after i
                                let after = cell.partition_point(|&j| j as usize <= i);
                                for &j in &cell[after..] {
                                    let cut = range * (radius[i] + radius[j as usize]) + skin;
                                    if norm2(sub(pos[j as usize], pos[i])) < cut * cut {
                                        out.push([i as u32, j]);
                                    }
                                }
                            }
                        }
                    }
                    out[start..].sort_unstable();
                }
            });
        for out in &self.chunk_pairs {
            self.pairs.extend_from_slice(out);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Uniform in [0, 1) from a linear congruential generator (tests' reproducible inputs).
    pub(crate) fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn grid_finds_exactly_the_brute_force_pairs() {
        let mut seed = 7;
        let n = 3000;
        let pos: Vec<V3> = (0..n)
            .map(|_| [lcg(&mut seed), lcg(&mut seed), 0.3 * lcg(&mut seed)])
            .collect();
        let radius: Vec<f64> = (0..n).map(|_| 0.005 + 0.01 * lcg(&mut seed)).collect();
        let mut nl = NeighbourList::new(0.004, 1.0);
        nl.build(&pos, &radius, &[]);
        let mut brute = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let cut = radius[i] + radius[j] + 0.004;
                if norm2(sub(pos[j], pos[i])) < cut * cut {
                    brute.push([i as u32, j as u32]);
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(nl.pairs, brute);
    }

    #[test]
    fn interaction_range_and_walls() {
        let mut seed = 11;
        let n = 2000;
        let pos: Vec<V3> = (0..n)
            .map(|_| [lcg(&mut seed), 0.5 * lcg(&mut seed), 0.5 * lcg(&mut seed)])
            .collect();
        let radius: Vec<f64> = (0..n).map(|_| 0.004 + 0.01 * lcg(&mut seed)).collect();
        let walls = [
            Wall {
                id: 0,
                axis: 2,
                sense: 1,
                position: 0.0,
                velocity: 0.0,
                material: 0,
            },
            Wall {
                id: 1,
                axis: 0,
                sense: -1,
                position: 1.0,
                velocity: 0.0,
                material: 0,
            },
        ];
        let (range, skin) = (1.5, 0.002);
        let mut nl = NeighbourList::new(skin, range);
        nl.build(&pos, &radius, &walls);
        let mut brute = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let cut = range * (radius[i] + radius[j]) + skin;
                if norm2(sub(pos[j], pos[i])) < cut * cut {
                    brute.push([i as u32, j as u32]);
                }
            }
        }
        assert_eq!(nl.pairs, brute);
        let mut bw = Vec::new();
        for (w, wall) in walls.iter().enumerate() {
            for i in 0..n {
                if (pos[i][wall.axis as usize] - wall.position).abs() < range * radius[i] + skin {
                    bw.push([w as u32, i as u32]);
                }
            }
        }
        assert!(!bw.is_empty());
        assert_eq!(nl.wall_pairs, bw);
        // rebuild criterion: half a skin of sphere motion, or a skin shared with a wall
        assert!(!nl.needs_rebuild((0.49 * skin).powi(2), &walls));
        assert!(nl.needs_rebuild((0.5 * skin).powi(2), &walls));
        let mut moved = walls.clone();
        moved[0].position += 0.7 * skin;
        assert!(nl.needs_rebuild((0.3 * skin).powi(2), &moved));
    }
}
