//! Stability maps: studies over the values of one configuration key. [`map_plan`] validates every value
//! (ranges and the static film closure, through [`RunConfig::from_toml`]) before anything runs and plans
//! one continuation chain per (value, damper, direction) — once per direction for a damper whose cases do
//! not use the key ([`crate::config::used_by`]). [`ChainConfigs`] resolves each chain's configuration (a
//! [`Setup`] per distinct one: the SFD tables depend on the `sfd.*` keys). [`map_messages`] builds the
//! `/map` grids from the points; [`plan_digest`] identifies a map for its shards.

use super::events::{EventOptions, differ};
use super::gear::GearPoint;
use super::plan::{GridScale, MapAxis, Plan, PlanError, PointOptions};
use crate::case::{CaseError, Setup};
use crate::config::{ConfigError, ConfigToml, DamperKind, RunConfig, SweepDirectionToml, used_by, vary};
use crate::produce::convert;
use crate::record::{Direction, MapLayer, MapResult, MapScale};
use sha2::{Digest, Sha256};

/// A map that cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// The grid or the plan.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The configuration itself (before any value is set).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A grid value gives an invalid configuration.
    #[error("--vary {key} = {value}: {source}")]
    Value {
        /// The varied key.
        key: String,
        /// The value.
        value: f64,
        /// What is wrong with the configuration at that value.
        source: ConfigError,
    },
    /// No damper of the map uses the key.
    #[error(
        "--vary {key}: none of the dampers {dampers} uses this key, so every value gives the same cases (an sfd.* key needs --dampers sfd)"
    )]
    Independent {
        /// The key.
        key: String,
        /// The map's dampers.
        dampers: String,
    },
}

/// Validate every value of `grid` for `key` on `base` with each of `dampers`, and plan the map.
/// Returns the base configuration (validated) and the plan.
pub fn map_plan(
    base: &ConfigToml,
    key: &str,
    grid: &str,
    dampers: &[DamperKind],
    directions: &[SweepDirectionToml],
    points: PointOptions,
) -> Result<(RunConfig, Plan), MapError> {
    let cfg = RunConfig::from_toml(base.clone())?;
    let mut axis = MapAxis::parse(key, grid)?;
    let mut views: Vec<Vec<ConfigToml>> = vec![Vec::new(); dampers.len()];
    for &value in &axis.values {
        let t =
            vary(base, key, value).map_err(|source| MapError::Value { key: key.into(), value, source })?;
        for (k, &d) in dampers.iter().enumerate() {
            let mut with = t.clone();
            with.supports.damper = d;
            RunConfig::from_toml(with).map_err(|source| MapError::Value {
                key: key.into(),
                value,
                source,
            })?;
            views[k].push(used_by(&t, d));
        }
    }
    // one more value, different from all, so that a one-value map also knows what depends on the key
    let probe = axis.values.iter().fold(1.0_f64, |m, v| m.max(v.abs())) * 2.0;
    let t =
        vary(base, key, probe).map_err(|source| MapError::Value { key: key.into(), value: probe, source })?;
    for (k, &d) in dampers.iter().enumerate() {
        views[k].push(used_by(&t, d));
    }
    axis.dependent =
        dampers.iter().zip(&views).filter(|(_, v)| v.iter().any(|x| *x != v[0])).map(|(d, _)| *d).collect();
    if axis.dependent.is_empty() {
        let names: Vec<&str> = dampers.iter().map(|d| convert::damper(*d).name()).collect();
        return Err(MapError::Independent { key: key.into(), dampers: names.join(",") });
    }
    let plan = Plan::map(&cfg, axis, dampers, directions, points)?;
    Ok((cfg, plan))
}

/// The configuration of every chain of a plan: `configs[of_chain[i]]` is chain i's. Config 0 is the
/// plan's own; a map adds one per value.
#[derive(Debug, Clone)]
pub struct ChainConfigs {
    /// The distinct configurations.
    pub configs: Vec<RunConfig>,
    /// Per chain, its configuration.
    pub of_chain: Vec<usize>,
    values: Vec<Option<f64>>,
}

impl ChainConfigs {
    /// Resolve the chains of `plan` on `base` (the configuration recorded in the file).
    pub fn resolve(base: &RunConfig, plan: &Plan) -> Result<Self, MapError> {
        let mut out = Self { configs: vec![base.clone()], of_chain: Vec::new(), values: vec![None] };
        for chain in &plan.chains {
            let k = match &chain.variant {
                None => 0,
                Some(v) => match out.values.iter().position(|x| *x == Some(v.value)) {
                    Some(k) => k,
                    None => {
                        let err = |source| MapError::Value { key: v.key.clone(), value: v.value, source };
                        let t = vary(&base.toml, &v.key, v.value).map_err(err)?;
                        out.configs.push(RunConfig::from_toml(t).map_err(err)?);
                        out.values.push(Some(v.value));
                        out.configs.len() - 1
                    }
                },
            };
            out.of_chain.push(k);
        }
        Ok(out)
    }

    /// A setup per configuration used by the chains `selected` (with the dampers of those chains);
    /// `None` for configurations no selected chain uses.
    pub fn setups(&self, plan: &Plan, selected: &[u32]) -> Result<Vec<Option<Setup>>, CaseError> {
        (0..self.configs.len())
            .map(|k| {
                let dampers: Vec<DamperKind> = selected
                    .iter()
                    .filter(|&&i| self.of_chain.get(i as usize) == Some(&k))
                    .map(|&i| plan.chains[i as usize].damper)
                    .collect();
                if dampers.is_empty() {
                    Ok(None)
                } else {
                    Setup::for_dampers(&self.configs[k], &dampers).map(Some)
                }
            })
            .collect()
    }
}

/// The plan digest: SHA-256 (FIPS 180-4) of the canonical resolved configuration (its TOML text as
/// recorded), the plan (JSON: key, grid, speeds, dampers, directions, chains) and the software version,
/// each preceded by its length, as lower-case hex. Shards of one map carry the same digest.
pub fn plan_digest(config_toml: &str, plan_json: &str, software_version: &str) -> String {
    let mut h = Sha256::new();
    h.update(b"gearsfd plan digest 1\n");
    for part in [software_version, config_toml, plan_json] {
        h.update((part.len() as u64).to_le_bytes());
        h.update(part.as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// A map's cells of one direction: `[value][speed]` of (case id, point).
type Grid<'a> = Vec<Vec<(u32, Option<&'a GearPoint>)>>;

fn direction(d: SweepDirectionToml) -> Direction {
    match d {
        SweepDirectionToml::Forward => Direction::Forward,
        SweepDirectionToml::Backward => Direction::Backward,
    }
}

/// The `/map` messages of a map plan, one per damper (plan order), from the points of every chain (plan
/// order, each in chain order). Cells are `[value][speed]`; a damper whose cases do not depend on the key
/// repeats its one chain pair in every row. The bistable flag is the `/sweep` rule ([`differ`]) at each
/// cell; false where either point failed. Empty for plans that are not maps.
pub fn map_messages(plan: &Plan, chains: &[Vec<GearPoint>], o: &EventOptions) -> Vec<MapResult> {
    let Some(axis) = &plan.map else { return Vec::new() };
    let ns = plan.speeds_rpm.len();
    let speed_index = |id: u32| {
        let s = plan.cases[id as usize].speed_rpm;
        plan.speeds_rpm.iter().position(|x| *x == s).unwrap_or(0)
    };
    let mut dirs: Vec<SweepDirectionToml> = plan.chains.iter().map(|c| c.direction).collect();
    dirs.sort();
    dirs.dedup();
    let mut out = Vec::new();
    for &damper in &plan.dampers {
        let depends = axis.dependent.contains(&damper);
        // the chain of (value row, direction)
        let chain_of = |row: usize, d: SweepDirectionToml| {
            plan.chains.iter().position(|c| {
                c.damper == damper
                    && c.direction == d
                    && match &c.variant {
                        Some(v) => depends && v.value == axis.values[row],
                        None => !depends,
                    }
            })
        };
        // per direction: [value][speed] of (case id, point)
        let grid = |d: SweepDirectionToml| -> Grid<'_> {
            (0..axis.values.len())
                .map(|row| {
                    let mut r = vec![(0, None); ns];
                    if let Some(i) = chain_of(row, d) {
                        for (k, &id) in plan.chains[i].case_ids.iter().enumerate() {
                            r[speed_index(id)] = (id, chains.get(i).and_then(|p| p.get(k)));
                        }
                    }
                    r
                })
                .collect()
        };
        let grids: Vec<(SweepDirectionToml, Grid<'_>)> = dirs.iter().map(|&d| (d, grid(d))).collect();
        let directions = grids
            .iter()
            .map(|(d, g)| MapLayer {
                direction: direction(*d),
                case_ids: g.iter().map(|r| r.iter().map(|c| c.0).collect()).collect(),
                cells: g
                    .iter()
                    .map(|r| r.iter().filter_map(|c| c.1.map(|p| p.cell.clone())).collect())
                    .collect(),
            })
            .collect();
        let bistable = match &grids[..] {
            [(_, f), (_, b)] => f
                .iter()
                .zip(b)
                .map(|(fr, br)| {
                    fr.iter()
                        .zip(br)
                        .map(|(x, y)| match (x.1, y.1) {
                            (Some(p), Some(q)) if !p.summary.failed && !q.summary.failed => {
                                differ(&p.summary, &q.summary, o).is_some()
                            }
                            _ => false,
                        })
                        .collect()
                })
                .collect(),
            _ => Vec::new(),
        };
        out.push(MapResult {
            damper: convert::damper(damper),
            label: convert::label(damper).to_string(),
            key: axis.key.clone(),
            scale: match axis.scale {
                GridScale::Linear => MapScale::Linear,
                GridScale::Log => MapScale::Log,
            },
            values: axis.values.clone(),
            depends_on_key: depends,
            speeds_rpm: plan.speeds_rpm.clone(),
            directions,
            bistable,
        });
    }
    out
}
