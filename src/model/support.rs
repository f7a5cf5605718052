//! Film forces at the two damper locations (gear 1 and the intermediate shaft), behind a small trait so
//! that "no damper", a linear viscous damper and the FEM squeeze-film damper plug into the model alike.

/// Journal kinematics at a damper, SI: position (m) and velocity (m/s) in the fixed frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Journal {
    /// x position (m).
    pub x_m: f64,
    /// y position (m).
    pub y_m: f64,
    /// x velocity (m/s).
    pub vx_m_s: f64,
    /// y velocity (m/s).
    pub vy_m_s: f64,
}

/// Why a support force could not be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SupportError {
    /// The squeeze film failed (eccentricity limit, non-finite input, solver failure).
    #[error(transparent)]
    Film(#[from] crate::sfd::SfdError),
}

impl SupportError {
    /// The evaluation-failure kind a driver reports for this error.
    pub fn kind(&self) -> crate::integrate::EvalKind {
        use crate::integrate::EvalKind;
        use crate::sfd::SfdError as E;
        match self {
            Self::Film(E::EccentricityLimit { .. }) => EvalKind::DomainLimit,
            Self::Film(E::NonFiniteInput { .. }) => EvalKind::NonFinite,
            Self::Film(E::LcpNoConvergence { .. } | E::NotPositiveDefinite { .. }) => EvalKind::Solver,
            Self::Film(E::InvalidParameter { .. } | E::MeshTooLarge { .. }) => EvalKind::Other,
        }
    }
}

/// Film force on the journal (N) and, when asked, its derivatives `jac[i][j] = ∂F_i/∂(x, y, ẋ, ẏ)_j`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SupportForceValue {
    /// (Fx, Fy) in N.
    pub force_n: [f64; 2],
    /// ∂F/∂(x, y, ẋ, ẏ), in N/m and N s/m.
    pub jac: [[f64; 4]; 2],
}

/// The force a damper film applies to its journal (seed Eqs. (3)–(4), (6)–(7): the terms F_x, F_y).
pub trait SupportForce: std::fmt::Debug + Send {
    /// Short description for summaries ("linear viscous 3000 N s/m", "sfd gumbel fast", …).
    fn describe(&self) -> String;
    /// Film force (and its derivatives if `with_jacobian`). The error names the offending quantity.
    fn evaluate(&mut self, j: &Journal, with_jacobian: bool) -> Result<SupportForceValue, SupportError>;
    /// A boxed copy (each parallel case owns its dampers).
    fn box_clone(&self) -> Box<dyn SupportForce>;
}

impl Clone for Box<dyn SupportForce> {
    fn clone(&self) -> Self {
        self.box_clone()
    }
}

/// A linear viscous damper F = −c v (for comparison with the film; constant c in N s/m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearDamper {
    /// Damping coefficient (N s/m).
    pub damping_n_s_m: f64,
}

impl SupportForce for LinearDamper {
    fn describe(&self) -> String {
        format!("linear viscous {} N s/m", self.damping_n_s_m)
    }

    fn evaluate(&mut self, j: &Journal, _with_jacobian: bool) -> Result<SupportForceValue, SupportError> {
        let c = self.damping_n_s_m;
        Ok(SupportForceValue {
            force_n: [-c * j.vx_m_s, -c * j.vy_m_s],
            jac: [[0.0, 0.0, -c, 0.0], [0.0, 0.0, 0.0, -c]],
        })
    }

    fn box_clone(&self) -> Box<dyn SupportForce> {
        Box::new(*self)
    }
}

/// The finite-element squeeze-film damper (docs/sfd.md) as a support force.
impl SupportForce for crate::sfd::SfdForceModel {
    fn describe(&self) -> String {
        let p = self.params();
        let cav = match p.cavitation {
            crate::sfd::Cavitation::FullFilm => "full_film",
            crate::sfd::Cavitation::Gumbel => "gumbel",
            crate::sfd::Cavitation::Reynolds => "reynolds",
        };
        let mode = match self.effective_mode() {
            crate::sfd::EvaluatorMode::Fast => "fast",
            crate::sfd::EvaluatorMode::Exact => "exact",
        };
        format!("sfd {cav} {mode} {}x{}", p.n_theta, p.n_z)
    }

    fn evaluate(&mut self, j: &Journal, with_jacobian: bool) -> Result<SupportForceValue, SupportError> {
        if with_jacobian {
            let (force_n, jac) = self.force_and_jacobian(j.x_m, j.y_m, j.vx_m_s, j.vy_m_s)?;
            Ok(SupportForceValue { force_n, jac })
        } else {
            let force_n = self.force(j.x_m, j.y_m, j.vx_m_s, j.vy_m_s)?;
            Ok(SupportForceValue { force_n, jac: [[0.0; 4]; 2] })
        }
    }

    fn box_clone(&self) -> Box<dyn SupportForce> {
        Box::new(self.clone())
    }
}
