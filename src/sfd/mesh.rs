//! Structured P1 triangulation of the unwrapped film `θ ∈ [0, 2π)` (periodic) × `z ∈ [−L/2, L/2]`.
//!
//! Each of the `n_theta × n_z` rectangular cells (width `dx = R Δθ`, height `dz = L / n_z`) is split along
//! its rising diagonal into two right triangles, so every angle is ≤ 90° and the P1 stiffness matrix of
//! `∇·(w ∇p)` with `w > 0` is a Stieltjes matrix (Zienkiewicz, Taylor & Zhu, *The Finite Element Method:
//! Its Basis and Fundamentals*, 7th ed., §3–4 for linear triangles; Ciarlet & Raviart 1973 for the
//! acute-angle discrete maximum principle).
//!
//! Node ordering is band-aware: z runs fastest and the θ columns are interleaved
//! `0, N−1, 1, N−2, …`, so the periodic wrap `N−1 ↔ 0` stays inside a half-bandwidth of `2(n_z+1)+1`.
//!
//! All element integrals reduce to one-dimensional integrals in `θ` (the film thickness depends on
//! `θ` only), evaluated with 4-point Gauss–Legendre per column (exact for polynomials of degree 7 in the
//! local coordinate; Abramowitz & Stegun Table 25.4).

/// 4-point Gauss–Legendre nodes on `[0, 1]` (Abramowitz & Stegun 25.4.30 mapped from `[−1, 1]`).
pub(crate) const GAUSS_S: [f64; 4] = [
    0.5 * (1.0 - 0.861_136_311_594_052_6),
    0.5 * (1.0 - 0.339_981_043_584_856_3),
    0.5 * (1.0 + 0.339_981_043_584_856_3),
    0.5 * (1.0 + 0.861_136_311_594_052_6),
];
/// Matching weights on `[0, 1]`.
pub(crate) const GAUSS_W: [f64; 4] = [
    0.5 * 0.347_854_845_137_453_8,
    0.5 * 0.652_145_154_862_546_1,
    0.5 * 0.652_145_154_862_546_1,
    0.5 * 0.347_854_845_137_453_8,
];

/// Structured periodic mesh with node tables and precomputed one-dimensional quadrature data.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Cells in θ (= node columns, periodic).
    pub n_theta: usize,
    /// Cells in z (node rows = `n_z + 1`).
    pub n_z: usize,
    /// Journal radius (m).
    pub radius_m: f64,
    /// Land length (m).
    pub length_m: f64,
    /// Angular step Δθ (rad).
    pub dtheta_rad: f64,
    /// Circumferential step `dx = R Δθ` (m).
    pub dx_m: f64,
    /// Axial step (m).
    pub dz_m: f64,
    /// `pos[i]` = band position of θ column `i`.
    pub(crate) pos: Vec<usize>,
    /// Consistent force/load weights `∫ φ_n cos θ dA`, `∫ φ_n sin θ dA` per degree of freedom (m²).
    pub(crate) wc: Vec<f64>,
    pub(crate) ws: Vec<f64>,
    /// Lumped nodal areas `∫ φ_n dA` (m²).
    pub(crate) area: Vec<f64>,
    /// `cos θ`, `sin θ` at the 4 Gauss points of each column: index `4 i + q`.
    pub(crate) cq: Vec<f64>,
    pub(crate) sq: Vec<f64>,
}

/// Per-Gauss-point polynomial weights of the consistent load of one cell (see [`Mesh::new`]):
/// left-bottom, left-top, right-bottom, right-top node.
fn load_polys(s: f64) -> [f64; 4] {
    let t = 1.0 - s;
    [t * s + 0.5 * t * t, 0.5 * t * t, 0.5 * s * s, 0.5 * s * s + s * t]
}

impl Mesh {
    /// Build the mesh. `n_theta ≥ 4`, `n_z ≥ 2` are checked by `SfdParams::validate`.
    pub fn new(n_theta: usize, n_z: usize, radius_m: f64, length_m: f64) -> Self {
        let dtheta = 2.0 * std::f64::consts::PI / n_theta as f64;
        let dx = radius_m * dtheta;
        let dz = length_m / n_z as f64;
        let mut pos = vec![0usize; n_theta];
        let (mut lo, mut hi, mut m) = (0usize, n_theta - 1, 0usize);
        while lo <= hi {
            pos[lo] = m;
            m += 1;
            if hi != lo {
                pos[hi] = m;
                m += 1;
            }
            lo += 1;
            if hi == 0 {
                break;
            }
            hi -= 1;
        }
        let mut cq = vec![0.0; 4 * n_theta];
        let mut sq = vec![0.0; 4 * n_theta];
        for i in 0..n_theta {
            for q in 0..4 {
                let th = (i as f64 + GAUSS_S[q]) * dtheta;
                cq[4 * i + q] = th.cos();
                sq[4 * i + q] = th.sin();
            }
        }
        let mut mesh = Self {
            n_theta,
            n_z,
            radius_m,
            length_m,
            dtheta_rad: dtheta,
            dx_m: dx,
            dz_m: dz,
            pos,
            wc: Vec::new(),
            ws: Vec::new(),
            area: Vec::new(),
            cq,
            sq,
        };
        let n = mesh.n_nodes();
        let mut wc = vec![0.0; n];
        let mut ws = vec![0.0; n];
        let mut area = vec![0.0; n];
        // Consistent load ∫ f φ_n dA of one cell for f = f(θ): left nodes get ∫ f [(1−σ)σ + (1−σ)²/2]
        // (bottom) and ∫ f (1−σ)²/2 (top); right nodes ∫ f σ²/2 (bottom) and ∫ f [σ²/2 + σ(1−σ)] (top),
        // times dx dz (exact barycentric integrals over the two right triangles).
        for i in 0..n_theta {
            let mut lc = [0.0; 4];
            let mut ls = [0.0; 4];
            let mut la = [0.0; 4];
            for q in 0..4 {
                let w = GAUSS_W[q] * dx * dz;
                let pw = load_polys(GAUSS_S[q]);
                for r in 0..4 {
                    lc[r] += w * pw[r] * mesh.cq[4 * i + q];
                    ls[r] += w * pw[r] * mesh.sq[4 * i + q];
                    la[r] += w * pw[r];
                }
            }
            let ip = (i + 1) % n_theta;
            for k in 0..n_z {
                let nodes = [mesh.dof(i, k), mesh.dof(i, k + 1), mesh.dof(ip, k), mesh.dof(ip, k + 1)];
                for r in 0..4 {
                    wc[nodes[r]] += lc[r];
                    ws[nodes[r]] += ls[r];
                    area[nodes[r]] += la[r];
                }
            }
        }
        mesh.wc = wc;
        mesh.ws = ws;
        mesh.area = area;
        mesh
    }

    /// Number of nodes `n_theta (n_z + 1)`.
    pub fn n_nodes(&self) -> usize {
        self.n_theta * (self.n_z + 1)
    }

    /// Number of P1 triangles `2 n_theta n_z`.
    pub fn n_elements(&self) -> usize {
        2 * self.n_theta * self.n_z
    }

    /// Half-bandwidth of the stiffness matrix in the interleaved ordering.
    pub fn half_bandwidth(&self) -> usize {
        2 * (self.n_z + 1) + 1
    }

    /// Degree of freedom of node (θ column `i`, z row `k`).
    #[inline]
    pub fn dof(&self, i: usize, k: usize) -> usize {
        self.pos[i] * (self.n_z + 1) + k
    }

    /// Lumped nodal area `∫ φ_n dA` of degree of freedom `n` (m²).
    pub fn lumped_area_m2(&self, n: usize) -> f64 {
        self.area[n]
    }

    /// Local angle of column `i` (rad, from the mesh origin).
    pub fn theta_rad(&self, i: usize) -> f64 {
        i as f64 * self.dtheta_rad
    }

    /// Axial coordinate of row `k` (m).
    pub fn z_m(&self, k: usize) -> f64 {
        -0.5 * self.length_m + k as f64 * self.dz_m
    }

    /// Element table: the three node degrees of freedom of every triangle (counter-clockwise).
    pub fn elements(&self) -> Vec<[usize; 3]> {
        let mut e = Vec::with_capacity(self.n_elements());
        for i in 0..self.n_theta {
            let ip = (i + 1) % self.n_theta;
            for k in 0..self.n_z {
                let a = self.dof(i, k);
                let b = self.dof(ip, k);
                let c = self.dof(ip, k + 1);
                let d = self.dof(i, k + 1);
                e.push([a, b, c]);
                e.push([a, c, d]);
            }
        }
        e
    }

    /// Degrees of freedom on the end `z = −L/2` (`upper = false`) or `z = +L/2` (`upper = true`).
    pub fn end_nodes(&self, upper: bool) -> Vec<usize> {
        let k = if upper { self.n_z } else { 0 };
        (0..self.n_theta).map(|i| self.dof(i, k)).collect()
    }
}
