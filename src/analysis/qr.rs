//! Householder QR of a tall `n × k` matrix (`k ≤ n`) with a positive diagonal of `R`.
//!
//! Golub & Van Loan, *Matrix Computations* (4th ed.), Alg. 5.2.1 (Householder QR) and §5.1.6 (backward
//! accumulation of the thin Q), as in LAPACK `dgeqr2`/`dorg2r`. Householder is used instead of the seed's
//! Gram–Schmidt (seed §3.1, Eq. (33)) because it stays orthogonal to machine precision when the frame is
//! strongly ill-conditioned (exponents spread over many decades per interval). The signs are fixed so that
//! `R_ii > 0`, which makes the factorisation unique and keeps the tangent frame continuous.
//!
//! All buffers are allocated once in [`HouseholderQr::new`]; the factorisation does not allocate.

use super::AnalysisError;

/// Workspace for the QR factorisation of `n × k` column-major matrices.
#[derive(Debug, Clone)]
pub struct HouseholderQr {
    n: usize,
    k: usize,
    work: Vec<f64>,
    tau: Vec<f64>,
}

impl HouseholderQr {
    /// A workspace for `n × k` matrices, `1 ≤ k ≤ n`.
    pub fn new(n: usize, k: usize) -> Result<Self, AnalysisError> {
        if k == 0 || k > n {
            return Err(AnalysisError::InvalidSetting {
                field: "QR columns k",
                value: k as f64,
                allowed: "1 ≤ k ≤ n",
            });
        }
        Ok(Self { n, k, work: vec![0.0; n * k], tau: vec![0.0; k] })
    }

    /// Rows `n`.
    pub fn rows(&self) -> usize {
        self.n
    }

    /// Columns `k`.
    pub fn cols(&self) -> usize {
        self.k
    }

    /// Factor `a = q r` (`a`, `q`: `n × k`, `r`: `k × k`, all column-major) with `r_ii > 0`.
    /// Fails with [`AnalysisError::DegenerateFrame`] (with `t = NaN`) when a diagonal entry is zero or not
    /// finite (rank-deficient or non-finite input).
    pub fn decompose(&mut self, a: &[f64], q: &mut [f64], r: &mut [f64]) -> Result<(), AnalysisError> {
        let (n, k) = (self.n, self.k);
        for (what, len, expected) in
            [("QR input", a.len(), n * k), ("QR q", q.len(), n * k), ("QR r", r.len(), k * k)]
        {
            if len != expected {
                return Err(AnalysisError::DimensionMismatch { what, expected, found: len });
            }
        }
        self.work.copy_from_slice(a);
        let w = &mut self.work;
        // Householder reflections H_j = I − τ_j v_j v_jᵀ, v_j = (1, w[j+1..n, j]) (Golub–Van Loan Alg. 5.1.1).
        for j in 0..k {
            let alpha = w[j + j * n];
            let xnorm = w[j * n + j + 1..(j + 1) * n].iter().map(|v| v * v).sum::<f64>().sqrt();
            if xnorm == 0.0 {
                self.tau[j] = 0.0;
                continue;
            }
            let beta = -alpha.hypot(xnorm).copysign(alpha);
            self.tau[j] = (beta - alpha) / beta;
            let scale = 1.0 / (alpha - beta);
            for v in &mut w[j * n + j + 1..(j + 1) * n] {
                *v *= scale;
            }
            w[j + j * n] = beta;
            let tau = self.tau[j];
            for c in j + 1..k {
                let mut s = w[j + c * n];
                for i in j + 1..n {
                    s += w[i + j * n] * w[i + c * n];
                }
                s *= tau;
                w[j + c * n] -= s;
                for i in j + 1..n {
                    w[i + c * n] -= s * w[i + j * n];
                }
            }
        }
        // R: the upper triangle.
        for c in 0..k {
            for i in 0..k {
                r[i + c * k] = if i <= c { w[i + c * n] } else { 0.0 };
            }
        }
        // Thin Q = H_0 ⋯ H_{k−1} I[:, 0..k], accumulated backwards (dorg2r).
        q.fill(0.0);
        for j in 0..k {
            q[j + j * n] = 1.0;
        }
        for j in (0..k).rev() {
            let tau = self.tau[j];
            if tau == 0.0 {
                continue;
            }
            for c in j..k {
                let mut s = q[j + c * n];
                for i in j + 1..n {
                    s += w[i + j * n] * q[i + c * n];
                }
                s *= tau;
                q[j + c * n] -= s;
                for i in j + 1..n {
                    q[i + c * n] -= s * w[i + j * n];
                }
            }
        }
        // Sign fix R_jj > 0: negate row j of R and column j of Q.
        for j in 0..k {
            let d = r[j + j * k];
            if d == 0.0 || !d.is_finite() {
                return Err(AnalysisError::DegenerateFrame { t: f64::NAN, column: j, value: d });
            }
            if d < 0.0 {
                for c in j..k {
                    r[j + c * k] = -r[j + c * k];
                }
                for v in &mut q[j * n..(j + 1) * n] {
                    *v = -*v;
                }
            }
        }
        Ok(())
    }

    /// Replace the `n × k` frame (column-major) by its orthonormal factor `Q` and write `R_ii > 0` into `r_diag`.
    /// `r` is a `k × k` scratch buffer supplied by the caller (so that this call does not allocate).
    pub fn orthonormalize(
        &mut self,
        frame: &mut [f64],
        r: &mut [f64],
        q: &mut [f64],
        r_diag: &mut [f64],
    ) -> Result<(), AnalysisError> {
        if r_diag.len() != self.k {
            return Err(AnalysisError::DimensionMismatch {
                what: "R diagonal",
                expected: self.k,
                found: r_diag.len(),
            });
        }
        self.decompose(frame, q, r)?;
        frame.copy_from_slice(q);
        for j in 0..self.k {
            r_diag[j] = r[j + j * self.k];
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn reconstructs_and_is_orthonormal() {
        let (n, k) = (7, 5);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a: Vec<f64> = (0..n * k).map(|_| rnd()).collect();
        let mut qr = HouseholderQr::new(n, k).unwrap();
        let (mut q, mut r) = (vec![0.0; n * k], vec![0.0; k * k]);
        qr.decompose(&a, &mut q, &mut r).unwrap();
        for i in 0..n {
            for c in 0..k {
                let s: f64 = (0..k).map(|m| q[i + m * n] * r[m + c * k]).sum();
                assert!((s - a[i + c * n]).abs() < 1e-14, "QR ≠ A at ({i},{c})");
            }
        }
        for c1 in 0..k {
            assert!(r[c1 + c1 * k] > 0.0);
            for c2 in 0..k {
                let s: f64 = (0..n).map(|i| q[i + c1 * n] * q[i + c2 * n]).sum();
                let e = if c1 == c2 { 1.0 } else { 0.0 };
                assert!((s - e).abs() < 1e-14, "QᵀQ ≠ I at ({c1},{c2})");
            }
        }
    }
}
