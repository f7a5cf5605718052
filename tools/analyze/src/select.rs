//! Case selectors: `--case ID`, or `--rpm N` with `--damper D` and `--direction R` (each optional when the
//! file leaves no doubt).

use std::path::Path;

use crate::cases::CaseData;
use crate::recording::AnalyzeError;

/// Relative tolerance of a speed match (speeds are written as given, so exact in practice).
pub const SPEED_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Which case a command works on.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selector {
    /// A case id.
    pub case: Option<u32>,
    /// A speed in rpm.
    pub rpm: Option<f64>,
    /// A damper variant (`sfd`, `none`, `linear`).
    pub damper: Option<String>,
    /// A sweep direction (`forward`, `backward`, `none`).
    pub direction: Option<String>,
}

impl Selector {
    /// Whether the selector says nothing (then a file with one case selects it).
    pub fn is_empty(&self) -> bool {
        self.case.is_none() && self.rpm.is_none() && self.damper.is_none() && self.direction.is_none()
    }

    /// Whether `c` matches.
    pub fn matches(&self, c: &CaseData) -> bool {
        let Some(info) = c.info.as_ref() else { return false };
        self.case.is_none_or(|id| id == info.case_id)
            && self
                .rpm
                .is_none_or(|r| (r - info.speed_rpm).abs() <= SPEED_RELATIVE_TOLERANCE * r.abs().max(1.0))
            && self.damper.as_deref().is_none_or(|d| d == c.damper())
            && self.direction.as_deref().is_none_or(|d| d == c.direction())
    }

    /// The selector in words, for messages.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(id) = self.case {
            parts.push(format!("case {id}"));
        }
        if let Some(r) = self.rpm {
            parts.push(format!("{r} rpm"));
        }
        if let Some(d) = &self.damper {
            parts.push(format!("damper {d}"));
        }
        if let Some(d) = &self.direction {
            parts.push(format!("direction {d}"));
        }
        if parts.is_empty() { "the only case".into() } else { parts.join(", ") }
    }

    /// The one case of `cases` the selector picks, or an error naming the file, the selector and what the
    /// file holds.
    pub fn resolve<'a>(&self, path: &Path, cases: &'a [CaseData]) -> Result<&'a CaseData, AnalyzeError> {
        let hits: Vec<&CaseData> = cases.iter().filter(|c| self.matches(c)).collect();
        let err = |problem: String| AnalyzeError::Selection { path: path.to_path_buf(), problem };
        match hits.as_slice() {
            [one] => Ok(one),
            [] => {
                if cases.is_empty() {
                    return Err(err("the recording holds no case".into()));
                }
                let what = if let Some(id) = self.case.filter(|_| self.rpm.is_none()) {
                    let ids: Vec<String> = cases.iter().map(|c| c.id().to_string()).collect();
                    format!("no case {id} (case ids: {})", abbreviate(&ids))
                } else if let Some(r) = self.rpm {
                    let mut speeds: Vec<f64> = cases.iter().map(CaseData::speed_rpm).collect();
                    speeds.sort_by(f64::total_cmp);
                    speeds.dedup();
                    let s: Vec<String> = speeds.iter().map(|v| format!("{v}")).collect();
                    let base =
                        format!("no case matches {} (speeds in rpm: {})", self.describe(), abbreviate(&s));
                    if cases
                        .iter()
                        .any(|c| (c.speed_rpm() - r).abs() <= SPEED_RELATIVE_TOLERANCE * r.abs().max(1.0))
                    {
                        format!(
                            "{base}; at {r} rpm: {}",
                            variants(cases.iter().filter(|c| c.speed_rpm() == r))
                        )
                    } else {
                        format!("no case at {r} rpm (speeds in rpm: {})", abbreviate(&s))
                    }
                } else {
                    format!("no case matches {} (cases: {})", self.describe(), variants(cases.iter()))
                };
                Err(err(what))
            }
            many => Err(err(format!(
                "{} matches {} cases ({}); add --case, --damper or --direction",
                self.describe(),
                many.len(),
                variants(many.iter().copied())
            ))),
        }
    }
}

fn variants<'a>(cases: impl Iterator<Item = &'a CaseData>) -> String {
    let v: Vec<String> = cases
        .map(|c| {
            format!("case {} {} rpm damper {} direction {}", c.id(), c.speed_rpm(), c.damper(), c.direction())
        })
        .collect();
    abbreviate(&v)
}

fn abbreviate(items: &[String]) -> String {
    if items.len() <= 12 {
        items.join(", ")
    } else {
        format!(
            "{}, … {} more …, {}",
            items[..6].join(", "),
            items.len() - 8,
            items[items.len() - 2..].join(", ")
        )
    }
}
