//! Symmetric envelope (skyline / profile) matrix with in-place Cholesky factorisation.
//!
//! The belt is a ring: in station-major DOF order the stiffness is banded (half
//! bandwidth ≈ 3 stations × 3 N_w DOFs) except for the rows of the last two stations,
//! which couple back to the first stations (the wrap-around corner blocks), and the
//! rim-rotation row, which couples to every tangential DOF. A row-wise envelope
//! stores exactly that: row `i` keeps columns `first[i]..=i`. The pattern is built
//! once from the element connectivity; values are refilled in place and the
//! factorisation `A = L Lᵀ` overwrites the values, so there is no allocation after
//! construction. Fill-in stays inside the envelope by construction.
//!
//! Cost: factorisation Σᵢ (i − firstᵢ)², solve 4·nnz flops.

/// Lower-triangular envelope storage of a symmetric matrix.
#[derive(Debug, Clone)]
pub struct Envelope {
    n: usize,
    first: Vec<usize>,
    ptr: Vec<usize>,
    val: Vec<f64>,
    /// Per row, a column range [lo, hi) of the factor whose entries are negligible
    /// (|L_ij| ≤ 1e-18·max_j |L_ij|) and skipped by the solve; empty before
    /// factorisation. The border rows of a ring factor decay exponentially away from
    /// their wrap partners, so this removes most of the wrap-around fill from the
    /// solve at a relative cost below 1e-14.
    skip: Vec<(usize, usize)>,
}

impl Envelope {
    /// Builds the pattern from `first[i]` = smallest column index coupled to row `i`
    /// (`first[i] <= i`).
    pub fn new(first: Vec<usize>) -> Self {
        let n = first.len();
        let mut ptr = Vec::with_capacity(n + 1);
        let mut acc = 0usize;
        for (i, &f) in first.iter().enumerate() {
            debug_assert!(f <= i);
            ptr.push(acc);
            acc += i - f + 1;
        }
        ptr.push(acc);
        Self {
            n,
            first,
            ptr,
            val: vec![0.0; acc],
            skip: vec![(0, 0); n],
        }
    }

    /// Entries the solve actually touches (after factorisation).
    pub fn nnz_solve(&self) -> usize {
        self.val.len() - self.skip.iter().map(|(lo, hi)| hi - lo).sum::<usize>()
    }

    fn find_skips(&mut self) {
        for i in 0..self.n {
            let fi = self.first[i];
            let row = &self.val[self.ptr[i]..self.ptr[i + 1]];
            let off = &row[..i - fi];
            self.skip[i] = (fi, fi);
            if off.len() < 64 {
                continue;
            }
            let amax = off
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
                .max(row[i - fi].abs());
            let eps = 1e-18 * amax;
            // longest run of negligible entries
            let (mut best, mut start) = ((0usize, 0usize), None);
            for (k, v) in off.iter().enumerate() {
                if v.abs() <= eps {
                    if start.is_none() {
                        start = Some(k);
                    }
                } else if let Some(s0) = start.take()
                    && k - s0 > best.1 - best.0
                {
                    best = (s0, k);
                }
            }
            if let Some(s0) = start
                && off.len() - s0 > best.1 - best.0
            {
                best = (s0, off.len());
            }
            if best.1 - best.0 >= 32 {
                self.skip[i] = (fi + best.0, fi + best.1);
            }
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Stored entries (lower triangle incl. diagonal).
    pub fn nnz(&self) -> usize {
        self.val.len()
    }

    /// Sets all values to zero (pattern kept).
    pub fn clear(&mut self) {
        self.val.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Copies the values of another matrix with the same pattern.
    pub fn copy_from(&mut self, other: &Envelope) {
        debug_assert_eq!(self.first, other.first);
        self.val.copy_from_slice(&other.val);
    }

    /// `self += s * other` (same pattern).
    pub fn add_scaled(&mut self, s: f64, other: &Envelope) {
        for (a, b) in self.val.iter_mut().zip(&other.val) {
            *a += s * b;
        }
    }

    /// Adds `v` to entry (i, j) and its symmetric counterpart. Returns `false` (and
    /// drops the value) if (i, j) lies outside the envelope.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) -> bool {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        let f = self.first[r];
        if c < f {
            return false;
        }
        self.val[self.ptr[r] + c - f] += v;
        true
    }

    /// Entry (i, j) of the (unfactorised) matrix; 0 outside the envelope.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        let f = self.first[r];
        if c < f {
            0.0
        } else {
            self.val[self.ptr[r] + c - f]
        }
    }

    /// Replaces row/column `k` by the identity row (Dirichlet condition on DOF k).
    pub fn set_identity_row(&mut self, k: usize) {
        let f = self.first[k];
        for c in f..k {
            self.val[self.ptr[k] + c - f] = 0.0;
        }
        self.val[self.ptr[k + 1] - 1] = 1.0;
        for r in (k + 1)..self.n {
            let fr = self.first[r];
            if k >= fr {
                self.val[self.ptr[r] + k - fr] = 0.0;
            }
        }
    }

    /// y = A x for the unfactorised symmetric matrix.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.n {
            let f = self.first[i];
            let row = &self.val[self.ptr[i]..self.ptr[i + 1]];
            let diag = row[row.len() - 1];
            let mut s = diag * x[i];
            let xi = x[i];
            for (k, &a) in row[..row.len() - 1].iter().enumerate() {
                s += a * x[f + k];
                y[f + k] += a * xi;
            }
            y[i] += s;
        }
    }

    /// In-place Cholesky A = L Lᵀ. Returns the failing row and pivot if A is not
    /// positive definite.
    pub fn factorize(&mut self) -> std::result::Result<(), (usize, f64)> {
        for i in 0..self.n {
            let fi = self.first[i];
            let pi = self.ptr[i];
            for j in fi..i {
                let fj = self.first[j];
                let pj = self.ptr[j];
                let k0 = fi.max(fj);
                let len = j - k0;
                let (head, tail) = self.val.split_at_mut(pi);
                let rj = &head[pj + (k0 - fj)..pj + (k0 - fj) + len];
                let ljj = head[self.ptr[j + 1] - 1];
                let ri = &mut tail[..];
                let s = dot(&ri[(k0 - fi)..(k0 - fi) + len], rj);
                let e = &mut ri[j - fi];
                *e = (*e - s) / ljj;
            }
            let row = &mut self.val[pi..self.ptr[i + 1]];
            let (off, d) = row.split_at_mut(i - fi);
            let s = dot(off, off);
            let piv = d[0] - s;
            if piv <= 0.0 || !piv.is_finite() {
                return Err((i, piv));
            }
            d[0] = piv.sqrt();
        }
        self.find_skips();
        Ok(())
    }

    /// Solves (L Lᵀ) x = b in place (`b` holds x on return). Requires `factorize`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        // forward: L y = b
        for i in 0..self.n {
            let fi = self.first[i];
            let (lo, hi) = self.skip[i];
            let row = &self.val[self.ptr[i]..self.ptr[i + 1]];
            let (off, d) = row.split_at(i - fi);
            let s = dot(&off[..lo - fi], &b[fi..lo]) + dot(&off[hi - fi..], &b[hi..i]);
            b[i] = (b[i] - s) / d[0];
        }
        // backward: Lᵀ x = y
        for i in (0..self.n).rev() {
            let fi = self.first[i];
            let (lo, hi) = self.skip[i];
            let row = &self.val[self.ptr[i]..self.ptr[i + 1]];
            let (off, d) = row.split_at(i - fi);
            let xi = b[i] / d[0];
            b[i] = xi;
            for (bk, &l) in b[fi..lo].iter_mut().zip(&off[..lo - fi]) {
                *bk -= l * xi;
            }
            for (bk, &l) in b[hi..i].iter_mut().zip(&off[hi - fi..]) {
                *bk -= l * xi;
            }
        }
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // four accumulators: lets the compiler vectorise
    let n = a.len().min(b.len());
    let (mut s0, mut s1, mut s2, mut s3) = (0.0, 0.0, 0.0, 0.0);
    let chunks = n / 4;
    for c in 0..chunks {
        let k = 4 * c;
        s0 += a[k] * b[k];
        s1 += a[k + 1] * b[k + 1];
        s2 += a[k + 2] * b[k + 2];
        s3 += a[k + 3] * b[k + 3];
    }
    let mut s = (s0 + s1) + (s2 + s3);
    for k in 4 * chunks..n {
        s += a[k] * b[k];
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cyclic pentadiagonal SPD matrix: checks the wrap-around envelope and the solve
    /// against a direct matrix-vector product.
    #[test]
    fn cyclic_matrix_solves_to_roundoff() {
        let n = 30;
        let mut first: Vec<usize> = (0..n).map(|i: usize| i.saturating_sub(2)).collect();
        first[n - 1] = 0;
        first[n - 2] = 0;
        let mut a = Envelope::new(first);
        for i in 0..n {
            a.add(i, i, 6.0 + (i as f64) * 0.01);
            a.add(i, (i + 1) % n, -1.5);
            a.add(i, (i + 2) % n, 0.3);
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.1).collect();
        let mut b = vec![0.0; n];
        a.mul_vec(&x, &mut b);
        let mut f = a.clone();
        f.factorize().expect("SPD");
        f.solve_in_place(&mut b);
        let err = x
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "err = {err}");
    }

    #[test]
    fn indefinite_matrix_is_reported() {
        let mut a = Envelope::new(vec![0, 0]);
        a.add(0, 0, 1.0);
        a.add(1, 1, 1.0);
        a.add(0, 1, 2.0);
        assert!(matches!(a.factorize(), Err((1, _))));
    }
}
