//! Sparse Cholesky (faer) with the symbolic analysis kept for as long as the pattern holds.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::sparse::BlockSparseMatrix;

/// Why a factorisation failed.
#[derive(Debug, Clone, PartialEq)]
pub enum CholeskyError {
    /// The matrix is not (numerically) positive definite.
    NotPositiveDefinite,
    /// The factor or its workspace (of this many bytes, when known) could not be allocated.
    OutOfMemory(Option<usize>),
    /// Another faer error.
    Other(String),
}

/// A sparse LL^T factorisation. The symbolic part (AMD ordering, elimination tree,
/// supernodes) is recomputed only when the block pattern changes.
///
/// Factorisation and solves run sequentially (`Par::Seq`): the parallel work of a step is
/// its assembly, and a sequential factorisation keeps results bitwise independent of the
/// thread count.
#[derive(Default)]
pub struct SparseCholesky {
    symbolic: Option<(super::sparse::BlockPattern, SymbolicCholesky<u32>)>,
    values: Vec<f64>,
    factor_buf: Option<MemBuffer>,
    solve_buf: Option<MemBuffer>,
    /// How many symbolic analyses were run (to test the reuse).
    pub symbolic_count: usize,
    /// Whether `values` holds a valid factor of the last matrix.
    factored: bool,
}

impl SparseCholesky {
    pub fn new() -> Self {
        Self::default()
    }

    fn symbolic_mat(a: &BlockSparseMatrix) -> SymbolicSparseColMatRef<'_, u32> {
        SymbolicSparseColMatRef::new_checked(a.dim(), a.dim(), &a.col_ptr, None, &a.row_idx)
    }

    /// Factorises `a` (upper triangle read).
    pub fn factorize(&mut self, a: &BlockSparseMatrix) -> Result<(), CholeskyError> {
        self.factored = false;
        let reuse = matches!(&self.symbolic, Some((p, _)) if *p == a.pattern);
        if !reuse {
            let sym = factorize_symbolic_cholesky(
                Self::symbolic_mat(a),
                Side::Upper,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| match e {
                faer::sparse::FaerError::OutOfMemory => CholeskyError::OutOfMemory(None),
                e => CholeskyError::Other(format!("{e:?}")),
            })?;
            // the factor's buffers are sized by the problem: allocated fallibly (the old
            // ones are released first, so a failure leaves nothing half-built behind)
            self.symbolic = None;
            self.factor_buf = None;
            self.solve_buf = None;
            self.values = Vec::new();
            let req = sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
            let oom = |req: faer::dyn_stack::StackReq| CholeskyError::OutOfMemory(Some(req.size_bytes()));
            self.factor_buf = Some(MemBuffer::try_new(req).map_err(|_| oom(req))?);
            let req = sym.solve_in_place_scratch::<f64>(1, Par::Seq);
            self.solve_buf = Some(MemBuffer::try_new(req).map_err(|_| oom(req))?);
            let len = sym.len_val();
            let mut values = Vec::new();
            values.try_reserve_exact(len).map_err(|_| CholeskyError::OutOfMemory(Some(len.saturating_mul(8))))?;
            values.resize(len, 0.0);
            self.values = values;
            self.symbolic = Some((a.pattern.clone(), sym));
            self.symbolic_count += 1;
        }
        let (_, sym) = self.symbolic.as_ref().expect("symbolic analysis present");
        let mat = SparseColMatRef::new(Self::symbolic_mat(a), &a.values);
        let stack = MemStack::new(self.factor_buf.as_mut().expect("factor workspace"));
        match sym.factorize_numeric_llt(
            &mut self.values,
            mat,
            Side::Upper,
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        ) {
            Ok(_) => {
                self.factored = true;
                Ok(())
            }
            Err(_) => Err(CholeskyError::NotPositiveDefinite),
        }
    }

    /// Solves A x = b in place (b becomes x). Requires a successful [`Self::factorize`].
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        assert!(self.factored, "solve without a factorisation");
        let (_, sym) = self.symbolic.as_ref().expect("symbolic analysis present");
        let llt = LltRef::<'_, u32, f64>::new(sym, &self.values);
        let n = b.len();
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        let stack = MemStack::new(self.solve_buf.as_mut().expect("solve workspace"));
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
    }

    /// Solves A X = B in place for `k` right-hand sides stored column by column in `b`
    /// (length `k x dim`); one blocked pass instead of `k` single solves.
    pub fn solve_many_in_place(&mut self, b: &mut [f64], k: usize) {
        assert!(self.factored, "solve without a factorisation");
        if k == 0 {
            return;
        }
        let (_, sym) = self.symbolic.as_ref().expect("symbolic analysis present");
        let n = b.len() / k;
        let req = sym.solve_in_place_scratch::<f64>(k, Par::Seq);
        let mut buf = MemBuffer::new(req);
        let llt = LltRef::<'_, u32, f64>::new(sym, &self.values);
        let rhs = MatMut::from_column_major_slice_mut(b, n, k);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut buf));
    }

    /// Bytes held by the numeric factor.
    pub fn factor_bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;
    use crate::solver::sparse::BlockPattern;

    #[test]
    fn solves_a_spd_system_and_reuses_the_analysis() {
        // A chain of 5 nodes, like a 1D Laplacian with 3x3 blocks, plus a diagonal shift.
        let stencils: Vec<[u32; 2]> = (0..4).map(|i| [i, i + 1]).collect();
        let p = BlockPattern::from_stencils(5, stencils.iter().map(|s| &s[..]));
        let mut a = BlockSparseMatrix::new(p);
        let mut chol = SparseCholesky::new();
        for shift in [0.1, 0.5] {
            a.clear();
            for s in &stencils {
                let k = Mat3::new(2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 1.5);
                a.add_block(s[0], s[0], &k);
                a.add_block(s[1], s[1], &k);
                a.add_block(s[0], s[1], &(-k));
            }
            for i in 0..5 {
                a.add_block(i, i, &(Mat3::identity() * shift));
            }
            chol.factorize(&a).unwrap();
            let x_true: Vec<f64> = (0..15).map(|i| (i as f64 * 0.7).sin()).collect();
            let mut b = vec![0.0; 15];
            a.mul_vec(&x_true, &mut b);
            chol.solve_in_place(&mut b);
            for (x, t) in b.iter().zip(&x_true) {
                assert!((x - t).abs() < 1e-12, "{x} vs {t}");
            }
        }
        assert_eq!(chol.symbolic_count, 1);
    }

    #[test]
    fn indefinite_matrix_is_reported() {
        let p = BlockPattern::from_stencils(1, std::iter::empty());
        let mut a = BlockSparseMatrix::new(p);
        a.add_block(0, 0, &Mat3::from_diagonal(&crate::math::Vec3::new(1.0, -1.0, 1.0)));
        assert_eq!(SparseCholesky::new().factorize(&a), Err(CholeskyError::NotPositiveDefinite));
    }
}
