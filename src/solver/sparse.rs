//! Symmetric block-sparse matrices over 3-DOF nodes, stored as the upper triangle in
//! compressed sparse column form (the layout faer's sparse Cholesky reads).
//!
//! Node `I` owns scalar rows/columns `3I .. 3I + 3`. Every scalar column `3J + c` of block
//! column `J` holds, in order, the three rows of each off-diagonal block `I < J` of the
//! pattern (ascending `I`) and then rows `3J ..= 3J + c` of the diagonal block. So a block
//! `(I, J)` starts at the same in-column offset in all three columns of `J`: one `u32` per
//! block locates all its entries.

/// The block pattern: for each block column `J`, the ascending block rows `I <= J`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlockPattern {
    /// Block column pointers into `block_rows` (length nodes + 1).
    pub block_col_ptr: Vec<u32>,
    /// Block row indices, ascending within a column, the diagonal last.
    pub block_rows: Vec<u32>,
}

impl BlockPattern {
    /// Builds the pattern in which every pair of nodes of one stencil is coupled
    /// (a stencil is the list of nodes one element or constraint touches). Every node has
    /// its diagonal block.
    pub fn from_stencils<'a>(node_count: usize, stencils: impl IntoIterator<Item = &'a [u32]>) -> BlockPattern {
        let stencils: Vec<&[u32]> = stencils.into_iter().collect();
        Self::try_from_stencils(node_count, stencils.iter().copied())
            .unwrap_or_else(|_| std::alloc::handle_alloc_error(std::alloc::Layout::new::<BlockPattern>()))
    }

    /// [`BlockPattern::from_stencils`], with `OutOfMemory` when it does not fit. Entries
    /// `u32::MAX` (no node) are skipped. Two passes over the stencils: the couplings are
    /// counted per column, then written into one flat array, sorted and deduplicated.
    pub fn try_from_stencils<'a>(
        node_count: usize,
        stencils: impl Iterator<Item = &'a [u32]> + Clone,
    ) -> crate::error::Result<BlockPattern> {
        use crate::alloc::{filled, vec_with_capacity};
        let pairs = |s: &'a [u32]| {
            s.iter().flat_map(move |&a| s.iter().filter(move |&&b| a < b && b != u32::MAX).map(move |&b| (a, b)))
        };
        // column b's candidates at flat[start[b]..start[b + 1]]: its diagonal, then the rows
        let mut start = filled(node_count + 1, 0usize, "the matrix pattern")?;
        for j in 0..node_count {
            start[j + 1] = 1;
        }
        for (_, b) in stencils.clone().flat_map(pairs) {
            start[b as usize + 1] += 1;
        }
        for j in 0..node_count {
            start[j + 1] += start[j];
        }
        let mut flat = filled(start[node_count], 0u32, "the matrix pattern")?;
        let mut fill = crate::alloc::copy(&start[..node_count], "the matrix pattern")?;
        for (j, f) in fill.iter_mut().enumerate() {
            flat[*f] = j as u32;
            *f += 1;
        }
        for (a, b) in stencils.flat_map(pairs) {
            flat[fill[b as usize]] = a;
            fill[b as usize] += 1;
        }
        drop(fill);
        let mut block_col_ptr = vec_with_capacity(node_count + 1, "the matrix pattern")?;
        let mut block_rows = vec_with_capacity(flat.len(), "the matrix pattern")?;
        block_col_ptr.push(0);
        for j in 0..node_count {
            let c = &mut flat[start[j]..start[j + 1]];
            c.sort_unstable();
            let first = block_rows.len();
            for &i in c.iter() {
                if block_rows.len() == first || block_rows[block_rows.len() - 1] != i {
                    block_rows.push(i);
                }
            }
            block_col_ptr.push(block_rows.len() as u32);
        }
        Ok(BlockPattern { block_col_ptr, block_rows })
    }

    pub fn node_count(&self) -> usize {
        self.block_col_ptr.len() - 1
    }

    /// In-column offset of block `(i, j)`, `i <= j`, in a matrix of this pattern (see
    /// [`BlockSparseMatrix::block_offset`]). Panics if the block is not in the pattern.
    pub fn block_offset(&self, i: u32, j: u32) -> u32 {
        let k = self.find(i, j).expect("block not in the pattern");
        3 * (k as u32 - self.block_col_ptr[j as usize])
    }

    /// Position of block `(i, j)`, `i <= j`, within `block_rows`, if present.
    pub fn find(&self, i: u32, j: u32) -> Option<usize> {
        let lo = self.block_col_ptr[j as usize] as usize;
        let hi = self.block_col_ptr[j as usize + 1] as usize;
        self.block_rows[lo..hi].binary_search(&i).ok().map(|k| lo + k)
    }
}

/// A symmetric matrix with a [`BlockPattern`], upper triangle in scalar CSC.
#[derive(Clone, Debug)]
pub struct BlockSparseMatrix {
    pub pattern: BlockPattern,
    /// Scalar column pointers (length 3 nodes + 1).
    pub col_ptr: Vec<u32>,
    /// Scalar row indices.
    pub row_idx: Vec<u32>,
    /// Values, aligned with `row_idx`.
    pub values: Vec<f64>,
}

impl BlockSparseMatrix {
    pub fn new(pattern: BlockPattern) -> BlockSparseMatrix {
        Self::try_new(pattern)
            .unwrap_or_else(|_| std::alloc::handle_alloc_error(std::alloc::Layout::new::<BlockSparseMatrix>()))
    }

    /// [`BlockSparseMatrix::new`], with `OutOfMemory` when its arrays do not fit.
    pub fn try_new(pattern: BlockPattern) -> crate::error::Result<BlockSparseMatrix> {
        let n = pattern.node_count();
        // 9 scalars per off-diagonal block, 6 per diagonal one (its upper triangle)
        let entries = 9 * (pattern.block_rows.len() - n) + 6 * n;
        let mut col_ptr = crate::alloc::vec_with_capacity(3 * n + 1, "the Newton matrix's columns")?;
        let mut row_idx = crate::alloc::vec_with_capacity(entries, "the Newton matrix's rows")?;
        col_ptr.push(0u32);
        for j in 0..n {
            let rows = &pattern.block_rows[pattern.block_col_ptr[j] as usize..pattern.block_col_ptr[j + 1] as usize];
            for c in 0..3u32 {
                for &i in rows {
                    let last = if i as usize == j { c } else { 2 };
                    for r in 0..=last {
                        row_idx.push(3 * i + r);
                    }
                }
                col_ptr.push(row_idx.len() as u32);
            }
        }
        let values = crate::alloc::filled(row_idx.len(), 0.0, "the Newton matrix's values")?;
        Ok(BlockSparseMatrix { pattern, col_ptr, row_idx, values })
    }

    /// Scalar dimension (3 per node).
    pub fn dim(&self) -> usize {
        self.col_ptr.len() - 1
    }

    /// In-column offset of block `(i, j)`, `i <= j`: its entry `(3i + r, 3j + c)` is at
    /// `col_ptr[3j + c] + offset + r`. Panics if the block is not in the pattern.
    pub fn block_offset(&self, i: u32, j: u32) -> u32 {
        self.pattern.block_offset(i, j)
    }

    pub fn clear(&mut self) {
        self.values.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Adds the 3x3 block `b` at block `(i, j)` given its precomputed in-column `offset`.
    /// For `i == j` only the upper triangle of `b` is read; for `i > j` pass the block
    /// transposed to `(j, i)` instead (callers keep `i <= j`).
    #[inline]
    pub fn add_block_at(&mut self, i: u32, j: u32, offset: u32, b: &crate::math::Mat3) {
        add_block_raw(&self.col_ptr, &mut self.values, i, j, offset, b);
    }

    /// Adds `b` to block `(i, j)` (any order), looking the block up.
    pub fn add_block(&mut self, i: u32, j: u32, b: &crate::math::Mat3) {
        if i <= j {
            let off = self.block_offset(i, j);
            self.add_block_at(i, j, off, b);
        } else {
            let off = self.block_offset(j, i);
            self.add_block_at(j, i, off, &b.transpose());
        }
    }

    /// y = A x for the full symmetric matrix.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for col in 0..self.dim() {
            for k in self.col_ptr[col] as usize..self.col_ptr[col + 1] as usize {
                let row = self.row_idx[k] as usize;
                let a = self.values[k];
                y[row] += a * x[col];
                if row != col {
                    y[col] += a * x[row];
                }
            }
        }
    }

    /// The entry (row, col) of the symmetric matrix (slow; for tests).
    pub fn get(&self, row: usize, col: usize) -> f64 {
        let (r, c) = if row <= col { (row, col) } else { (col, row) };
        let lo = self.col_ptr[c] as usize;
        let hi = self.col_ptr[c + 1] as usize;
        match self.row_idx[lo..hi].binary_search(&(r as u32)) {
            Ok(k) => self.values[lo + k],
            Err(_) => 0.0,
        }
    }
}

/// The core of [`BlockSparseMatrix::add_block_at`], on raw parts, for parallel scatter.
#[inline]
pub fn add_block_raw(col_ptr: &[u32], values: &mut [f64], i: u32, j: u32, offset: u32, b: &crate::math::Mat3) {
    for c in 0..3usize {
        let base = (col_ptr[3 * j as usize + c] + offset) as usize;
        let last = if i == j { c } else { 2 };
        for r in 0..=last {
            values[base + r] += b[(r, c)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;

    #[test]
    fn blocks_land_where_get_finds_them() {
        let p = BlockPattern::from_stencils(4, [&[0u32, 2][..], &[2, 3][..], &[1, 3, 0][..]]);
        let mut m = BlockSparseMatrix::new(p);
        let b = Mat3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        m.add_block(2, 0, &b); // stored transposed at (0, 2)
        m.add_block(3, 3, &(b + b.transpose()));
        for r in 0..3 {
            for c in 0..3 {
                assert_eq!(m.get(6 + r, c), b[(r, c)]);
                assert_eq!(m.get(c, 6 + r), b[(r, c)]);
                assert_eq!(m.get(9 + r, 9 + c), (b + b.transpose())[(r, c)]);
            }
        }
        assert_eq!(m.get(3, 6), 0.0); // (1, 2) is not coupled
                                      // Rows within each column ascend (faer requires sorted CSC).
        for col in 0..m.dim() {
            let rows = &m.row_idx[m.col_ptr[col] as usize..m.col_ptr[col + 1] as usize];
            assert!(rows.windows(2).all(|w| w[0] < w[1]));
            assert!(*rows.last().unwrap() as usize == col);
        }
    }
}
