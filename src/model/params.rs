//! Physical (SI) parameters of the two-stage transmission and their dimensionless coefficients.
//!
//! Symbols follow the seed (Shi et al., Acta Mech. 235 (2024) 6011, §2.2, Eqs. (3)–(21)).
//! The default set is the documented proposal of docs/parameters.md (the seed's Tables 1–2 are missing).

/// Which sign convention the intermediate-shaft torque equation (seed Eq. (8)) uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Equations {
    /// Physical signs: `I23 θ2'' = +Fm1 Rb2 − Fm2 Rb3` (docs/model.md, correction 1).
    Corrected,
    /// The seed's printed Eq. (8), `I23 θ2'' = −Fm1 Rb2 + Fm2 Rb3`, kept for reproduction. Only this sign is
    /// reverted; the other errata stay corrected (docs/outputs.md).
    AsPrinted,
}

/// A harmonic series `Σ_j a_j sin(j ω t + φ_j)`, j = 1, 2, … (seed Eqs. (14)–(15), extended to harmonics).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Harmonics {
    /// Amplitudes a_j.
    pub amplitudes: Vec<f64>,
    /// Phases φ_j in rad.
    pub phases_rad: Vec<f64>,
}

impl Harmonics {
    /// One harmonic of amplitude `a` and phase 0 (the seed's choice).
    pub fn first(a: f64) -> Self {
        Self { amplitudes: vec![a], phases_rad: vec![0.0] }
    }
}

/// The transmission in SI units. Index 0/1 of the two-element arrays is stage 1/2.
#[derive(Debug, Clone, PartialEq)]
pub struct GearParams {
    /// Teeth z1, z2, z3, z4.
    pub teeth: [u32; 4],
    /// Module of each stage (m).
    pub module_m: [f64; 2],
    /// Pressure angle α of each stage (rad).
    pub pressure_angle_rad: [f64; 2],
    /// Masses m1, m2, m3, m4 (kg).
    pub mass_kg: [f64; 4],
    /// Moments of inertia I1, I2, I3, I4 (kg m²).
    pub inertia_kg_m2: [f64; 4],
    /// Mean mesh stiffness k_o of each stage (N/m).
    pub mean_stiffness_n_m: [f64; 2],
    /// TVMS harmonics of each stage, amplitudes in N/m (seed Eq. (14)).
    pub stiffness_harmonics: [Harmonics; 2],
    /// STE harmonics of each stage, amplitudes in m (seed Eq. (15)).
    pub ste_harmonics: [Harmonics; 2],
    /// Half backlash b of each stage (m).
    pub half_backlash_m: [f64; 2],
    /// Mesh damping c_m of each stage (N s/m).
    pub mesh_damping_n_s_m: [f64; 2],
    /// Keep mesh damping active while the teeth are separated (seed Eq. (12), the default).
    pub damping_in_backlash: bool,
    /// Squirrel-cage stiffness k_e at gear 1 and at the intermediate shaft (N/m).
    pub cage_stiffness_n_m: [f64; 2],
    /// Squirrel-cage damping c_e (N s/m).
    pub cage_damping_n_s_m: [f64; 2],
    /// Gear-4 bearing stiffness k_b4 (N/m).
    pub gear4_stiffness_n_m: f64,
    /// Gear-4 bearing damping c_b4 (N s/m).
    pub gear4_damping_n_s_m: f64,
    /// Input torque T1 (N m).
    pub input_torque_n_m: f64,
    /// Output torque T2 (N m).
    pub output_torque_n_m: f64,
    /// Sign convention of seed Eq. (8).
    pub equations: Equations,
}

impl Default for GearParams {
    /// The default set of docs/parameters.md.
    fn default() -> Self {
        Self {
            teeth: [25, 50, 25, 50],
            module_m: [3.0e-3, 3.0e-3],
            pressure_angle_rad: [20f64.to_radians(), 20f64.to_radians()],
            mass_kg: [1.2, 2.2, 1.0, 2.8],
            inertia_kg_m2: [6.0e-4, 6.5e-3, 6.5e-4, 8.5e-3],
            mean_stiffness_n_m: [4.0e8, 5.0e8],
            stiffness_harmonics: [Harmonics::first(0.8e8), Harmonics::first(1.0e8)],
            ste_harmonics: [Harmonics::first(1.0e-5), Harmonics::first(1.0e-5)],
            half_backlash_m: [5.0e-5, 6.0e-5],
            mesh_damping_n_s_m: [1.20e3, 2.57e3],
            damping_in_backlash: true,
            cage_stiffness_n_m: [5.0e7, 5.0e7],
            cage_damping_n_s_m: [500.0, 500.0],
            gear4_stiffness_n_m: 5.0e8,
            gear4_damping_n_s_m: 2.0e3,
            input_torque_n_m: 100.0,
            output_torque_n_m: 400.0,
            equations: Equations::Corrected,
        }
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}

impl GearParams {
    /// Base radii Rb1…Rb4 = m z cos α / 2 (m).
    pub fn base_radii_m(&self) -> [f64; 4] {
        let z = self.teeth.map(f64::from);
        let r = |i: usize, s: usize| self.module_m[s] * z[i] * self.pressure_angle_rad[s].cos() / 2.0;
        [r(0, 0), r(1, 0), r(2, 1), r(3, 1)]
    }

    /// m23 = m2 + m3 (kg), the intermediate shaft's mass (seed Eqs. (6)–(7)).
    pub fn m23(&self) -> f64 {
        self.mass_kg[1] + self.mass_kg[2]
    }

    /// I23 = I2 + I3 (kg m²).
    pub fn i23(&self) -> f64 {
        self.inertia_kg_m2[1] + self.inertia_kg_m2[2]
    }

    /// The output torque that balances T1: T2 = T1 (Rb2/Rb1)(Rb4/Rb3) (docs/model.md, static equilibrium).
    pub fn balanced_output_torque_n_m(&self) -> f64 {
        let rb = self.base_radii_m();
        self.input_torque_n_m * (rb[1] / rb[0]) * (rb[3] / rb[2])
    }

    /// Static mesh forces Fm1 = T1/Rb1, Fm2 = Fm1 Rb2/Rb3 (N).
    pub fn static_mesh_forces_n(&self) -> [f64; 2] {
        let rb = self.base_radii_m();
        let f1 = self.input_torque_n_m / rb[0];
        [f1, f1 * rb[1] / rb[2]]
    }

    /// Static lateral loads (Fx, Fy) on gear 1 and on the intermediate shaft from the mean mesh forces
    /// (seed Eqs. (3)–(4), (6)–(7)); the damper journals carry these through the squirrel cages.
    pub fn static_support_loads_n(&self) -> [[f64; 2]; 2] {
        let [f1, f2] = self.static_mesh_forces_n();
        let [a1, a2] = self.pressure_angle_rad;
        [[-f1 * a1.sin(), -f1 * a1.cos()], [f1 * a1.sin() - f2 * a2.sin(), f1 * a1.cos() - f2 * a2.cos()]]
    }

    /// M12 = m1 m2/(m1 + m2) (kg), seed §2.2.
    pub fn m12(&self) -> f64 {
        self.mass_kg[0] * self.mass_kg[1] / (self.mass_kg[0] + self.mass_kg[1])
    }

    /// ωn = sqrt(k_o1/M12) (rad/s), with the mean stiffness (docs/model.md).
    pub fn omega_n_rad_s(&self) -> f64 {
        (self.mean_stiffness_n_m[0] / self.m12()).sqrt()
    }

    /// Mesh frequencies (rad/s) of both stages at input speed `speed_rpm`: ωm1 = z1 Ω1, ωm2 = ωm1 z3/z2.
    pub fn mesh_frequencies_rad_s(&self, speed_rpm: f64) -> [f64; 2] {
        let w1 = f64::from(self.teeth[0]) * speed_rpm * std::f64::consts::PI / 30.0;
        [w1, w1 * f64::from(self.teeth[2]) / f64::from(self.teeth[1])]
    }

    /// Number of stage-1 mesh periods in one system period: z2 / gcd(z2, z3) (docs/model.md, correction 5).
    pub fn mesh_periods_per_system_period(&self) -> u32 {
        self.teeth[1] / gcd(self.teeth[1], self.teeth[2])
    }

    /// System period T = (z2/gcd(z2, z3)) Tm1 (s).
    pub fn system_period_s(&self, speed_rpm: f64) -> f64 {
        let tm1 = 2.0 * std::f64::consts::PI / self.mesh_frequencies_rad_s(speed_rpm)[0];
        f64::from(self.mesh_periods_per_system_period()) * tm1
    }
}
