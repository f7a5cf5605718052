//! Symmetric positive-definite banded Cholesky factorisation `K = L Lᵀ` in preallocated storage.
//!
//! Algorithm: band Cholesky, Golub & Van Loan, *Matrix Computations* (4th ed.), Alg. 4.3.5,
//! followed by banded forward/back substitution (Alg. 4.3.2/4.3.3). Cost `O(n b²)` for the
//! factorisation and `O(n b)` per solve; no allocation after construction.

use super::SfdError;

/// Lower band of a symmetric `n × n` matrix with half-bandwidth `bw`:
/// entry `(i, j)`, `i − bw ≤ j ≤ i`, lives at `a[i * (bw + 1) + (i − j)]`.
#[derive(Debug, Clone)]
pub struct BandMatrix {
    pub(crate) n: usize,
    pub(crate) bw: usize,
    pub(crate) a: Vec<f64>,
}

impl BandMatrix {
    /// Zero matrix of order `n` with half-bandwidth `bw`.
    pub fn zeros(n: usize, bw: usize) -> Self {
        Self { n, bw, a: vec![0.0; n * (bw + 1)] }
    }

    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Half-bandwidth.
    pub fn half_bandwidth(&self) -> usize {
        self.bw
    }

    /// Set all entries to zero.
    pub fn clear(&mut self) {
        self.a.iter_mut().for_each(|v| *v = 0.0);
    }

    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        debug_assert!(j <= i && i - j <= self.bw);
        i * (self.bw + 1) + (i - j)
    }

    /// Add `v` to the symmetric pair `(i, j)`, `(j, i)`.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        let k = self.idx(r, c);
        self.a[k] += v;
    }

    /// Entry `(i, j)` (zero outside the band).
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        if r - c > self.bw { 0.0 } else { self.a[self.idx(r, c)] }
    }

    /// `y = K x` using the symmetric band.
    pub fn matvec(&self, x: &[f64], y: &mut [f64]) {
        let bw = self.bw;
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.n {
            let row = &self.a[i * (bw + 1)..(i + 1) * (bw + 1)];
            y[i] += row[0] * x[i];
            let jmin = i.saturating_sub(bw);
            for j in jmin..i {
                let v = row[i - j];
                y[i] += v * x[j];
                y[j] += v * x[i];
            }
        }
    }

    /// Replace row and column `d` by the identity row/column (Dirichlet node), keeping symmetry.
    /// The caller must already have moved `K[:, d] g_d` to the right-hand side.
    pub fn make_identity_row(&mut self, d: usize) {
        let bw = self.bw;
        let jmin = d.saturating_sub(bw);
        for j in jmin..d {
            let k = self.idx(d, j);
            self.a[k] = 0.0;
        }
        let imax = (d + bw).min(self.n - 1);
        for i in d + 1..=imax {
            let k = self.idx(i, d);
            self.a[k] = 0.0;
        }
        let k = self.idx(d, d);
        self.a[k] = 1.0;
    }

    /// Copy the values of `other` (same shape) into `self`.
    pub fn copy_from(&mut self, other: &BandMatrix) {
        self.a.copy_from_slice(&other.a);
    }

    /// In-place band Cholesky `K = L Lᵀ` (Golub & Van Loan Alg. 4.3.5). On success the band holds `L`.
    pub fn factor_in_place(&mut self) -> Result<(), SfdError> {
        let n = self.n;
        let bw = self.bw;
        let w = bw + 1;
        for j in 0..n {
            // diagonal
            let kmin = j.saturating_sub(bw);
            let mut d = self.a[j * w];
            for k in kmin..j {
                let l = self.a[j * w + (j - k)];
                d -= l * l;
            }
            if d.is_nan() || d <= 0.0 || !d.is_finite() {
                return Err(SfdError::NotPositiveDefinite { row: j, pivot: d });
            }
            let ljj = d.sqrt();
            self.a[j * w] = ljj;
            let inv = 1.0 / ljj;
            let imax = (j + bw).min(n - 1);
            for i in j + 1..=imax {
                // L_ij = (K_ij - Σ_k L_ik L_jk) / L_jj, k from max(i-bw, 0) to j-1
                let kmin2 = i.saturating_sub(bw);
                let mut s = self.a[i * w + (i - j)];
                for k in kmin2..j {
                    s -= self.a[i * w + (i - k)] * self.a[j * w + (j - k)];
                }
                self.a[i * w + (i - j)] = s * inv;
            }
        }
        Ok(())
    }

    /// Solve `L Lᵀ x = b` in place (`x` holds `b` on entry), after [`Self::factor_in_place`].
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.n;
        let bw = self.bw;
        let w = bw + 1;
        for i in 0..n {
            let kmin = i.saturating_sub(bw);
            let mut s = x[i];
            for k in kmin..i {
                s -= self.a[i * w + (i - k)] * x[k];
            }
            x[i] = s / self.a[i * w];
        }
        for i in (0..n).rev() {
            let s = x[i] / self.a[i * w];
            x[i] = s;
            let kmin = i.saturating_sub(bw);
            for k in kmin..i {
                x[k] -= self.a[i * w + (i - k)] * s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Band Cholesky against a dense Gaussian elimination on a random SPD band matrix.
    #[test]
    fn band_cholesky_solves_spd_system() -> Result<(), SfdError> {
        let (n, bw) = (40, 5);
        let mut state: u64 = 12345;
        let mut rnd = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut k = BandMatrix::zeros(n, bw);
        for i in 0..n {
            for j in i.saturating_sub(bw)..i {
                k.add(i, j, rnd());
            }
            k.add(i, i, 4.0 + rnd());
        }
        let b: Vec<f64> = (0..n).map(|_| rnd()).collect();
        // dense reference
        let mut a = vec![vec![0.0; n + 1]; n];
        for i in 0..n {
            for j in 0..n {
                a[i][j] = k.get(i, j);
            }
            a[i][n] = b[i];
        }
        for c in 0..n {
            for r in c + 1..n {
                let f = a[r][c] / a[c][c];
                for j in c..=n {
                    a[r][j] -= f * a[c][j];
                }
            }
        }
        let mut xr = vec![0.0; n];
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|j| a[i][j] * xr[j]).sum();
            xr[i] = (a[i][n] - s) / a[i][i];
        }
        let mut y = vec![0.0; n];
        k.matvec(&xr, &mut y);
        let mut x = b.clone();
        k.factor_in_place()?;
        k.solve_in_place(&mut x);
        for i in 0..n {
            assert!((x[i] - xr[i]).abs() < 1e-12, "{i}: {} vs {}", x[i], xr[i]);
            assert!((y[i] - b[i]).abs() < 1e-12);
        }
        Ok(())
    }

    #[test]
    fn non_positive_pivot_is_an_error() {
        let mut k = BandMatrix::zeros(3, 1);
        k.add(0, 0, 1.0);
        k.add(1, 0, 2.0);
        k.add(1, 1, 1.0);
        k.add(2, 2, 1.0);
        assert!(matches!(k.factor_in_place(), Err(SfdError::NotPositiveDefinite { row: 1, .. })));
    }
}
