//! The `mixing` block of a scene: recirculation, residence, downslope separation and the
//! segregation of the field, for the flow and over a family of `Λ` and of mixes.

use super::blocks::{IntegrationSpec, LambdaSpec};
use super::{SceneError, parse_mix};
use crate::loops::{LoopMethod, Solver};
use crate::mixing::{Params, Plan};
use crate::tracer::Species;
use serde::{Deserialize, Serialize};

/// Members of a family at most: each is a full analysis (about 0.1-0.3 s).
pub const MAX_FAMILY: usize = 24;

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MixingSpec {
    /// Default all three.
    #[serde(default = "Species::all")]
    pub species: Vec<Species>,
    /// How each loop is measured: `method` `exact` (default; the only one with residence by
    /// region) or an integrator, with `rtol`, `atol`, `step` as for `loops`.
    #[serde(flatten)]
    pub integration: IntegrationSpec<LoopMethod>,
    /// The relative error bar asked of the integrals over starts, in [1e-13, 1e-3]. Default 1e-10.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Evenly spaced starts per species for `residence.svg`, 2 to 10,000. Default 200.
    #[serde(default = "default_residence_starts")]
    pub residence_starts: usize,
    /// Starts per stretch of the midline for the RTD, 2 to 10,000. Default 48.
    #[serde(default = "default_rtd_samples")]
    pub rtd_samples: usize,
    /// Bins of the RTD density, 1 to 1000. Default 40.
    #[serde(default = "default_rtd_bins")]
    pub rtd_bins: usize,
    /// A family of `Λ` (`"inf"` for figure 11(a)'s flat state) at the flow's mix.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambdas: Option<Vec<LambdaSpec>>,
    /// A family of mixes `"LARGE:SMALL"` at the flow's `Λ`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mixes: Option<Vec<String>>,
}

fn default_tolerance() -> f64 {
    Params::default().tolerance
}

/// Evenly spaced starts per species for `residence.svg` by default.
pub const DEFAULT_RESIDENCE_STARTS: usize = 200;

fn default_residence_starts() -> usize {
    DEFAULT_RESIDENCE_STARTS
}

fn default_rtd_samples() -> usize {
    Params::default().rtd_samples
}

fn default_rtd_bins() -> usize {
    Params::default().rtd_bins
}

impl MixingSpec {
    fn solver(&self) -> Solver {
        match self.integration.method.unwrap_or(LoopMethod::Exact) {
            LoopMethod::Exact => Solver::Exact {
                t_max: f64::INFINITY,
            },
            LoopMethod::Integrator(m) => Solver::Integrate(self.integration.settings(m, None)),
        }
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        super::blocks::check_species("mixing", &self.species)?;
        if let Solver::Integrate(s) = self.solver() {
            s.validate()
                .map_err(|e| SceneError::settings("mixing", e))?;
        }
        self.plan()
            .params
            .validate()
            .map_err(|e| SceneError::new(format!("mixing.{}", e.name), e.value, e.allowed))?;
        if !(2..=10_000).contains(&self.residence_starts) {
            return Err(SceneError::new(
                "mixing.residence_starts",
                self.residence_starts,
                "must be 2 to 10000",
            ));
        }
        let family = |name: &str, n: usize| {
            if n == 0 || n > MAX_FAMILY {
                Err(SceneError::new(
                    format!("mixing.{name}"),
                    format!("{n} values"),
                    format!("must hold 1 to {MAX_FAMILY} values"),
                ))
            } else {
                Ok(())
            }
        };
        if let Some(ls) = &self.lambdas {
            family("lambdas", ls.len())?;
            for (i, l) in ls.iter().enumerate() {
                if let LambdaSpec::Value(v) = l {
                    super::within(
                        &format!("mixing.lambdas[{i}]"),
                        *v,
                        super::LAMBDA_RANGE.0,
                        super::LAMBDA_RANGE.1,
                    )?;
                }
            }
        }
        if let Some(ms) = &self.mixes {
            family("mixes", ms.len())?;
            for (i, m) in ms.iter().enumerate() {
                parse_mix(&format!("mixing.mixes[{i}]"), m)?;
            }
        }
        Ok(())
    }

    /// The library's plan; call after [`MixingSpec::validate`].
    pub fn plan(&self) -> Plan {
        Plan {
            params: Params {
                species: self.species.clone(),
                tolerance: self.tolerance,
                solver: self.solver(),
                rtd_samples: self.rtd_samples,
                rtd_bins: self.rtd_bins,
            },
            residence_starts: self.residence_starts,
            lambdas: self
                .lambdas
                .iter()
                .flatten()
                .map(|l| match l {
                    LambdaSpec::Value(v) => Some(*v),
                    LambdaSpec::Infinite(_) => None,
                })
                .collect(),
            mixes: self
                .mixes
                .iter()
                .flatten()
                .map(|m| (m.clone(), parse_mix("mixing.mixes", m).unwrap_or(f64::NAN)))
                .collect(),
        }
    }
}
