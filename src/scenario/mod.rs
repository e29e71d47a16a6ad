//! Scene files: JSON read with serde, unknown fields refused, every value checked by one
//! `validate()` whose messages name the field, the value and what is allowed. The blocks'
//! specs are in [`blocks`]; each turns itself into the library's own types there, so nothing
//! downstream reads a spec.

pub mod blocks;

pub use blocks::{FieldSpec, IntegrationSpec, LambdaSpec, LoopsSpec, PathsSpec, StudySpec};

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
#[error("{path} = {value}: {allowed}")]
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

    pub fn new(path: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        SceneError {
            path: path.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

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
    Ok(s / (l + s))
}

pub fn positive(field: &str, value: f64) -> Result<f64, SceneError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SceneError::new(field, value, "must be a finite number > 0"))
    }
}

impl FlowSpec {
    /// `Λ`, `W` and the small fraction, checked.
    pub fn resolve(&self) -> Result<Flow, SceneError> {
        Ok(Flow {
            lambda: positive("flow.lambda", self.lambda)?,
            width: positive("flow.width", self.width)?,
            small_fraction: parse_mix("flow.mix", &self.mix)?,
        })
    }
}

impl Scene {
    pub fn from_json(text: &str) -> Result<Scene, serde_json::Error> {
        serde_json::from_str(text)
    }

    pub fn load(path: &Path) -> anyhow::Result<Scene> {
        use anyhow::Context;
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading scene {}", path.display()))?;
        let scene =
            Scene::from_json(&text).with_context(|| format!("parsing scene {}", path.display()))?;
        scene
            .validate()
            .with_context(|| format!("checking scene {}", path.display()))?;
        Ok(scene)
    }

    /// Checks every value; the first bad one is reported.
    pub fn validate(&self) -> Result<(), SceneError> {
        let name_ok = !self.name.is_empty()
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            && !self.name.starts_with('.');
        if !name_ok {
            return Err(SceneError::new(
                "name",
                format!("{:?}", self.name),
                "must be non-empty ASCII letters, digits, '-', '_' or '.', not starting with '.'",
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
