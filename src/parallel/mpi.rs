//! The MPI communicator (rsmpi): `MPI_Alltoallv` of byte buffers. MPI is initialised with
//! funneled threading (rayon threads compute inside a rank, only the main thread calls MPI).

use super::Comm;
use mpi::datatype::{Partition, PartitionMut};
use mpi::traits::*;

/// MPI_COMM_WORLD with the MPI environment it keeps alive.
pub struct MpiComm {
    world: mpi::topology::SimpleCommunicator,
    _universe: mpi::environment::Universe,
}

impl MpiComm {
    /// Initialises MPI (funneled threading); None if it cannot be (already initialised).
    pub fn init() -> Option<MpiComm> {
        let (universe, _threading) = mpi::initialize_with_threading(mpi::Threading::Funneled)?;
        Some(MpiComm {
            world: universe.world(),
            _universe: universe,
        })
    }

    /// Stops every rank with `code` (for failures the ranks could not agree on).
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        self.world.size() as usize
    }
    fn all_to_all(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        let n = self.size();
        let counts: Vec<i32> = send.iter().map(|b| b.len() as i32).collect();
        let mut rcounts = vec![0i32; n];
        self.world.all_to_all_into(&counts[..], &mut rcounts[..]);
        let displs = |c: &[i32]| {
            c.iter()
                .scan(0i32, |acc, &x| {
                    let d = *acc;
                    *acc += x;
                    Some(d)
                })
                .collect::<Vec<i32>>()
        };
        let (sd, rd) = (displs(&counts), displs(&rcounts));
        // one spare byte each, never counted: two empty buffers would share the same dangling
        // pointer, which MPI takes for an aliased send/receive buffer (MPI_ERR_ARG)
        let mut flat: Vec<u8> = send.concat();
        flat.push(0);
        let mut rbuf = vec![0u8; rcounts.iter().map(|&c| c as usize).sum::<usize>() + 1];
        {
            let sp = Partition::new(&flat[..], &counts[..], &sd[..]);
            let mut rp = PartitionMut::new(&mut rbuf[..], &rcounts[..], &rd[..]);
            self.world.all_to_all_varcount_into(&sp, &mut rp);
        }
        (0..n)
            .map(|s| rbuf[rd[s] as usize..(rd[s] + rcounts[s]) as usize].to_vec())
            .collect()
    }
}
