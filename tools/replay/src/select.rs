//! Which cases are replayed: the selectors shared by the gearsfd tools (`--case ID`, or
//! `--rpm N` with `--damper D` and `--direction R`), and the limit on whole-file replays.

use crate::mapping::CaseView;

/// More cases than this are refused without `--all`.
pub const MAX_CASES_WITHOUT_ALL: usize = 50;

/// An estimated .rrd larger than this is refused without `--all`.
pub const MAX_ESTIMATED_BYTES_WITHOUT_ALL: u64 = 500_000_000;

/// Estimated .rrd bytes per byte of the cases' JSON messages. Measured (README, "Benchmarks"):
/// 0.94 on a 40-case study at the producer's default sampling (33.3 MB of JSON → 31.2 MB), where
/// state histories dominate both; small files are dominated by fixed overhead (1.7 on the
/// 0.3 MB reference run), which never approaches the limit.
pub const RRD_BYTES_PER_JSON_BYTE: f64 = 1.0;

/// The selectors given on the command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// `--case ID`.
    pub case: Option<u32>,
    /// `--rpm N`: cases within half an rpm of N.
    pub rpm: Option<f64>,
    /// `--damper D` (`sfd`, `none`, `linear`, …).
    pub damper: Option<String>,
    /// `--direction R` (`forward`, `backward`, `none`).
    pub direction: Option<String>,
    /// `--all`: lift the size limits of a whole-file replay.
    pub all: bool,
}

impl Selection {
    /// True if no selector is given (the whole file).
    pub fn is_whole_file(&self) -> bool {
        self.case.is_none() && self.rpm.is_none() && self.damper.is_none() && self.direction.is_none()
    }

    fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(c) = self.case {
            parts.push(format!("--case {c}"));
        }
        if let Some(r) = self.rpm {
            parts.push(format!("--rpm {r}"));
        }
        if let Some(d) = &self.damper {
            parts.push(format!("--damper {d}"));
        }
        if let Some(r) = &self.direction {
            parts.push(format!("--direction {r}"));
        }
        parts.join(" ")
    }

    fn matches(&self, v: &CaseView) -> bool {
        self.case.is_none_or(|c| v.info.case_id == c)
            && self.rpm.is_none_or(|r| (v.info.speed_rpm - r).abs() <= 0.5)
            && self.damper.as_deref().is_none_or(|d| v.damper == d)
            && self.direction.as_deref().is_none_or(|r| v.direction == r)
    }
}

/// Why a selection was refused. Each message says how to select.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SelectError {
    /// No case matches the selectors.
    #[error("no case matches {selectors}; the file has {}", list_cases(.cases))]
    NoMatch {
        /// The selectors as given.
        selectors: String,
        /// (id, rpm, damper, direction) of the file's cases.
        cases: Vec<(u32, f64, String, String)>,
    },
    /// A whole-file replay over the limits.
    #[error(
        "the file has {cases} cases and an estimated .rrd of {} MB (limits without --all: {MAX_CASES_WITHOUT_ALL} cases, {} MB); select with --case ID, or --rpm N --damper D --direction R, or pass --all to replay everything",
        .estimated_bytes / 1_000_000, MAX_ESTIMATED_BYTES_WITHOUT_ALL / 1_000_000
    )]
    TooLarge {
        /// Cases in the file.
        cases: usize,
        /// Estimated .rrd size.
        estimated_bytes: u64,
    },
}

fn list_cases(cases: &[(u32, f64, String, String)]) -> String {
    const SHOWN: usize = 8;
    let mut s = format!("{} cases", cases.len());
    if !cases.is_empty() {
        s.push_str(" (");
        let listed: Vec<String> = cases
            .iter()
            .take(SHOWN)
            .map(|(id, rpm, d, r)| format!("case {id}: {rpm} rpm, damper {d}, direction {r}"))
            .collect();
        s.push_str(&listed.join("; "));
        if cases.len() > SHOWN {
            s.push_str(&format!("; … {} more", cases.len() - SHOWN));
        }
        s.push(')');
    }
    s
}

/// Estimated .rrd bytes of replaying `cases`.
pub fn estimated_rrd_bytes(cases: &[&CaseView]) -> u64 {
    let json: usize = cases.iter().map(|v| v.json_bytes).sum();
    (json as f64 * RRD_BYTES_PER_JSON_BYTE) as u64
}

/// The case ids to replay, in file order.
pub fn select(views: &[CaseView], sel: &Selection) -> Result<Vec<u32>, SelectError> {
    let chosen: Vec<&CaseView> = views.iter().filter(|v| sel.matches(v)).collect();
    if chosen.is_empty() && !views.is_empty() {
        return Err(SelectError::NoMatch {
            selectors: sel.describe(),
            cases: views
                .iter()
                .map(|v| (v.info.case_id, v.info.speed_rpm, v.damper.clone(), v.direction.clone()))
                .collect(),
        });
    }
    if sel.is_whole_file() && !sel.all {
        let estimated_bytes = estimated_rrd_bytes(&chosen);
        if chosen.len() > MAX_CASES_WITHOUT_ALL || estimated_bytes > MAX_ESTIMATED_BYTES_WITHOUT_ALL {
            return Err(SelectError::TooLarge { cases: chosen.len(), estimated_bytes });
        }
    }
    Ok(chosen.iter().map(|v| v.info.case_id).collect())
}
