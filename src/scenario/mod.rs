//! Scene files: JSON read with serde, unknown fields refused, every value checked by one
//! `validate()` whose messages name the field, the value and what is allowed. The blocks'
//! specs are in [`blocks`]; each turns itself into the library's own types there, so nothing
//! downstream reads a spec.

pub mod blocks;
pub mod mixing;
pub mod paths;

pub use blocks::{FieldSpec, IntegrationSpec, LambdaSpec, LoopsSpec, StudySpec};
pub use mixing::MixingSpec;
pub use paths::PathsSpec;

use crate::flow::Flow;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A scene: the flow, and one optional block per kind of work; only the blocks present run.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Names the output folder `<out>/<name>/`: letters, digits, `-`, `_`, `.`.
    pub name: String,
    pub flow: FlowSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loops: Option<LoopsSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study: Option<StudySpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paths: Option<PathsSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mixing: Option<MixingSpec>,
}

/// The vortex and the mixture.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FlowSpec {
    /// `Λ = q/(HΩ)` (4.15), segregation over recirculation speed. Paper: 3/2.
    pub lambda: f64,
    /// Cell width `W̃` (5.1). Paper: 1.85.
    pub width: f64,
    /// Mix as `"LARGE:SMALL"` by volume, e.g. `"30:70"`.
    pub mix: String,
}

/// A bad scene value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}{}: {allowed}", if value.is_empty() { String::new() } else { format!(" = {value}") })]
pub struct SceneError {
    /// Where in the scene, e.g. `loops.rtol` or `field.lambdas[2]`.
    pub path: String,
    pub value: String,
    pub allowed: String,
}

impl SceneError {
    /// A bad integration setting inside the scene block `block`.
    pub fn settings(block: &str, e: crate::integrate::SettingsError) -> Self {
        SceneError::new(format!("{block}.{}", e.name), e.value, e.allowed)
    }

    /// A refusal of `value` at `path`; a value longer than 80 characters is cut short.
    pub fn new(path: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        let mut value = value.to_string();
        if value.chars().count() > 80 {
            value = value.chars().take(77).collect::<String>() + "...";
        }
        SceneError {
            path: path.into(),
            value,
            allowed: allowed.into(),
        }
    }
}

/// How far apart a mix's parts may be: a fraction closer to 0 or 1 than `1e-15` rounds away.
pub const MAX_MIX_RATIO: f64 = 1e15;

/// Parses `"LARGE:SMALL"` into the small-particle volume fraction.
pub fn parse_mix(field: &str, mix: &str) -> Result<f64, SceneError> {
    let allowed = "must be \"LARGE:SMALL\" with two finite parts > 0, e.g. \"30:70\"";
    let bad = || SceneError::new(field, format!("{mix:?}"), allowed);
    let (l, s) = mix.split_once(':').ok_or_else(bad)?;
    let l: f64 = l.trim().parse().map_err(|_| bad())?;
    let s: f64 = s.trim().parse().map_err(|_| bad())?;
    if !(l.is_finite() && s.is_finite() && l > 0.0 && s > 0.0) {
        return Err(bad());
    }
    // The wave of a fraction closer to 0 or 1 than 1e-15 cannot be solved for (its mass
    // equation is below rounding): say so here, with the field, not later.
    if l / s > MAX_MIX_RATIO || s / l > MAX_MIX_RATIO {
        return Err(SceneError::new(
            field,
            format!("{mix:?}"),
            "has parts more than 1e15 apart: the parts must be within 1e15 of each other",
        ));
    }
    // s/(l + s) without overflow for parts near the largest doubles.
    let f = 1.0 / (1.0 + l / s);
    if !(f > 0.0 && f < 1.0) {
        return Err(SceneError::new(
            field,
            format!("{mix:?}"),
            "gives a small fraction that rounds to 0 or 1: the parts must be within 1e15 of each other",
        ));
    }
    Ok(f)
}

/// Refuses a value outside `[lo, hi]`, saying which way it is out.
pub fn within(field: &str, value: f64, lo: f64, hi: f64) -> Result<f64, SceneError> {
    let v = positive(field, value)?;
    if v < lo {
        return Err(SceneError::new(
            field,
            crate::number::shown(v),
            format!("is too small: must be at least {lo:e}"),
        ));
    }
    if v > hi {
        return Err(SceneError::new(
            field,
            crate::number::shown(v),
            format!("is too large: must be at most {hi:e}"),
        ));
    }
    Ok(v)
}

/// The range of `Λ` the wave construction is trusted in.
pub const LAMBDA_RANGE: (f64, f64) = (1e-6, 1e9);
/// The range of cell widths the wave construction is trusted in.
pub const WIDTH_RANGE: (f64, f64) = (1e-6, 1e6);

pub fn positive(field: &str, value: f64) -> Result<f64, SceneError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SceneError::new(
            field,
            crate::number::shown(value),
            "must be a finite number > 0",
        ))
    }
}

impl FlowSpec {
    /// `Λ`, `W` and the small fraction, checked.
    pub fn resolve(&self) -> Result<Flow, SceneError> {
        Ok(Flow {
            lambda: within("flow.lambda", self.lambda, LAMBDA_RANGE.0, LAMBDA_RANGE.1)?,
            width: within("flow.width", self.width, WIDTH_RANGE.0, WIDTH_RANGE.1)?,
            small_fraction: parse_mix("flow.mix", &self.mix)?,
        })
    }
}

impl Scene {
    /// Reads a scene. Type errors name the field path (`loops.starts: invalid type ...`), and
    /// the scene and its blocks must be JSON objects (serde would also take arrays).
    pub fn from_json(text: &str) -> Result<Scene, SceneError> {
        // Read once as plain JSON, with the path of whatever fails there (a number out of the
        // range of doubles, say).
        let mut de = serde_json::Deserializer::from_str(text);
        let value: serde_json::Value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let path = if path == "." { "scene".into() } else { path };
            SceneError {
                path,
                value: String::new(),
                allowed: format!("not read as JSON: {}", e.into_inner()),
            }
        })?;
        // One scene a file: anything after its object but white space (a second scene, stray
        // brackets or bytes) is refused with where it starts.
        de.end().map_err(|e| SceneError {
            path: "scene".into(),
            value: String::new(),
            allowed: format!("must be one JSON object and nothing after it: {e}"),
        })?;
        let object = |path: &str, v: &serde_json::Value| {
            if v.is_object() {
                Ok(())
            } else {
                Err(SceneError::new(
                    path,
                    v.to_string(),
                    "must be a JSON object of named fields",
                ))
            }
        };
        object("scene", &value)?;
        for block in ["flow", "field", "loops", "study", "paths", "mixing"] {
            if let Some(v) = value.get(block) {
                object(block, v)?;
                // The released line is measured on a release alone: say where its field goes
                // rather than only that it is unknown here.
                if block != "paths"
                    && let Some(r) = v.get("resolution")
                {
                    return Err(SceneError::new(
                        format!("{block}.resolution"),
                        r.to_string(),
                        "is not a field of this block: the released line's measures (line.csv, \
                         line.json) are made by a paths block, whose resolution is paths.resolution",
                    ));
                }
            }
        }
        // serde reads flattened fields through a buffer that forgets their names: read the
        // shared integration fields of `loops` and `paths` alone first, so their errors have
        // a path too.
        fn integration<M: serde::de::DeserializeOwned + Default>(
            block: &str,
            v: &serde_json::Value,
        ) -> Result<(), SceneError> {
            let Some(o) = v.get(block).and_then(|b| b.as_object()) else {
                return Ok(());
            };
            let sub: serde_json::Map<String, serde_json::Value> = o
                .iter()
                .filter(|(k, _)| ["method", "rtol", "atol", "step"].contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect();
            serde_path_to_error::deserialize::<_, IntegrationSpec<M>>(serde_json::Value::Object(
                sub,
            ))
            .map(|_| ())
            .map_err(|e| SceneError {
                path: format!("{block}.{}", e.path()),
                value: String::new(),
                allowed: e.into_inner().to_string(),
            })
        }
        integration::<crate::loops::LoopMethod>("loops", &value)?;
        integration::<crate::integrate::Method>("paths", &value)?;
        integration::<crate::loops::LoopMethod>("mixing", &value)?;
        let mut de = serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let path = if path == "." { "scene".into() } else { path };
            SceneError {
                path,
                value: String::new(),
                allowed: e.into_inner().to_string(),
            }
        })
    }

    pub fn load(path: &Path) -> anyhow::Result<Scene> {
        use anyhow::Context;
        let bytes =
            std::fs::read(path).with_context(|| format!("reading scene {}", path.display()))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let before = &e.as_bytes()[..at];
            let line = 1 + before.iter().filter(|b| **b == b'\n').count();
            let column = 1 + before.iter().rev().take_while(|b| **b != b'\n').count();
            anyhow::anyhow!(
                "reading scene {}: not UTF-8 text at line {line}, column {column} (byte {at})",
                path.display()
            )
        })?;
        let scene =
            Scene::from_json(&text).with_context(|| format!("reading scene {}", path.display()))?;
        scene
            .validate()
            .with_context(|| format!("checking scene {}", path.display()))?;
        Ok(scene)
    }

    /// The scene with every default it takes written in, as `scene.json` records it: what was
    /// run, not what was left out. Read back, it runs the same. Only alternatives not taken
    /// stay out (`loops.y0` when `loops.starts` is used, `mixing.lambdas`, `mixing.mixes`).
    pub fn as_run(&self) -> Scene {
        fn integration<M: Copy>(
            i: &IntegrationSpec<M>,
            method: M,
            settings: crate::integrate::Settings,
        ) -> IntegrationSpec<M> {
            IntegrationSpec {
                method: Some(i.method.unwrap_or(method)),
                rtol: Some(settings.rtol),
                atol: Some(settings.atol),
                step: Some(settings.step),
            }
        }
        let d = crate::integrate::Settings::default();
        let mut s = self.clone();
        if let Some(f) = &mut s.field {
            let lambdas = f.lambdas(self.flow.lambda);
            f.columns = Some(f.columns(lambdas.len()));
            f.grid = Some(f.grid());
            f.lambdas = Some(
                lambdas
                    .into_iter()
                    .map(|l| match l {
                        Some(v) => LambdaSpec::Value(v),
                        None => LambdaSpec::Infinite(blocks::Infinity::Inf),
                    })
                    .collect(),
            );
        }
        if let Some(l) = &mut s.loops {
            let sweep = l.sweep();
            if let crate::loops::Starts::Even(n) = sweep.starts {
                l.starts = Some(n);
            }
            l.period_axis_max = Some(sweep.period_axis_max);
            let (method, settings, t_max) = match sweep.solver {
                crate::loops::Solver::Integrate(st) => (
                    crate::loops::LoopMethod::Integrator(st.method),
                    st,
                    st.t_max,
                ),
                crate::loops::Solver::Exact { t_max } => {
                    (crate::loops::LoopMethod::Exact, d, t_max)
                }
            };
            l.integration = integration(&l.integration, method, settings);
            l.t_max = Some(t_max);
        }
        if let Some(p) = &mut s.paths {
            let settings = p.release().settings;
            p.integration = integration(&p.integration, settings.method, settings);
        }
        if let Some(m) = &mut s.mixing {
            let settings = m
                .integration
                .settings(crate::integrate::Method::default(), None);
            m.integration = integration(&m.integration, crate::loops::LoopMethod::Exact, settings);
        }
        s
    }

    /// Checks every value; the first bad one is reported.
    pub fn validate(&self) -> Result<(), SceneError> {
        let name_ok = !self.name.is_empty()
            && self.name.len() <= 100
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            && !self.name.starts_with('.');
        if !name_ok {
            return Err(SceneError::new(
                "name",
                format!("{:?}", self.name),
                "must be 1 to 100 ASCII letters, digits, '-', '_' or '.', not starting with '.'",
            ));
        }
        self.flow.resolve()?;
        if let Some(field) = &self.field {
            field.validate()?;
        }
        if let Some(loops) = &self.loops {
            loops.validate()?;
        }
        if let Some(study) = &self.study {
            study.validate()?;
        }
        if let Some(paths) = &self.paths {
            paths.validate()?;
        }
        if let Some(mixing) = &self.mixing {
            mixing.validate()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix_is_large_then_small() {
        assert!((parse_mix("m", "30:70").unwrap() - 0.7).abs() < 1e-15);
        assert!((parse_mix("m", " 1 : 1 ").unwrap() - 0.5).abs() < 1e-15);
        for bad in ["70", "0:100", "100:0", "a:b", "-1:2", "inf:1", "1:2:3"] {
            let e = parse_mix("flow.mix", bad).unwrap_err();
            assert_eq!(e.path, "flow.mix", "{bad}");
        }
    }

    #[test]
    fn unknown_fields_are_refused() {
        let text = r#"{"name":"x","flow":{"lambda":1.5,"width":1.85,"mix":"30:70","colour":1}}"#;
        let e = Scene::from_json(text).unwrap_err().to_string();
        assert!(e.contains("colour"), "{e}");
    }
}
