//! Domain decomposition (docs/ARCHITECTURE.md §3 and §7, "MPI"): the DEs are split
//! into geometric sub-domains by weighted recursive coordinate bisection ([`rcb`]); each rank
//! simulates the DEs it owns plus remote copies ("ghosts") of the DEs of other ranks within a
//! halo of its sub-domain ([`distributed`]). Ranks talk through the [`Comm`] trait: one
//! process ([`SingleProcess`]), threads in one process ([`ThreadComm`], for tests) or MPI
//! (`mpi` feature, [`mpi::MpiComm`]).
//!
//! Results do not depend on the number of ranks, bit for bit: every rank holds its DEs in
//! global row order, computes every pair force that touches one of its DEs from bit-identical
//! copies, and sums each DE's pair forces in the serial order; see [`distributed`].

pub mod distributed;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod rcb;

use std::sync::{Arc, Barrier, Mutex};

/// What the decomposition needs from a communicator: an all-to-all exchange of byte buffers
/// (everything else is built on it) and its size and rank.
pub trait Comm {
    /// This rank, 0..size.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Sends `send[s]` to rank s (every rank calls it); returns what each rank sent here.
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>>;

    /// The same bytes to every rank; returns every rank's bytes, by rank.
    fn all_gather(&self, bytes: Vec<u8>) -> Vec<Vec<u8>> {
        self.all_to_all(vec![bytes; self.size()])
    }
    /// Largest value over the ranks.
    fn max_f64(&self, x: f64) -> f64 {
        self.all_gather(x.to_le_bytes().to_vec())
            .iter()
            .map(|b| f64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// Sum over the ranks, in rank order.
    fn sum_u64(&self, x: u64) -> u64 {
        self.all_gather(x.to_le_bytes().to_vec())
            .iter()
            .map(|b| u64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
            .sum()
    }
    /// Whether some rank says true.
    fn any(&self, x: bool) -> bool {
        self.all_gather(vec![x as u8]).iter().any(|b| b[0] != 0)
    }
}

/// A borrowed communicator is one too (the caller keeps it, e.g. for a last barrier).
impl<T: Comm + ?Sized> Comm for &T {
    fn rank(&self) -> usize {
        (**self).rank()
    }
    fn size(&self) -> usize {
        (**self).size()
    }
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        (**self).all_to_all(send)
    }
}

/// The single-process communicator: rank 0 of 1.
#[derive(Debug, Default, Clone, Copy)]
pub struct SingleProcess;

impl Comm for SingleProcess {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        send
    }
}

/// Ranks as threads of one process (tests and debugging without MPI): `ThreadComm::world(n)`
/// gives one communicator per rank, to move into n threads.
#[derive(Clone)]
pub struct ThreadComm {
    rank: usize,
    size: usize,
    shared: Arc<(Barrier, Mutex<Vec<Vec<Option<Vec<u8>>>>>)>,
}

impl ThreadComm {
    /// The `n` communicators of an n-rank world.
    pub fn world(n: usize) -> Vec<ThreadComm> {
        let shared = Arc::new((Barrier::new(n), Mutex::new(vec![vec![None; n]; n])));
        (0..n)
            .map(|rank| ThreadComm {
                rank,
                size: n,
                shared: shared.clone(),
            })
            .collect()
    }
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let (barrier, boxes) = &*self.shared;
        {
            let mut b = boxes.lock().expect("mailbox");
            for (s, bytes) in send.into_iter().enumerate() {
                b[s][self.rank] = Some(bytes);
            }
        }
        barrier.wait();
        let got = {
            let mut b = boxes.lock().expect("mailbox");
            b[self.rank]
                .iter_mut()
                .map(|x| x.take().expect("every rank sent"))
                .collect()
        };
        barrier.wait();
        got
    }
}
