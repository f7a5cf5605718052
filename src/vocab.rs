//! The shared words: one enum per concept, from the kernel to the wire. Every layer names these types
//! (`analysis`, `record`, `config`, `results` and everything above them); this module names nothing else
//! of the crate. The serde names are the schemas' (`schemas/*.json`), so a value is written and read
//! without a conversion.
//!
//! - [`MotionClass`]: period-n, quasi-periodic, chaotic or unresolved. It has two renderings: recordings
//!   write the fourth class as `"unclassified"` (its schema name since version 1, the serde default
//!   here); the printed reports of `gearsfd run` and `gearsfd stability` and the study tables say
//!   `"unresolved"` ([`MotionClass::verdict_name`], or `#[serde(with = "vocab::verdict")]` on a field).
//!   Both words are read back.
//! - [`Direction`]: the sense of a sweep (forward = increasing speed). A case outside any sweep has no
//!   direction: `Option<Direction>`, written as `"none"` in `/case` ([`direction_or_none`]).
//! - [`DamperKind`]: the damper model at both damper locations.
//! - [`ExponentMethod`]: how a point's Lyapunov exponents were obtained (QR spectrum or Floquet
//!   multipliers of a certified orbit).
//!
//! `analysis::poincare::Direction` (the sense in which a trajectory crosses a section surface) is another
//! concept and stays there.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The class of a motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionClass {
    /// Period-n motion (the period is carried beside the class).
    Periodic,
    /// Quasi-periodic motion (a torus: the section is a closed curve).
    QuasiPeriodic,
    /// Chaotic motion.
    Chaotic,
    /// Not decidable from the evidence. Recorded as `"unclassified"`, printed as `"unresolved"`.
    #[serde(rename = "unclassified", alias = "unresolved")]
    Unresolved,
}

impl MotionClass {
    /// The name in recordings (`/summary.motion_class`, `/sweep`, `/map`): `unclassified` for
    /// [`MotionClass::Unresolved`].
    pub fn recorded_name(self) -> &'static str {
        match self {
            Self::Periodic => "periodic",
            Self::QuasiPeriodic => "quasi_periodic",
            Self::Chaotic => "chaotic",
            Self::Unresolved => "unclassified",
        }
    }

    /// The name in printed reports and the `run`/`stability` JSON: `unresolved` for
    /// [`MotionClass::Unresolved`].
    pub fn verdict_name(self) -> &'static str {
        match self {
            Self::Unresolved => "unresolved",
            other => other.recorded_name(),
        }
    }
}

/// `#[serde(with = "crate::vocab::verdict")]`: a [`MotionClass`] rendered with its printed name
/// ([`MotionClass::verdict_name`]; both names are read).
pub mod verdict {
    use super::MotionClass;
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serialise with the printed name.
    pub fn serialize<S: Serializer>(c: &MotionClass, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(c.verdict_name())
    }

    /// Read either name.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<MotionClass, D::Error> {
        MotionClass::deserialize(d)
    }
}

/// The sense of a speed sweep.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Increasing speed.
    Forward,
    /// Decreasing speed.
    Backward,
}

impl Direction {
    /// The name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Forward => "forward",
            Self::Backward => "backward",
        }
    }

    /// The short name of the printed tables (`fwd`, `bwd`).
    pub fn short(self) -> &'static str {
        match self {
            Self::Forward => "fwd",
            Self::Backward => "bwd",
        }
    }
}

/// `#[serde(with = "crate::vocab::direction_or_none")]`: an `Option<Direction>` written as its name or
/// `"none"` (`/case.sweep_direction`: a single run belongs to no sweep).
pub mod direction_or_none {
    use super::{Deserialize, Deserializer, Direction, Serializer};

    /// Serialise `None` as `"none"`.
    pub fn serialize<S: Serializer>(d: &Option<Direction>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(d.map_or("none", Direction::name))
    }

    /// Read a name or `"none"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Direction>, D::Error> {
        #[derive(Deserialize)]
        #[serde(rename_all = "snake_case")]
        enum Word {
            Forward,
            Backward,
            None,
        }
        Ok(match Word::deserialize(d)? {
            Word::Forward => Some(Direction::Forward),
            Word::Backward => Some(Direction::Backward),
            Word::None => None,
        })
    }
}

/// The damper model at the two damper locations.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum DamperKind {
    /// The finite-element squeeze-film damper of `[sfd]`.
    Sfd,
    /// No film force (the squirrel cages remain).
    None,
    /// The equivalent linear viscous damper F = −c v (`supports.linear_damping_n_s_m`).
    Linear,
}

impl DamperKind {
    /// The name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sfd => "sfd",
            Self::None => "none",
            Self::Linear => "linear",
        }
    }

    /// The support label of its cases (`/case.label`, `/sweep.label`).
    pub fn label(self) -> &'static str {
        match self {
            Self::Sfd => "with_sfd",
            Self::None => "without_sfd",
            Self::Linear => "linear_damper",
        }
    }

    /// The model of a name.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "sfd" => Some(Self::Sfd),
            "none" => Some(Self::None),
            "linear" => Some(Self::Linear),
            _ => None,
        }
    }
}

/// How a point's Lyapunov exponents were obtained (`/stability/lyapunov.method`, schema version 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExponentMethod {
    /// The QR spectrum of the tangent flow (Benettin et al. 1980), with its history, spread and
    /// accumulation; every file before version 5.
    Qr,
    /// ln|μ_i|/(nT) of the Floquet multipliers of a certified stable period-n orbit (the Lyapunov
    /// exponents of a periodic orbit, exact up to the monodromy's integration error).
    Floquet,
}

impl ExponentMethod {
    /// The name in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Qr => "qr",
            Self::Floquet => "floquet",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_class_two_renderings() {
        assert_eq!(serde_json::to_string(&MotionClass::Unresolved).ok().as_deref(), Some("\"unclassified\""));
        assert_eq!(MotionClass::Unresolved.verdict_name(), "unresolved");
        for word in ["\"unclassified\"", "\"unresolved\""] {
            assert_eq!(serde_json::from_str::<MotionClass>(word).ok(), Some(MotionClass::Unresolved));
        }
        #[derive(Serialize)]
        struct Printed {
            #[serde(with = "verdict")]
            class: MotionClass,
        }
        let p = Printed { class: MotionClass::Unresolved };
        assert_eq!(serde_json::to_string(&p).ok().as_deref(), Some(r#"{"class":"unresolved"}"#));
    }

    #[test]
    fn a_case_outside_a_sweep_is_written_none() {
        #[derive(Serialize, Deserialize, PartialEq, Debug)]
        struct Case {
            #[serde(with = "direction_or_none")]
            sweep_direction: Option<Direction>,
        }
        let text = serde_json::to_string(&Case { sweep_direction: None }).unwrap_or_default();
        assert_eq!(text, r#"{"sweep_direction":"none"}"#);
        let back: Option<Case> = serde_json::from_str(r#"{"sweep_direction":"backward"}"#).ok();
        assert_eq!(back, Some(Case { sweep_direction: Some(Direction::Backward) }));
    }
}
