//! The plan of a sweep: continuation chains of speeds × direction × damper (× a varied configuration
//! value for a map), with case ids (= log_time slots) fixed before anything runs. It is written into the
//! recording's metadata as JSON. Sharding ([`Plan::shard`]) splits the chains of a plan into
//! deterministic, cost-balanced subsets.

use crate::config::RunConfig;
use crate::vocab::{DamperKind, Direction};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Largest number of speeds of one sweep.
pub const MAX_SPEEDS: usize = 100_000;

/// What kind of command made the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanKind {
    /// `gearsfd sweep`: one damper variant, forward and backward.
    Sweep,
    /// `gearsfd study`: several damper variants side by side.
    Study,
    /// `gearsfd map`: studies over the values of one configuration key.
    Map,
}

/// The varied configuration value of a map chain (`/case.chain`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// The key, e.g. `sfd.clearance_m` or `supports.cage_stiffness_n_m[*]`.
    pub key: String,
    /// Its value (SI, the unit of the key).
    pub value: f64,
}

/// Spacing of a map's grid of values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GridScale {
    /// `LO:HI:N`: equally spaced.
    Linear,
    /// `log:LO:HI:N`: equally spaced logarithms.
    Log,
}

/// The varied key of a map and its grid of values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapAxis {
    /// The key.
    pub key: String,
    /// Spacing.
    pub scale: GridScale,
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of values.
    pub n: u32,
    /// The values, `lo` first and `hi` last.
    pub values: Vec<f64>,
    /// Dampers whose cases depend on the key: one chain pair per value. The others are planned once.
    pub dependent: Vec<DamperKind>,
}

/// Largest number of values of a map's grid.
pub const MAX_VALUES: u32 = 10_000;

impl MapAxis {
    /// The grid `LO:HI:N` or `log:LO:HI:N` of `key` (values computed as lo + k·(hi − lo)/(N − 1), or
    /// exp of the same on the logarithms, with both ends exact).
    pub fn parse(key: &str, grid: &str) -> Result<Self, PlanError> {
        let bad = |why: &str| PlanError::Grid { text: grid.to_string(), why: why.to_string() };
        let (scale, body) = match grid.strip_prefix("log:") {
            Some(b) => (GridScale::Log, b),
            None => (GridScale::Linear, grid),
        };
        let parts: Vec<&str> = body.split(':').collect();
        let [lo, hi, n] = parts[..] else { return Err(bad("expected LO:HI:N or log:LO:HI:N")) };
        let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        let (Some(lo), Some(hi)) = (num(lo), num(hi)) else {
            return Err(bad("LO and HI must be finite numbers"));
        };
        let Ok(n) = n.trim().parse::<u32>() else { return Err(bad("N must be a whole number of values")) };
        if n == 0 || n > MAX_VALUES {
            return Err(bad(&format!("N must be in 1…{MAX_VALUES}")));
        }
        if hi < lo {
            return Err(bad("HI must be ≥ LO"));
        }
        if n == 1 && hi != lo {
            return Err(bad("one value (N = 1) needs LO = HI"));
        }
        if n > 1 && hi == lo {
            return Err(bad("LO = HI gives one value: use N = 1"));
        }
        if scale == GridScale::Log && lo <= 0.0 {
            return Err(bad("a log grid needs LO > 0"));
        }
        let values = (0..n)
            .map(|k| {
                if k == 0 {
                    return lo;
                }
                if k == n - 1 {
                    return hi;
                }
                let f = f64::from(k) / f64::from(n - 1);
                match scale {
                    GridScale::Linear => lo + f * (hi - lo),
                    GridScale::Log => (lo.ln() + f * (hi.ln() - lo.ln())).exp(),
                }
            })
            .collect();
        Ok(Self { key: key.to_string(), scale, lo, hi, n, values, dependent: Vec::new() })
    }
}

/// One continuation chain: the speeds of one direction with one damper, computed in order, each point
/// starting from the previous point's end state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// Index of the chain in the plan.
    pub index: u32,
    /// Damper at both locations.
    pub damper: DamperKind,
    /// Sweep direction.
    pub direction: Direction,
    /// Case ids in chain order (increasing speed forward, decreasing backward).
    pub case_ids: Vec<u32>,
    /// A map chain's configuration value (absent: the plan's configuration as it is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
}

/// Relative cost of a chain's points: the SFD film makes each model evaluation about 5 times dearer
/// (0.73 µs against 0.15 µs for the RHS and Jacobian, `cargo bench --bench core`).
pub fn point_cost(d: DamperKind) -> u64 {
    match d {
        DamperKind::Sfd => 5,
        DamperKind::Linear | DamperKind::None => 1,
    }
}

impl Chain {
    /// Estimated cost: points × [`point_cost`].
    pub fn cost(&self) -> u64 {
        self.case_ids.len() as u64 * point_cost(self.damper)
    }
}

/// One planned case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedCase {
    /// Case id (= index in `Plan::cases` = log_time slot).
    pub case_id: u32,
    /// Its chain.
    pub chain: u32,
    /// Its index along the chain.
    pub point_index: u32,
    /// Input speed (rpm).
    pub speed_rpm: f64,
}

/// Settings that change what a point computes, fixed in the plan (so a resumed run computes the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PointOptions {
    /// Speeds (rpm) whose recorded history spans `history_periods` periods instead of the default.
    pub history_at_rpm: Vec<f64>,
    /// Periods of the long histories.
    pub history_periods: u32,
    /// Speeds with all 16 Lyapunov exponents.
    pub full_spectrum_at_rpm: Vec<f64>,
    /// Speeds with film pressure fields.
    pub pressure_at_rpm: Vec<f64>,
    /// Speeds re-run with twice the RK4 steps to check convergence.
    pub check_convergence_at_rpm: Vec<f64>,
}

/// A sweep plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Kind.
    pub kind: PlanKind,
    /// The speed grid (rpm), increasing.
    pub speeds_rpm: Vec<f64>,
    /// Damper variants in output order.
    pub dampers: Vec<DamperKind>,
    /// Chains, in case-id order.
    pub chains: Vec<Chain>,
    /// All cases; `cases[k].case_id == k`.
    pub cases: Vec<PlannedCase>,
    /// Per-point options.
    pub points: PointOptions,
    /// A map's varied key and values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map: Option<MapAxis>,
}

/// One shard of a plan (`--shard I/N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Index I, 0-based.
    pub index: u32,
    /// Count N.
    pub count: u32,
}

/// What a shard's recording says about its shard (the `shard` metadata, JSON).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// Index I.
    pub index: u32,
    /// Count N.
    pub count: u32,
    /// The chains it holds ([`Plan::shard`]).
    pub chains: Vec<u32>,
    /// The `gearsfd map` arguments that rerun it, without `--shard`, `--out`, `--threads`, `--force`,
    /// `--quiet`, `--json` (for `gearsfd merge`'s rerun line).
    pub args: Vec<String>,
}

impl ShardInfo {
    /// As JSON.
    pub fn to_json(&self) -> String {
        match serde_json::to_string(self) {
            Ok(s) => s,
            Err(e) => unreachable!("a shard always serialises: {e}"),
        }
    }
}

/// Largest shard count.
pub const MAX_SHARDS: u32 = 100_000;

impl Shard {
    /// Parse `I/N` (0 ≤ I < N).
    pub fn parse(text: &str) -> Result<Self, PlanError> {
        let bad = || PlanError::ShardSpec { text: text.to_string() };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) =
            (i.trim().parse::<u32>().map_err(|_| bad())?, n.trim().parse::<u32>().map_err(|_| bad())?);
        if count == 0 || count > MAX_SHARDS || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A plan that cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A map grid that does not parse.
    #[error("--vary grid {text:?}: {why}")]
    Grid {
        /// The grid as written.
        text: String,
        /// What is wrong.
        why: String,
    },
    /// A `--shard` that does not parse.
    #[error(
        "--shard {text:?}: expected I/N with 0 ≤ I < N ≤ {MAX_SHARDS} (shards are numbered from 0, like Slurm array tasks)"
    )]
    ShardSpec {
        /// As written.
        text: String,
    },
    /// Too many speeds.
    #[error(
        "the speed grid {lo}…{hi} rpm in steps of {step} rpm has {n} speeds; at most {MAX_SPEEDS} are allowed (raise sweep.speed_step_rpm)"
    )]
    TooManySpeeds {
        #[allow(missing_docs)]
        lo: f64,
        #[allow(missing_docs)]
        hi: f64,
        #[allow(missing_docs)]
        step: f64,
        #[allow(missing_docs)]
        n: usize,
    },
    /// A speed list names a speed that is not on the grid.
    #[error("{flag} {speed} rpm is not a speed of the grid {lo}…{hi} rpm in steps of {step} rpm")]
    OffGrid {
        #[allow(missing_docs)]
        flag: &'static str,
        #[allow(missing_docs)]
        speed: f64,
        #[allow(missing_docs)]
        lo: f64,
        #[allow(missing_docs)]
        hi: f64,
        #[allow(missing_docs)]
        step: f64,
    },
}

/// The speed grid `min, min + step, …` up to `max` (each speed computed as `min + k·step`, not summed;
/// `max` is included when it lies on the grid to 1e-9 of a step).
pub fn speed_grid(min_rpm: f64, max_rpm: f64, step_rpm: f64) -> Result<Vec<f64>, PlanError> {
    let n = ((max_rpm - min_rpm) / step_rpm + 1e-9).floor() as usize + 1;
    if n > MAX_SPEEDS {
        return Err(PlanError::TooManySpeeds { lo: min_rpm, hi: max_rpm, step: step_rpm, n });
    }
    Ok((0..n).map(|k| min_rpm + k as f64 * step_rpm).collect())
}

impl Plan {
    /// The chains of `dampers` × `directions` over the `[sweep]` grid of `cfg`; case ids chain by chain.
    pub fn new(
        kind: PlanKind,
        cfg: &RunConfig,
        dampers: &[DamperKind],
        directions: &[Direction],
        points: PointOptions,
    ) -> Result<Self, PlanError> {
        let w = &cfg.sweep;
        let speeds_rpm = speed_grid(w.speed_min_rpm, w.speed_max_rpm, w.speed_step_rpm)?;
        for (flag, list) in [
            ("--history-at", &points.history_at_rpm),
            ("--full-spectrum-at", &points.full_spectrum_at_rpm),
            ("--pressure-at", &points.pressure_at_rpm),
            ("--check-convergence", &points.check_convergence_at_rpm),
        ] {
            if let Some(&speed) = list.iter().find(|s| !speeds_rpm.iter().any(|g| (*g - **s).abs() < 1e-6)) {
                return Err(PlanError::OffGrid {
                    flag,
                    speed,
                    lo: w.speed_min_rpm,
                    hi: w.speed_max_rpm,
                    step: w.speed_step_rpm,
                });
            }
        }
        let mut chains = Vec::new();
        let mut cases = Vec::new();
        for &damper in dampers {
            for &direction in directions {
                let index = chains.len() as u32;
                let order: Vec<usize> = match direction {
                    Direction::Forward => (0..speeds_rpm.len()).collect(),
                    Direction::Backward => (0..speeds_rpm.len()).rev().collect(),
                };
                let mut case_ids = Vec::with_capacity(order.len());
                for (point_index, &k) in order.iter().enumerate() {
                    let case_id = cases.len() as u32;
                    cases.push(PlannedCase {
                        case_id,
                        chain: index,
                        point_index: point_index as u32,
                        speed_rpm: speeds_rpm[k],
                    });
                    case_ids.push(case_id);
                }
                chains.push(Chain { index, damper, direction, case_ids, variant: None });
            }
        }
        Ok(Self { kind, speeds_rpm, dampers: dampers.to_vec(), chains, cases, points, map: None })
    }

    /// A map: for each damper in order, one chain per direction and value of `axis` when the damper is in
    /// `axis.dependent`, else one chain per direction (planned once); case ids chain by chain.
    pub fn map(
        cfg: &RunConfig,
        axis: MapAxis,
        dampers: &[DamperKind],
        directions: &[Direction],
        points: PointOptions,
    ) -> Result<Self, PlanError> {
        let mut plan = Self::new(PlanKind::Map, cfg, &[], directions, points)?;
        let n = plan.speeds_rpm.len();
        for &damper in dampers {
            let variants: Vec<Option<Variant>> = if axis.dependent.contains(&damper) {
                axis.values.iter().map(|&value| Some(Variant { key: axis.key.clone(), value })).collect()
            } else {
                vec![None]
            };
            for variant in variants {
                for &direction in directions {
                    let index = plan.chains.len() as u32;
                    let order: Vec<usize> = match direction {
                        Direction::Forward => (0..n).collect(),
                        Direction::Backward => (0..n).rev().collect(),
                    };
                    let mut case_ids = Vec::with_capacity(n);
                    for (point_index, &k) in order.iter().enumerate() {
                        let case_id = plan.cases.len() as u32;
                        plan.cases.push(PlannedCase {
                            case_id,
                            chain: index,
                            point_index: point_index as u32,
                            speed_rpm: plan.speeds_rpm[k],
                        });
                        case_ids.push(case_id);
                    }
                    plan.chains.push(Chain { index, damper, direction, case_ids, variant: variant.clone() });
                }
            }
        }
        plan.dampers = dampers.to_vec();
        plan.map = Some(axis);
        Ok(plan)
    }

    /// The twin groups: chains of the same damper and variant (the directions of one sweep), in plan
    /// order. Shards keep a group together.
    pub fn twins(&self) -> Vec<Vec<u32>> {
        let mut groups: Vec<Vec<u32>> = Vec::new();
        for c in &self.chains {
            let same = |g: &Vec<u32>| {
                let first = &self.chains[g[0] as usize];
                first.damper == c.damper && first.variant == c.variant
            };
            match groups.iter_mut().find(|g| same(g)) {
                Some(g) => g.push(c.index),
                None => groups.push(vec![c.index]),
            }
        }
        groups
    }

    /// The chains of shard `shard`, increasing. The twin groups are assigned by the longest-processing-time
    /// rule (Graham, "Bounds on multiprocessing timing anomalies", SIAM J. Appl. Math. 17, 1969): dearest
    /// group first (ties: plan order) to the least loaded shard (ties: lowest index), with the cost
    /// estimate [`Chain::cost`]. Deterministic; every chain is in exactly one shard; the largest shard
    /// cost is at most total/N + the dearest group (Graham's list-scheduling bound), and within 4/3 of
    /// the best possible split.
    pub fn shard(&self, shard: Shard) -> Vec<u32> {
        let mut chains: Vec<u32> =
            self.shard_groups(shard.count).into_iter().nth(shard.index as usize).unwrap_or_default();
        chains.sort_unstable();
        chains
    }

    /// The chains of every shard of `count` (see [`Plan::shard`]).
    pub fn shard_groups(&self, count: u32) -> Vec<Vec<u32>> {
        let groups = self.twins();
        let cost = |g: &Vec<u32>| g.iter().map(|&i| self.chains[i as usize].cost()).sum::<u64>();
        let mut order: Vec<usize> = (0..groups.len()).collect();
        order.sort_by_key(|&g| (std::cmp::Reverse(cost(&groups[g])), g));
        let count = count.max(1) as usize;
        let mut load = vec![0u64; count];
        let mut out = vec![Vec::new(); count];
        for g in order {
            let (k, _) = load.iter().enumerate().min_by_key(|&(k, l)| (*l, k)).unwrap_or((0, &0));
            load[k] += cost(&groups[g]);
            out[k].extend_from_slice(&groups[g]);
        }
        for s in &mut out {
            s.sort_unstable();
        }
        out
    }

    /// The plan as JSON (the recording's `plan` metadata).
    pub fn to_json(&self) -> String {
        match serde_json::to_string(self) {
            Ok(s) => s,
            Err(e) => unreachable!("a plan always serialises: {e}"),
        }
    }

    /// Whether `speed` is in `list` (grid speeds compared to 1e-6 rpm).
    pub fn listed(list: &[f64], speed: f64) -> bool {
        list.iter().any(|s| (s - speed).abs() < 1e-6)
    }
}

/// The plan digest: SHA-256 (FIPS 180-4) of the settings of the canonical resolved configuration (its TOML
/// text as recorded, without the comments that document each key's range:
/// [`crate::record::equal::config_settings`]), the plan (JSON: key, grid, speeds, dampers, directions,
/// chains) and the software version, each preceded by its length, as lower-case hex. Shards of one map carry
/// the same digest.
pub fn plan_digest(config_toml: &str, plan_json: &str, software_version: &str) -> String {
    let mut h = Sha256::new();
    h.update(b"gearsfd plan digest 2\n");
    let settings = crate::record::equal::config_settings(config_toml);
    for part in [software_version, settings.as_str(), plan_json] {
        h.update((part.len() as u64).to_le_bytes());
        h.update(part.as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}
