//! The blocks of a scene: what each may hold, its defaults, its checks, and the library value it
//! becomes.

use super::{SceneError, positive};
use crate::integrate::{Method, Settings};
use crate::loops::{LoopMethod, Solver, Starts, Sweep};
use crate::study::Plan;
use crate::tracer::Species;
use serde::{Deserialize, Serialize};

/// A `Λ` value in a figure: a positive number, or `"inf"` for the no-recirculation state of
/// figure 11(a) (a flat interface, large above small).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum LambdaSpec {
    Value(f64),
    Infinite(Infinity),
}

impl<'de> Deserialize<'de> for LambdaSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        match &v {
            serde_json::Value::Number(n) => n
                .as_f64()
                .map(LambdaSpec::Value)
                .ok_or_else(|| serde::de::Error::custom(format!("{n} is not a number"))),
            serde_json::Value::String(s) if s == "inf" => Ok(LambdaSpec::Infinite(Infinity::Inf)),
            other => {
                let mut shown = other.to_string();
                if shown.chars().count() > 80 {
                    shown = shown.chars().take(77).collect::<String>() + "...";
                }
                Err(serde::de::Error::custom(format!(
                    "{shown}: must be a number > 0, or \"inf\" for figure 11(a)"
                )))
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum Infinity {
    #[serde(rename = "inf")]
    Inf,
}

/// Draws `φ^s` over the cell (figures 11 and 12b).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSpec {
    /// One panel per value; default: the flow's own `Λ` alone.
    #[serde(default)]
    pub lambdas: Option<Vec<LambdaSpec>>,
    /// Panels per row. Default 2 when there are several panels.
    #[serde(default)]
    pub columns: Option<usize>,
    /// Grid of `φ^s` samples written to the JSON beside the figure, as `[ny, nz]`. Default
    /// `[75, 41]`; at most 2000 each.
    #[serde(default)]
    pub grid: Option<[usize; 2]>,
}

impl FieldSpec {
    pub fn validate(&self) -> Result<(), SceneError> {
        if let Some(lambdas) = &self.lambdas {
            if lambdas.is_empty() || lambdas.len() > 12 {
                return Err(SceneError::new(
                    "field.lambdas",
                    format!("{} values", lambdas.len()),
                    "must hold 1 to 12 values",
                ));
            }
            for (i, l) in lambdas.iter().enumerate() {
                if let LambdaSpec::Value(v) = l {
                    super::within(
                        &format!("field.lambdas[{i}]"),
                        *v,
                        super::LAMBDA_RANGE.0,
                        super::LAMBDA_RANGE.1,
                    )?;
                }
            }
        }
        if let Some(c) = self.columns
            && !(1..=6).contains(&c)
        {
            return Err(SceneError::new("field.columns", c, "must be 1 to 6"));
        }
        if let Some([ny, nz]) = self.grid
            && !((2..=2000).contains(&ny) && (2..=2000).contains(&nz))
        {
            return Err(SceneError::new(
                "field.grid",
                format!("[{ny}, {nz}]"),
                "each count must be 2 to 2000",
            ));
        }
        Ok(())
    }

    /// The panels' `Λ` (`None` for `"inf"`), the flow's own by default.
    pub fn lambdas(&self, flow_lambda: f64) -> Vec<Option<f64>> {
        match &self.lambdas {
            None => vec![Some(flow_lambda)],
            Some(ls) => ls
                .iter()
                .map(|l| match l {
                    LambdaSpec::Value(v) => Some(*v),
                    LambdaSpec::Infinite(_) => None,
                })
                .collect(),
        }
    }

    pub fn grid(&self) -> [usize; 2] {
        self.grid.unwrap_or([75, 41])
    }

    pub fn columns(&self, panels: usize) -> usize {
        self.columns.unwrap_or(if panels > 1 { 2 } else { 1 })
    }
}

/// The integration fields that `loops` and `paths` share (flattened into each): unset ones take
/// [`Settings::default`].
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
pub struct IntegrationSpec<M> {
    #[serde(default)]
    pub method: Option<M>,
    #[serde(default)]
    pub rtol: Option<f64>,
    #[serde(default)]
    pub atol: Option<f64>,
    #[serde(default)]
    pub step: Option<f64>,
}

impl<M> IntegrationSpec<M> {
    /// The settings for `method`, ending at `t_max` when given.
    pub fn settings(&self, method: Method, t_max: Option<f64>) -> Settings {
        let d = Settings::default();
        Settings {
            method,
            rtol: self.rtol.unwrap_or(d.rtol),
            atol: self.atol.unwrap_or(d.atol),
            step: self.step.unwrap_or(d.step),
            t_max: t_max.unwrap_or(d.t_max),
            max_steps: d.max_steps,
        }
    }
}

/// Refuses an empty species list or one that names a species twice.
pub(super) fn check_species(block: &str, species: &[Species]) -> Result<(), SceneError> {
    if species.is_empty() {
        return Err(SceneError::new(
            format!("{block}.species"),
            "[]",
            "must name at least one species",
        ));
    }
    for (i, s) in species.iter().enumerate() {
        if species[..i].contains(s) {
            return Err(SceneError::new(
                format!("{block}.species[{i}]"),
                format!("{:?}", s.name()),
                "must not repeat a species",
            ));
        }
    }
    Ok(())
}

/// The `loops` block of a scene: figure 15.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoopsSpec {
    /// Default all three.
    #[serde(default = "Species::all")]
    pub species: Vec<Species>,
    /// Evenly spaced starts per species across its domain; 1 to 100,000. Default 400.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub starts: Option<usize>,
    /// Explicit starts, used for every species instead of `starts`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y0: Option<Vec<f64>>,
    /// Method (an integrator or `exact`), `rtol`, `atol`, `step`.
    #[serde(flatten)]
    pub integration: IntegrationSpec<LoopMethod>,
    #[serde(default)]
    pub t_max: Option<f64>,
    /// Upper end of the period axis in the figure. Default 16.
    #[serde(default)]
    pub period_axis_max: Option<f64>,
    /// Also integrate `x` (the 3-D system) and report each loop's mean downslope speed
    /// `Δx/T`, with its own figure. Default false: periods need only the projected system.
    #[serde(default)]
    pub drift: bool,
}

impl LoopsSpec {
    pub fn solver(&self) -> Solver {
        match self.integration.method.unwrap_or_default() {
            LoopMethod::Exact => Solver::Exact {
                t_max: self.t_max.unwrap_or(Settings::default().t_max),
            },
            LoopMethod::Integrator(m) => {
                Solver::Integrate(self.integration.settings(m, self.t_max))
            }
        }
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        check_species("loops", &self.species)?;
        if let Some(n) = self.starts
            && !(1..=100_000).contains(&n)
        {
            return Err(SceneError::new("loops.starts", n, "must be 1 to 100000"));
        }
        if let Some(y) = &self.y0 {
            if y.is_empty() || y.len() > 100_000 {
                return Err(SceneError::new(
                    "loops.y0",
                    format!("{} starts", y.len()),
                    "must hold 1 to 100000 starts (as loops.starts)",
                ));
            }
            if let Some(bad) = y.iter().find(|v| !v.is_finite()) {
                return Err(SceneError::new(
                    "loops.y0",
                    bad,
                    "every start must be finite",
                ));
            }
        }
        if let Some(m) = self.period_axis_max {
            // A figure's axis: periods run from about 1e-3 (next to a fan centre) to a few
            // hundred, and its dashes are drawn in steps of a share of it.
            super::within("loops.period_axis_max", m, 1e-3, 1e6)?;
        }
        let s = self.integration.settings(Method::Dop853Regions, self.t_max);
        s.validate().map_err(|e| SceneError::settings("loops", e))
    }

    pub fn sweep(&self) -> Sweep {
        Sweep {
            species: self.species.clone(),
            starts: match &self.y0 {
                Some(y) => Starts::Given(y.clone()),
                None => Starts::Even(self.starts.unwrap_or(400)),
            },
            solver: self.solver(),
            drift: self.drift,
            period_axis_max: self.period_axis_max.unwrap_or(16.0),
        }
    }
}

/// The `study` block of a scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Default all three.
    #[serde(default = "Species::all")]
    pub species: Vec<Species>,
    /// Evenly spaced starts per species, 10 to 10,000. Default 200.
    #[serde(default = "default_starts")]
    pub starts: usize,
    /// rk4's fixed steps, each in (0, 1]; at least one. Default 0.2 down to 0.001 (8 steps).
    #[serde(default = "default_steps")]
    pub rk4_steps: Vec<f64>,
    /// Relative tolerances of the adaptive methods, each in (0, 1); `atol = rtol / 100`.
    /// Default 1e-3 down to 1e-13 (11 values).
    #[serde(default = "default_rtols")]
    pub rtols: Vec<f64>,
    /// Default every integrator.
    #[serde(default = "default_methods")]
    pub methods: Vec<Method>,
    /// Starts closer than this to a singular or zero point are left out of the bars. Default 1e-3.
    #[serde(default = "default_margin")]
    pub singular_margin: f64,
    /// Also run every configuration on starts 1e-1 ... 1e-12 from each singular and grazing
    /// point (`approach.csv`, `approach.svg`). Default true.
    #[serde(default = "yes")]
    pub approach: bool,
}

fn default_starts() -> usize {
    200
}
fn default_steps() -> Vec<f64> {
    vec![0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001]
}
fn default_rtols() -> Vec<f64> {
    (3..=13).map(|k| 10f64.powi(-k)).collect()
}
fn default_methods() -> Vec<Method> {
    Method::ALL.to_vec()
}
fn default_margin() -> f64 {
    1e-3
}

/// Refuses an empty list, or a value outside `(0, top)` (`(0, top]` when `closed`).
fn check_ladder(
    path: &str,
    values: &[f64],
    top: f64,
    closed: bool,
    what: &str,
) -> Result<(), SceneError> {
    if values.is_empty() {
        return Err(SceneError::new(
            path,
            "[]",
            format!("must hold at least one {what}"),
        ));
    }
    for (i, v) in values.iter().enumerate() {
        let inside = v.is_finite() && *v > 0.0 && (*v < top || (closed && *v == top));
        if !inside {
            let range = if closed { "(0, 1]" } else { "(0, 1)" };
            return Err(SceneError::new(
                format!("{path}[{i}]"),
                v,
                format!("must lie in {range}"),
            ));
        }
    }
    Ok(())
}

impl StudySpec {
    pub fn validate(&self) -> Result<(), SceneError> {
        check_species("study", &self.species)?;
        if !(10..=10_000).contains(&self.starts) {
            return Err(SceneError::new(
                "study.starts",
                self.starts,
                "must be 10 to 10000",
            ));
        }
        if self.methods.is_empty() {
            return Err(SceneError::new(
                "study.methods",
                "[]",
                "must name at least one integrator",
            ));
        }
        if self.methods.iter().any(|m| m.is_fixed_step()) {
            check_ladder("study.rk4_steps", &self.rk4_steps, 1.0, true, "step")?;
        }
        if self.methods.iter().any(|m| !m.is_fixed_step()) {
            check_ladder("study.rtols", &self.rtols, 1.0, false, "tolerance")?;
        }
        positive("study.singular_margin", self.singular_margin)?;
        Ok(())
    }

    /// Every (method, settings) pair of the study, in a fixed order.
    pub fn configs(&self) -> Vec<Settings> {
        let base = Settings::default();
        let mut out = Vec::new();
        for &m in &self.methods {
            if m.is_fixed_step() {
                for &h in &self.rk4_steps {
                    out.push(Settings {
                        method: m,
                        step: h,
                        ..base
                    });
                }
            } else {
                for &r in &self.rtols {
                    out.push(Settings {
                        method: m,
                        rtol: r,
                        atol: r * 1e-2,
                        ..base
                    });
                }
            }
        }
        out
    }

    pub fn plan(&self) -> Plan {
        Plan {
            species: self.species.clone(),
            starts: self.starts,
            configs: self.configs(),
            singular_margin: self.singular_margin,
            approach: self.approach,
        }
    }
}

pub(super) fn yes() -> bool {
    true
}
