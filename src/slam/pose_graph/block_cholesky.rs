//! Sparse Cholesky factorisation of a symmetric positive-definite matrix made of 3×3 blocks
//! (one block row per free pose), with a minimum-degree elimination order computed on the
//! block graph. The symbolic pattern (the filled graph) falls out of the ordering itself.

use nalgebra::{Matrix3, Vector3};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The elimination order and the filled column patterns, reusable while the graph's edges stay.
#[derive(Debug, Clone)]
pub(crate) struct Symbolic {
    /// `order[p]` = the block eliminated at position p.
    order: Vec<usize>,
    /// `position[b]` = where block b is eliminated.
    position: Vec<usize>,
    /// Per position, the positions (> p, ascending) of the blocks below the diagonal.
    pattern: Vec<Vec<usize>>,
}

/// The sorted union of `a` without `skip_a` and `b` without `skip_b` (both sorted, distinct).
fn merge_without(a: &[usize], skip_a: usize, b: &[usize], skip_b: usize) -> Vec<usize> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    loop {
        let next = match (a.get(i), b.get(j)) {
            (Some(&x), Some(&y)) if x == y => {
                i += 1;
                j += 1;
                x
            }
            (Some(&x), Some(&y)) if x < y => {
                i += 1;
                x
            }
            (Some(&x), None) => {
                i += 1;
                x
            }
            (_, Some(&y)) => {
                j += 1;
                y
            }
            (None, None) => break,
        };
        if next != skip_a && next != skip_b {
            out.push(next);
        }
    }
    out
}

impl Symbolic {
    /// Minimum-degree ordering (ties broken by the lowest index) of `n` blocks with the given
    /// off-diagonal couplings; also records each eliminated block's remaining neighbours.
    pub(crate) fn new(n: usize, couplings: &[(usize, usize)]) -> Self {
        // Sorted neighbour lists: eliminating a block merges its list into each neighbour's.
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(a, b) in couplings {
            if a != b {
                adj[a].push(b);
                adj[b].push(a);
            }
        }
        for list in &mut adj {
            list.sort_unstable();
            list.dedup();
        }
        let mut heap: BinaryHeap<Reverse<(usize, usize)>> =
            (0..n).map(|v| Reverse((adj[v].len(), v))).collect();
        let mut done = vec![false; n];
        let mut order = Vec::with_capacity(n);
        let mut neighbours_at_elimination: Vec<Vec<usize>> = Vec::with_capacity(n);
        while let Some(Reverse((deg, v))) = heap.pop() {
            if done[v] || deg != adj[v].len() {
                continue;
            }
            done[v] = true;
            let nb = std::mem::take(&mut adj[v]);
            for &a in &nb {
                // a's neighbours become its old ones but v, joined by v's others (the fill).
                let merged = merge_without(&adj[a], v, &nb, a);
                adj[a] = merged;
                heap.push(Reverse((adj[a].len(), a)));
            }
            order.push(v);
            neighbours_at_elimination.push(nb);
        }
        let mut position = vec![0; n];
        for (p, &v) in order.iter().enumerate() {
            position[v] = p;
        }
        let pattern = neighbours_at_elimination
            .into_iter()
            .map(|nb| {
                let mut ps: Vec<usize> = nb.into_iter().map(|b| position[b]).collect();
                ps.sort_unstable();
                ps
            })
            .collect();
        Self {
            order,
            position,
            pattern,
        }
    }

    /// Number of off-diagonal blocks of the factor (a measure of fill-in).
    pub(crate) fn factor_blocks(&self) -> usize {
        self.pattern.iter().map(Vec::len).sum()
    }
}

/// A block matrix laid out on a symbolic pattern: diagonal blocks plus, per column position, the
/// blocks below the diagonal.
#[derive(Debug, Clone)]
pub(crate) struct BlockMatrix<'a> {
    sym: &'a Symbolic,
    diag: Vec<Matrix3<f64>>,
    lower: Vec<Vec<Matrix3<f64>>>,
}

impl<'a> BlockMatrix<'a> {
    pub(crate) fn zeros(sym: &'a Symbolic) -> Self {
        Self {
            sym,
            diag: vec![Matrix3::zeros(); sym.order.len()],
            lower: sym
                .pattern
                .iter()
                .map(|p| vec![Matrix3::zeros(); p.len()])
                .collect(),
        }
    }

    /// Adds `m` to the diagonal block of block `b`.
    pub(crate) fn add_diag(&mut self, b: usize, m: &Matrix3<f64>) {
        self.diag[self.sym.position[b]] += m;
    }

    /// Adds `m` to block (row a, column b) and its transpose to (b, a); a ≠ b must be coupled.
    pub(crate) fn add_off(&mut self, a: usize, b: usize, m: &Matrix3<f64>) -> bool {
        let (pa, pb) = (self.sym.position[a], self.sym.position[b]);
        let (row, col, block) = if pa > pb {
            (pa, pb, *m)
        } else {
            (pb, pa, m.transpose())
        };
        match self.sym.pattern[col].binary_search(&row) {
            Ok(k) => {
                self.lower[col][k] += block;
                true
            }
            Err(_) => false,
        }
    }

    /// Multiplies every diagonal block's diagonal by (1 + λ) and adds λ·floor (Levenberg-Marquardt).
    pub(crate) fn damp(&mut self, lambda: f64, floor: f64) {
        for d in &mut self.diag {
            for i in 0..3 {
                d[(i, i)] += lambda * (d[(i, i)] + floor);
            }
        }
    }

    /// Factorises in place (right-looking block Cholesky) and solves `self · x = rhs`, with
    /// `rhs` indexed by block. Returns `None` if the matrix is not positive definite.
    pub(crate) fn solve(mut self, rhs: &[Vector3<f64>]) -> Option<Vec<Vector3<f64>>> {
        let n = self.diag.len();
        let pattern = &self.sym.pattern;
        let mut l_diag = Vec::with_capacity(n);
        for k in 0..n {
            let lkk = self.diag[k].cholesky()?.l();
            let inv_t = lkk.try_inverse()?.transpose();
            for blk in &mut self.lower[k] {
                *blk *= inv_t;
            }
            let col = std::mem::take(&mut self.lower[k]);
            for (a, &i) in pattern[k].iter().enumerate() {
                let lik = col[a];
                self.diag[i] -= lik * lik.transpose();
                for (b, &j) in pattern[k].iter().enumerate().take(a) {
                    // Row i > column j, both in k's pattern: (i, j) is in j's pattern.
                    let pos = pattern[j].binary_search(&i).ok()?;
                    self.lower[j][pos] -= lik * col[b].transpose();
                }
            }
            self.lower[k] = col;
            l_diag.push(lkk);
        }
        // Forward: L y = b (positions).
        let mut y: Vec<Vector3<f64>> = (0..n).map(|p| rhs[self.sym.order[p]]).collect();
        for k in 0..n {
            let yk = l_diag[k].solve_lower_triangular(&y[k])?;
            y[k] = yk;
            for (a, &i) in pattern[k].iter().enumerate() {
                y[i] -= self.lower[k][a] * yk;
            }
        }
        // Backward: Lᵀ x = y.
        for k in (0..n).rev() {
            let mut v = y[k];
            for (a, &i) in pattern[k].iter().enumerate() {
                v -= self.lower[k][a].transpose() * y[i];
            }
            y[k] = l_diag[k].transpose().solve_upper_triangular(&v)?;
        }
        let mut x = vec![Vector3::zeros(); n];
        for (p, &b) in self.sym.order.iter().enumerate() {
            x[b] = y[p];
        }
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn eliminating_a_block_joins_its_neighbours_lists() {
        assert_eq!(
            merge_without(&[1, 4, 7, 9], 4, &[2, 3, 7, 9, 12], 3),
            vec![1, 2, 7, 9, 12]
        );
        assert_eq!(merge_without(&[5], 5, &[], 0), Vec::<usize>::new());
        assert_eq!(merge_without(&[], 0, &[0, 8], 0), vec![8]);
    }

    #[test]
    fn matches_a_dense_solve_on_a_loop_with_chords() {
        let n = 12;
        let mut couplings: Vec<(usize, usize)> = (0..n - 1).map(|i| (i, i + 1)).collect();
        couplings.extend([(0, 11), (2, 9), (4, 7)]);
        let sym = Symbolic::new(n, &couplings);
        let mut m = BlockMatrix::zeros(&sym);
        let mut dense = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for (e, &(a, b)) in couplings.iter().enumerate() {
            let f = e as f64 * 0.1;
            let off = Matrix3::new(-1.0, 0.1 * f, 0.0, 0.2, -1.0 - f, 0.05, 0.0, 0.1, -0.5);
            assert!(m.add_off(a, b, &off));
            dense.fixed_view_mut::<3, 3>(3 * a, 3 * b).copy_from(&off);
            dense
                .fixed_view_mut::<3, 3>(3 * b, 3 * a)
                .copy_from(&off.transpose());
        }
        for b in 0..n {
            let d = Matrix3::from_diagonal(&Vector3::new(8.0, 9.0, 7.0)) + Matrix3::repeat(0.1);
            m.add_diag(b, &d);
            let mut v = dense.fixed_view_mut::<3, 3>(3 * b, 3 * b);
            v += d;
        }
        let rhs: Vec<Vector3<f64>> = (0..n)
            .map(|i| Vector3::new(i as f64, 1.0 - i as f64, 0.5))
            .collect();
        let x = m.solve(&rhs).unwrap();
        let flat =
            nalgebra::DVector::from_iterator(3 * n, rhs.iter().flat_map(|v| v.iter().copied()));
        let xd = dense.cholesky().unwrap().solve(&flat);
        for b in 0..n {
            for k in 0..3 {
                assert!((x[b][k] - xd[3 * b + k]).abs() < 1e-10);
            }
        }
        assert!(sym.factor_blocks() >= couplings.len());
    }
}
