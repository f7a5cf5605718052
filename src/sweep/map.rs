//! Stability maps: studies over the values of one configuration key. [`map_plan`] validates every value
//! (ranges and the static film closure, through [`RunConfig::from_toml`]) before anything runs and plans
//! one continuation chain per (value, damper, direction) — once per direction for a damper whose cases do
//! not use the key ([`crate::config::used_by`]). [`ChainConfigs`] resolves each chain's configuration (a
//! [`Setup`] per distinct one: the SFD tables depend on the `sfd.*` keys). The `/map` grids are built
//! from the points by `results::messages::map_messages`; `results::plan::plan_digest` identifies a map
//! for its shards.

use crate::case::{CaseError, Setup};
use crate::config::{ConfigError, ConfigToml, RunConfig, used_by, vary};
use crate::produce::convert;
use crate::record::{CaseChain, ModesResult};
use crate::results::plan::{MapAxis, Plan, PlanError, PointOptions};
use crate::vocab::{DamperKind, Direction};

/// A map that cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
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
    directions: &[Direction],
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
        let names: Vec<&str> = dampers.iter().map(|d| d.name()).collect();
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

    /// The `/modes` message of every configuration a chain of `plan` uses, in configuration order (the
    /// base configuration first; a map value's with its chain value).
    pub fn modes(&self, plan: &Plan) -> Result<Vec<ModesResult>, CaseError> {
        let key = plan.map.as_ref().map(|a| a.key.clone());
        (0..self.configs.len())
            .filter(|k| self.of_chain.contains(k))
            .map(|k| {
                let chain = match (&key, self.values[k]) {
                    (Some(key), Some(value)) => Some(CaseChain { key: key.clone(), value }),
                    _ => None,
                };
                convert::modes(&self.configs[k], chain).map_err(CaseError::Modes)
            })
            .collect()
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
