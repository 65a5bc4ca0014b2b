//! The factorised KKT matrix of the sensitivity analysis and its solves.
//!
//! K is symmetric indefinite (`[[H, Jᵀ], [J, 0]]`, given already scaled by the caller). It is
//! factorised with faer's supernodal sparse LBLᵀ (Bunch–Kaufman pivoting within each
//! supernode, AMD fill-reducing ordering, from the lower triangle) of the *regularised*
//! `K_δ = K + diag(δ_x I, −δ_λ I)` ([`REGULARISATIONS`]): pivoting only within supernodes can
//! meet a zero pivot of the (2,2) block, which the −δ_λ shift removes, and +δ_x does the same
//! for flat directions of H. The solves are then iterative refinement against the exact K
//! (`x ← x + K_δ⁻¹ (b − K x)`, [`MAX_REFINEMENTS`] steps at most), which converges to K's
//! solution because the shift is small. When the refined residual stays above the caller's
//! limit, K is refactorised with faer's sparse LU (partial pivoting, no shift; measured more
//! than 10× slower on the ACT10 N = 50 KKT) and solved again; `pedalopt sensitivity` reports
//! which factorisation served.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, IntranodeLbltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, Par, Side};

/// The shifts δ tried in turn for the LBLᵀ factorisation (on the scaled K, whose entries are
/// O(1)). On the ACT10 N = 50 KKT (2026-12-23): δ = 1e-8 and below meet a zero pivot (the
/// solve is not finite), 1e-7 reaches a relative residual of 4e-11 after three refinement
/// steps, 1e-6 after seven, 1e-5 does not reach 1e-8 in ten.
pub const REGULARISATIONS: [f64; 3] = [1e-7, 1e-6, 1e-5];

/// Most iterative-refinement steps of a solve.
pub const MAX_REFINEMENTS: usize = 30;

/// Relative residual to which a solve is refined while each step still reduces it (the
/// caller's limit only decides whether the factorisation is replaced). A residual just under
/// the limit is not enough where K is ill-conditioned: on the TRACKING N = 50 barrier KKT
/// (2026-12-24) refinement stopped at 7.9e-9 and 7.8e-9 for two parameter batches whose
/// common column dJ*/dp then differed by 0.1 %; refined to 1e-12 the two batches' cadence →
/// metabolic derivative agrees to 3e-15 relative (1e-15 made `--method active-set` on ACT10
/// N = 50 with 64 parameters take 0.57 s instead of 0.40 s).
pub const REFINEMENT_TARGET: f64 = 1e-12;

/// Which factorisation serves the solves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Factorisation {
    /// LBLᵀ with this shift δ.
    Lblt(f64),
    Lu,
}

impl Factorisation {
    pub fn name(self) -> String {
        match self {
            Factorisation::Lblt(d) => format!("supernodal LBLT (Bunch-Kaufman), shift {d:.0e}"),
            Factorisation::Lu => "sparse LU".into(),
        }
    }
}

struct Lblt {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    subdiag: Vec<f64>,
    forward: Vec<usize>,
    inverse: Vec<usize>,
}

/// K (full, for products and LU; lower triangle for LBLᵀ) and its factorisation.
pub struct Kkt {
    full: SparseColMat<usize, f64>,
    lower: SparseColMat<usize, f64>,
    n_primal: usize,
    lblt: Option<Lblt>,
    lu: Option<faer::sparse::linalg::solvers::Lu<usize, f64>>,
    /// Index into [`REGULARISATIONS`] of the LBLᵀ factorisation in use.
    shift: usize,
}

impl Kkt {
    /// K from (row, column, value) triplets of the full symmetric matrix (duplicates summed),
    /// factorised with LBLᵀ after the first shift (module docs); the first `n_primal` rows and
    /// columns are the primal block (+δ), the others the multipliers' (−δ).
    pub fn new(
        order: usize,
        n_primal: usize,
        mut triplets: Vec<(usize, usize, f64)>,
    ) -> Result<Kkt, String> {
        // Every column gets a diagonal slot (the shift needs one; zero in the (2,2) block).
        for i in 0..order {
            triplets.push((i, i, 0.0));
        }
        triplets.sort_unstable_by_key(|&(r, c, _)| (c, r));
        let mut merged: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(triplets.len());
        for (r, c, v) in triplets {
            match merged.last_mut() {
                Some(last) if last.row == r && last.col == c => last.val += v,
                _ => merged.push(Triplet::new(r, c, v)),
            }
        }
        let full = SparseColMat::try_new_from_triplets(order, order, &merged)
            .map_err(|e| format!("matrix assembly: {e:?}"))?;
        let lower_triplets: Vec<_> = merged.iter().filter(|t| t.row >= t.col).copied().collect();
        let lower = SparseColMat::try_new_from_triplets(order, order, &lower_triplets)
            .map_err(|e| format!("matrix assembly: {e:?}"))?;
        let mut kkt = Kkt {
            full,
            lower,
            n_primal,
            lblt: None,
            lu: None,
            shift: 0,
        };
        kkt.lblt = Some(kkt.factorise_lblt(REGULARISATIONS[0])?);
        Ok(kkt)
    }

    /// LBLᵀ of the lower triangle with the diagonal shifted by +δ (primal) and −δ (multipliers).
    fn factorise_lblt(&self, delta: f64) -> Result<Lblt, String> {
        let n = self.lower.nrows();
        let mut shifted = self.lower.clone();
        {
            let col_ptr = shifted.col_ptr().to_vec();
            let row_idx = shifted.row_idx().to_vec();
            let values = shifted.val_mut();
            for c in 0..n {
                for q in col_ptr[c]..col_ptr[c + 1] {
                    if row_idx[q] == c {
                        values[q] += if c < self.n_primal { delta } else { -delta };
                    }
                }
            }
        }
        let symbolic = factorize_symbolic_cholesky(
            shifted.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| format!("symbolic factorisation: {e:?}"))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let mut subdiag = vec![0.0; n];
        let mut forward = vec![0usize; n];
        let mut inverse = vec![0usize; n];
        let mut buffer = MemBuffer::new(
            symbolic.factorize_numeric_intranode_lblt_scratch::<f64>(Par::Seq, Default::default()),
        );
        symbolic.factorize_numeric_intranode_lblt(
            &mut values,
            &mut subdiag,
            &mut forward,
            &mut inverse,
            shifted.as_ref(),
            Side::Lower,
            Par::Seq,
            MemStack::new(&mut buffer),
            Default::default(),
        );
        Ok(Lblt {
            symbolic,
            values,
            subdiag,
            forward,
            inverse,
        })
    }

    pub fn order(&self) -> usize {
        self.full.nrows()
    }

    pub fn nonzeros(&self) -> usize {
        self.full.compute_nnz()
    }

    pub fn factorisation(&self) -> Factorisation {
        if self.lu.is_some() {
            Factorisation::Lu
        } else {
            Factorisation::Lblt(REGULARISATIONS[self.shift])
        }
    }

    fn raw_solve(&self, b: &Mat<f64>) -> Mat<f64> {
        if let Some(lu) = &self.lu {
            return lu.solve(b);
        }
        let f = self.lblt.as_ref().expect("one factorisation exists");
        let n = self.order();
        let perm = faer::perm::PermRef::new_checked(&f.forward, &f.inverse, n);
        let r = IntranodeLbltRef::new(&f.symbolic, &f.values, &f.subdiag, perm);
        let mut x = b.clone();
        let mut buffer = MemBuffer::new(
            f.symbolic
                .solve_in_place_scratch::<f64>(b.ncols(), Par::Seq),
        );
        r.solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, MemStack::new(&mut buffer));
        x
    }

    /// Solve K X = B (columns of B) by iterative refinement; returns X and the largest
    /// relative residual max_k ‖K x_k − b_k‖∞ / ‖b_k‖∞ (0 for a zero column, ∞ when not
    /// finite). While the residual stays above `limit`, K is refactorised with the next shift
    /// of [`REGULARISATIONS`], then with LU.
    pub fn solve(&mut self, b: &Mat<f64>, limit: f64) -> Result<(Mat<f64>, f64), String> {
        loop {
            let (x, res) = self.refined(b);
            if res <= limit || self.lu.is_some() {
                return Ok((x, res));
            }
            if self.shift + 1 < REGULARISATIONS.len() {
                self.shift += 1;
                self.lblt = Some(self.factorise_lblt(REGULARISATIONS[self.shift])?);
            } else {
                self.lu = Some(self.full.sp_lu().map_err(|e| format!("sparse LU: {e:?}"))?);
                self.lblt = None;
            }
        }
    }

    fn refined(&self, b: &Mat<f64>) -> (Mat<f64>, f64) {
        let mut x = self.raw_solve(b);
        let mut r = b - &self.full * &x;
        let mut res = relative_residual(b, &r);
        for _ in 0..MAX_REFINEMENTS {
            if res <= REFINEMENT_TARGET {
                break;
            }
            let next = &x + self.raw_solve(&r);
            let next_r = b - &self.full * &next;
            let next_res = relative_residual(b, &next_r);
            if next_res.is_nan() || next_res >= res {
                break;
            }
            (x, r, res) = (next, next_r, next_res);
        }
        (x, res)
    }
}

/// max over columns of ‖r_k‖∞ / ‖b_k‖∞ (zero columns of b skipped; ∞ for non-finite r).
fn relative_residual(b: &Mat<f64>, r: &Mat<f64>) -> f64 {
    let mut worst = 0.0f64;
    for k in 0..b.ncols() {
        let bn = (0..b.nrows()).fold(0.0f64, |a, i| a.max(b[(i, k)].abs()));
        let mut rn = 0.0f64;
        for i in 0..b.nrows() {
            let v = r[(i, k)].abs();
            if !v.is_finite() {
                return f64::INFINITY;
            }
            rn = rn.max(v);
        }
        if bn > 0.0 {
            worst = worst.max(rn / bn);
        } else if rn > 0.0 {
            return f64::INFINITY;
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small saddle-point matrix [[H, Jᵀ], [J, 0]] with an indefinite H: both factorisations
    /// solve it to machine precision.
    #[test]
    fn saddle_point_systems_are_solved_by_lblt_and_lu() {
        let h = [[2.0, 0.5, 0.0], [0.5, -1.0, 0.3], [0.0, 0.3, 1.5]];
        let j = [[1.0, 1.0, 0.0], [0.0, 1.0, -1.0]];
        let mut t = Vec::new();
        for r in 0..3 {
            for c in 0..3 {
                if h[r][c] != 0.0 {
                    t.push((r, c, h[r][c]));
                }
            }
        }
        for (a, row) in j.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                if v != 0.0 {
                    t.push((3 + a, c, v));
                    t.push((c, 3 + a, v));
                }
            }
        }
        let b = Mat::<f64>::from_fn(5, 2, |i, k| {
            (i + 1) as f64 * if k == 0 { 1.0 } else { -0.5 }
        });
        let mut kkt = Kkt::new(5, 3, t.clone()).unwrap();
        let (x, res) = kkt.solve(&b, 1e-14).unwrap();
        assert!(res < 1e-13, "residual {res}");
        // Against the LU solve.
        let mut lu = Kkt::new(5, 3, t).unwrap();
        lu.lu = Some(lu.full.sp_lu().unwrap());
        let (y, _) = lu.solve(&b, 1e-14).unwrap();
        assert!((&x - &y).norm_max() < 1e-12);
        // K x = b holds entry by entry.
        let kx = &kkt.full * &x;
        assert!((&kx - &b).norm_max() < 1e-12);
    }
}
