//! One fixed-order incidence and gather: how every force source hands its per-item results to
//! the points they act on, so that each point's total is a sum in a fixed, documented order
//! whatever the thread or rank count.
//!
//! A source (contacts, cohesive links, beam links, later FE element nodes and pinball
//! reactions) evaluates its items in parallel into per-item slots; an [`Incidence`] lists, for
//! every point, the slots it receives in increasing item order (a CSR table built once per
//! change of the item set); [`gather`] then sums, for each point, the sources in the order of
//! the tuple it is given, each source adding its own items in incidence order. A missing item
//! adds an exact zero, so the bits do not depend on when tables are rebuilt either.

use crate::core::lanes::{Lanes, F8};
use crate::core::par::CHUNK;
use crate::core::vec3::V3;
use rayon::prelude::*;

/// Row → items table (CSR): row r holds `items[start[r]..start[r] + len[r]]`, in the order
/// they were visited (increasing item order when visited so), within room for
/// `start[r + 1] − start[r]` items: those visited as not held yet, which [`Incidence::insert`]
/// adds in order when they come.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Incidence {
    start: Vec<u32>,
    len: Vec<u32>,
    items: Vec<u32>,
}

impl Incidence {
    /// Builds the table of `rows` rows from `visit`, which calls its argument once per
    /// (row, item) entry, in the order entries should keep within a row. `visit` is called
    /// twice (count, then fill) and must give the same entries both times.
    pub fn build(&mut self, rows: usize, visit: impl Fn(&mut dyn FnMut(u32, u32))) {
        self.build_with_room(rows, |f| visit(&mut |r, item| f(r, item, true)));
    }

    /// [`Incidence::build`] where `visit` also says whether the row holds each item now; the
    /// others only keep room in their row.
    pub fn build_with_room(&mut self, rows: usize, visit: impl Fn(&mut dyn FnMut(u32, u32, bool))) {
        self.start.clear();
        self.start.resize(rows + 1, 0);
        visit(&mut |r, _, _| self.start[r as usize + 1] += 1);
        for r in 0..rows {
            self.start[r + 1] += self.start[r];
        }
        self.items.clear();
        self.items.resize(self.start[rows] as usize, 0);
        self.len.clear();
        self.len.resize(rows, 0);
        visit(&mut |r, item, held| {
            if held {
                let (r, len) = (r as usize, &mut self.len[r as usize]);
                self.items[(self.start[r] + *len) as usize] = item;
                *len += 1;
            }
        });
    }

    /// Inserts `item` into row `r` before the first item that `follows` it (at the end if
    /// none), which keeps a row's order; the row has room for it (it was visited as not held).
    pub fn insert(&mut self, r: usize, item: u32, follows: impl Fn(u32) -> bool) {
        let (start, len) = (self.start[r] as usize, self.len[r] as usize);
        assert!(
            start + len < self.start[r + 1] as usize,
            "no room in row {r}"
        );
        let row = &mut self.items[start..start + len + 1];
        let at = row[..len].iter().position(|&x| follows(x)).unwrap_or(len);
        row[at..].rotate_right(1);
        row[at] = item;
        self.len[r] += 1;
    }

    /// The items of row `r`.
    #[inline(always)]
    pub fn row(&self, r: usize) -> &[u32] {
        let start = self.start[r] as usize;
        &self.items[start..start + self.len[r] as usize]
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.start.len().saturating_sub(1)
    }
}

/// What a force source gives the points: added to a point's running total by [`gather`].
pub trait ForceSource: Sync {
    /// Whether the source takes part in the gather at all (an empty store is skipped, so that
    /// it does not even add zeros).
    fn active(&self) -> bool;
    /// Adds what point `i` received at the last evaluation to the force `f` [N] and torque `t`
    /// [N·m], in the source's fixed order; `T`: the lanes of the instruction set the gather
    /// runs on (a source may sum on them).
    fn add_forces<T: Lanes>(&self, i: usize, f: &mut V3, t: &mut V3);
}

/// Force sources summed in a fixed order: a tuple of [`ForceSource`]s, first to last.
pub trait ForceSources: Sync {
    /// Which members are active, first to last (at most 8).
    fn active(&self) -> [bool; 8];
    /// Adds the active members' contributions to point `i`, first to last.
    fn add_forces<T: Lanes>(&self, active: &[bool; 8], i: usize, f: &mut V3, t: &mut V3);
}

macro_rules! sources_tuple {
    ($($s:ident $k:tt),+) => {
        impl<$($s: ForceSource),+> ForceSources for ($(&$s,)+) {
            fn active(&self) -> [bool; 8] {
                let mut a = [false; 8];
                $(a[$k] = self.$k.active();)+
                a
            }
            #[inline(always)]
            fn add_forces<T: Lanes>(&self, active: &[bool; 8], i: usize, f: &mut V3, t: &mut V3) {
                $(if active[$k] { self.$k.add_forces::<T>(i, f, t); })+
            }
        }
    };
}
sources_tuple!(A 0);
sources_tuple!(A 0, B 1);
sources_tuple!(A 0, B 1, C 2);
sources_tuple!(A 0, B 1, C 2, D 3);
sources_tuple!(A 0, B 1, C 2, D 3, E 4);
sources_tuple!(A 0, B 1, C 2, D 3, E 4, F 5);

/// Sets `force[i]`, `torque[i]` to the sum of what the `sources` give point i, starting from
/// zero, the sources in tuple order; points in parallel chunks of [`CHUNK`], each compiled for
/// AVX2 where the CPU has it (the sums are IEEE additions and products, never fused: the same
/// bits on any instruction set). Returns the number of points.
pub fn gather<S: ForceSources>(sources: &S, force: &mut [V3], torque: &mut [V3]) -> u64 {
    let active = sources.active();
    force
        .par_chunks_mut(CHUNK)
        .zip(torque.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(ch, (force, torque))| {
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has the features the function is compiled for.
                    return unsafe { chunk_avx2(sources, &active, ch * CHUNK, force, torque) };
                }
            }
            gather_chunk::<F8, S>(sources, &active, ch * CHUNK, force, torque)
        });
    force.len() as u64
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx")]
unsafe fn chunk_avx2<S: ForceSources>(
    sources: &S,
    active: &[bool; 8],
    first: usize,
    force: &mut [V3],
    torque: &mut [V3],
) {
    gather_chunk::<crate::core::lanes::avx::A4, S>(sources, active, first, force, torque)
}

/// [`gather`] on the points `first..first + force.len()`, on lanes `T` of the instruction set of
/// the caller.
#[inline(always)]
fn gather_chunk<T: Lanes, S: ForceSources>(
    sources: &S,
    active: &[bool; 8],
    first: usize,
    force: &mut [V3],
    torque: &mut [V3],
) {
    for (k, (force, torque)) in force.iter_mut().zip(torque).enumerate() {
        let (mut f, mut t) = ([0.0; 3], [0.0; 3]);
        sources.add_forces::<T>(active, first + k, &mut f, &mut t);
        *force = f;
        *torque = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_keep_the_visit_order() {
        let entries = [(2u32, 7u32), (0, 1), (2, 3), (1, 4), (0, 9)];
        let mut inc = Incidence::default();
        inc.build(4, |f| {
            for &(r, i) in &entries {
                f(r, i);
            }
        });
        assert_eq!(inc.rows(), 4);
        assert_eq!(inc.row(0), &[1, 9]);
        assert_eq!(inc.row(1), &[4]);
        assert_eq!(inc.row(2), &[7, 3]);
        assert!(inc.row(3).is_empty());
    }

    #[test]
    fn rows_with_room_take_their_items_in_order() {
        // items 10, 20, 30 of row 0 and 5 of row 1, of which 20 and 5 not held yet
        let entries = [
            (0u32, 10u32, true),
            (1, 5, false),
            (0, 20, false),
            (0, 30, true),
        ];
        let mut inc = Incidence::default();
        inc.build_with_room(2, |f| {
            for &(r, i, held) in &entries {
                f(r, i, held);
            }
        });
        assert_eq!(inc.row(0), &[10, 30]);
        assert!(inc.row(1).is_empty());
        inc.insert(0, 20, |x| x > 20);
        inc.insert(1, 5, |x| x > 5);
        assert_eq!(inc.row(0), &[10, 20, 30]);
        assert_eq!(inc.row(1), &[5]);
    }

    struct Const(V3, bool);
    impl ForceSource for Const {
        fn active(&self) -> bool {
            self.1
        }
        fn add_forces<T: Lanes>(&self, i: usize, f: &mut V3, _t: &mut V3) {
            for c in 0..3 {
                f[c] += self.0[c] * i as f64;
            }
        }
    }

    #[test]
    fn gather_sums_active_sources_in_order_whatever_the_threads() {
        let (a, b, off) = (
            Const([1.0, 0.1, 1e-17], true),
            Const([1e16, 0.0, 1.0], true),
            Const([5.0; 3], false),
        );
        let n = 3 * CHUNK + 5;
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (mut f, mut t) = (vec![[9.0; 3]; n], vec![[9.0; 3]; n]);
            pool.install(|| gather(&(&a, &off, &b), &mut f, &mut t));
            (f, t)
        };
        let (f1, t1) = run(1);
        assert_eq!((f1.clone(), t1.clone()), run(2));
        for (i, f) in f1.iter().enumerate() {
            let x = i as f64;
            assert_eq!(*f, [x + 1e16 * x, 0.1 * x, 1e-17 * x + x]);
        }
        assert!(t1.iter().all(|t| *t == [0.0; 3]));
    }
}
