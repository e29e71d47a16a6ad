//! Scene files: JSON read with serde, unknown fields refused, every value checked by one
//! `validate()` whose messages name the field, the value and what is allowed.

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
    pub loops: Option<crate::loops::LoopsSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study: Option<crate::study::StudySpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paths: Option<crate::paths::PathsSpec>,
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

/// A `Λ` value in a figure: a positive number, or `"inf"` for the no-recirculation state of
/// figure 11(a) (a flat interface, large above small).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum LambdaSpec {
    Value(f64),
    Infinite(Infinity),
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

/// A bad scene value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {allowed}")]
pub struct SceneError {
    pub field: String,
    pub value: String,
    pub allowed: String,
}

impl SceneError {
    /// A bad integration setting inside the scene block `block`.
    pub fn settings(block: &str, e: crate::integrate::SettingsError) -> Self {
        SceneError::new(format!("{block}.{}", e.field), e.value, e.allowed)
    }

    pub fn new(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        SceneError {
            field: field.into(),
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
    /// `(Λ, W, small fraction)`, checked.
    pub fn resolve(&self) -> Result<(f64, f64, f64), SceneError> {
        Ok((
            positive("flow.lambda", self.lambda)?,
            positive("flow.width", self.width)?,
            parse_mix("flow.mix", &self.mix)?,
        ))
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
            if let Some(lambdas) = &field.lambdas {
                if lambdas.is_empty() || lambdas.len() > 12 {
                    return Err(SceneError::new(
                        "field.lambdas",
                        format!("{} values", lambdas.len()),
                        "must hold 1 to 12 values",
                    ));
                }
                for (i, l) in lambdas.iter().enumerate() {
                    if let LambdaSpec::Value(v) = l {
                        positive(&format!("field.lambdas[{i}]"), *v)?;
                    }
                }
            }
            if let Some(c) = field.columns
                && !(1..=6).contains(&c)
            {
                return Err(SceneError::new("field.columns", c, "must be 1 to 6"));
            }
            if let Some([ny, nz]) = field.grid
                && !((2..=2000).contains(&ny) && (2..=2000).contains(&nz))
            {
                return Err(SceneError::new(
                    "field.grid",
                    format!("[{ny}, {nz}]"),
                    "each count must be 2 to 2000",
                ));
            }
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
            assert_eq!(e.field, "flow.mix", "{bad}");
        }
    }

    #[test]
    fn unknown_fields_are_refused() {
        let text = r#"{"name":"x","flow":{"lambda":1.5,"width":1.85,"mix":"30:70","colour":1}}"#;
        let e = Scene::from_json(text).unwrap_err().to_string();
        assert!(e.contains("colour"), "{e}");
    }
}
