//! Sparse symmetric positive-definite systems A·x = b, factored once and solved many times:
//! the multiplier system A = G·M⁻¹·Gᵀ of a bridging zone (constant while the overlap keeps its
//! reference configuration), by faer's sparse Cholesky A = L·Lᵀ (fill-reducing ordering and
//! symbolic factorisation once, numeric factorisation on [`SpdSolver::refactor`]). faer runs
//! sequentially here (`Par::Seq`), so every solve gives the same bits whatever the thread
//! count. A solve reuses the solver's workspace: it allocates nothing (the systems are small
//! and solved every step).

use std::sync::Arc;

use crate::core::error::{FracasError, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};

/// A factored SPD matrix.
pub struct SpdSolver {
    n: usize,
    symbolic: Arc<SymbolicCholesky<usize>>,
    /// The values of the factor L.
    values: Vec<f64>,
    /// The solves' workspace, and the right-hand-side count it is sized for.
    scratch: MemBuffer,
    columns: usize,
}

impl std::fmt::Debug for SpdSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpdSolver")
            .field("n", &self.n)
            .field("factor_values", &self.values.len())
            .finish()
    }
}

impl Clone for SpdSolver {
    fn clone(&self) -> SpdSolver {
        SpdSolver {
            n: self.n,
            symbolic: self.symbolic.clone(),
            values: self.values.clone(),
            scratch: workspace(&self.symbolic, self.columns),
            columns: self.columns,
        }
    }
}

/// The workspace of a solve with `columns` right-hand sides.
fn workspace(symbolic: &SymbolicCholesky<usize>, columns: usize) -> MemBuffer {
    MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(columns, Par::Seq))
}

/// The values of the factor L of `a` (lower triangle) on `symbolic`'s pattern.
fn numeric(
    symbolic: &SymbolicCholesky<usize>,
    a: &SparseColMat<usize, f64>,
    what: &str,
) -> Result<Vec<f64>> {
    let mut values = vec![0.0; symbolic.len_val()];
    let mut stack =
        MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
    symbolic
        .factorize_numeric_llt(
            &mut values,
            a.as_ref(),
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut stack),
            Default::default(),
        )
        .map_err(|e| not_spd(what, e))?;
    Ok(values)
}

/// The lower triangle of an n×n matrix from its entries (row, column, value), row ≥ column;
/// `what` names the system in errors.
fn lower(
    n: usize,
    entries: &[(usize, usize, f64)],
    what: &str,
) -> Result<SparseColMat<usize, f64>> {
    if let Some(&(r, c, v)) = entries
        .iter()
        .find(|&&(r, c, v)| r >= n || c > r || !v.is_finite())
    {
        return Err(FracasError::scene(
            format!("{what} entry"),
            None,
            format!("({r}, {c}) = {v}"),
            format!("finite entries of the lower triangle (column <= row < {n})"),
        ));
    }
    let t: Vec<Triplet<usize, usize, f64>> = entries
        .iter()
        .map(|&(r, c, v)| Triplet::new(r, c, v))
        .collect();
    SparseColMat::try_new_from_triplets(n, n, &t).map_err(|e| {
        FracasError::scene(
            format!("{what} pattern"),
            None,
            format!("{e:?}"),
            "a valid sparse matrix",
        )
    })
}

fn not_spd(what: &str, e: impl std::fmt::Debug) -> FracasError {
    FracasError::scene(
        what.to_string(),
        None,
        format!("a matrix whose Cholesky factorisation fails ({e:?})"),
        "a symmetric positive-definite matrix",
    )
}

impl SpdSolver {
    /// Factors the n×n SPD matrix given by the entries of its lower triangle (row ≥ column;
    /// repeated entries add up). A matrix that is not positive definite is an error naming
    /// `what`.
    pub fn factor(n: usize, entries: &[(usize, usize, f64)], what: &str) -> Result<SpdSolver> {
        let a = lower(n, entries, what)?;
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            Default::default(),
            Default::default(),
        )
        .map_err(|e| not_spd(what, e))?;
        let values = numeric(&symbolic, &a, what)?;
        let columns = 3;
        Ok(SpdSolver {
            n,
            scratch: workspace(&symbolic, columns),
            symbolic: Arc::new(symbolic),
            values,
            columns,
        })
    }

    /// Factors new values with the same pattern (the symbolic factorisation is kept).
    pub fn refactor(&mut self, entries: &[(usize, usize, f64)], what: &str) -> Result<()> {
        let a = lower(self.n, entries, what)?;
        self.values = numeric(&self.symbolic, &a, what)?;
        Ok(())
    }

    /// Order n of the system.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the system is empty.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Solves A·x = b in place (`b` becomes x), for `b` of length n.
    pub fn solve(&mut self, b: &mut [f64]) {
        self.solve_columns(b, 1);
    }

    /// Solves A·X = B in place for the `k` columns of B, stored one after the other in `b`
    /// (length k·n): one sweep of the factor for all of them.
    pub fn solve_columns(&mut self, b: &mut [f64], k: usize) {
        assert_eq!(
            b.len(),
            k * self.n,
            "right-hand sides of the system's order"
        );
        if k > self.columns {
            self.scratch = workspace(&self.symbolic, k);
            self.columns = k;
        }
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, self.n, k),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = G·D·Gᵀ + I for a random sparse G (rows: constraints, columns: DOFs), as a list of
    /// lower-triangle entries, and the dense A.
    fn system(n: usize, seed: u64) -> (Vec<(usize, usize, f64)>, Vec<Vec<f64>>) {
        let mut s = seed;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let dofs = 3 * n;
        let g: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|_| {
                (0..4)
                    .map(|_| ((r() * dofs as f64) as usize, r() - 0.5))
                    .collect()
            })
            .collect();
        let d: Vec<f64> = (0..dofs).map(|_| 0.5 + r()).collect();
        let mut a = vec![vec![0.0; n]; n];
        for i in 0..n {
            a[i][i] += 1.0;
            for j in 0..n {
                for &(p, gi) in &g[i] {
                    for &(q, gj) in &g[j] {
                        if p == q {
                            a[i][j] += gi * d[p] * gj;
                        }
                    }
                }
            }
        }
        let entries = (0..n)
            .flat_map(|i| (0..=i).map(move |j| (i, j)))
            .filter(|&(i, j)| a[i][j] != 0.0)
            .map(|(i, j)| (i, j, a[i][j]))
            .collect();
        (entries, a)
    }

    #[test]
    fn solves_to_round_off_and_refactors_with_the_same_pattern() {
        let n = 60;
        let (entries, a) = system(n, 7);
        let mut solver = SpdSolver::factor(n, &entries, "test system").unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = b.clone();
        solver.solve(&mut x);
        let residual = (0..n)
            .map(|i| (0..n).map(|j| a[i][j] * x[j]).sum::<f64>() - b[i])
            .fold(0.0, |m: f64, v| m.max(v.abs()));
        assert!(residual < 1e-12, "residual {residual}");
        // twice the matrix: half the solution
        let doubled: Vec<_> = entries.iter().map(|&(i, j, v)| (i, j, 2.0 * v)).collect();
        solver.refactor(&doubled, "test system").unwrap();
        let mut y = b.clone();
        solver.solve(&mut y);
        for (x, y) in x.iter().zip(&y) {
            assert!((x - 2.0 * y).abs() < 1e-12 * x.abs().max(1.0));
        }
    }

    #[test]
    fn bad_systems_are_named_errors() {
        let e =
            SpdSolver::factor(2, &[(0, 0, 1.0), (1, 1, -1.0)], "zone 3 multipliers").unwrap_err();
        assert!(
            e.to_string().contains("zone 3 multipliers")
                && e.to_string().contains("positive-definite"),
            "{e}"
        );
        let e = SpdSolver::factor(2, &[(0, 1, 1.0)], "zone 3 multipliers").unwrap_err();
        assert!(e.to_string().contains("lower triangle"), "{e}");
        let e = SpdSolver::factor(2, &[(0, 0, f64::NAN)], "zone 3 multipliers").unwrap_err();
        assert!(e.to_string().contains("NaN"), "{e}");
    }
}
