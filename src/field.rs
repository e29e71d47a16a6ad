//! The `field` block: the numbers behind figures 11 and 12(b), one panel per `Λ`.

use crate::flow::Flow;
use crate::wave::{Boundary, Wave, WaveError};
use serde::Serialize;

/// What one panel shows.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Panel {
    /// `Λ = ∞`, no recirculation (figure 11a): small grains below `z = small_fraction`, large above.
    Flat { small_fraction: f64, width: f64 },
    /// A steady breaking wave.
    Wave {
        /// The wave under the names of `stripes wave`, with its `mass` (the cell mean of `φ^s`,
        /// recomputed) as there.
        #[serde(serialize_with = "wave_with_mass")]
        wave: Wave,
        /// Each boundary as physical `(y, z)` points.
        boundaries: Vec<(Boundary, Vec<(f64, f64)>)>,
    },
}

/// The wave and its recomputed mass, as one JSON object.
fn wave_with_mass<S: serde::Serializer>(wave: &Wave, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::Error;
    let mut v = serde_json::to_value(wave).map_err(S::Error::custom)?;
    v["mass"] = wave.mass().into();
    v.serialize(s)
}

/// `φ^s` sampled at cell centres of a regular grid.
#[derive(Debug, Clone, Serialize)]
pub struct Grid {
    /// How `phi` is laid out, for a reader of the JSON: [`GRID_LAYOUT`].
    pub layout: &'static str,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    /// `phi[j][i]` at `(y[i], z[j])`.
    pub phi: Vec<Vec<f64>>,
}

/// Rows of `z` (from the base up), each a row of `y` values (from the left wall).
pub const GRID_LAYOUT: &str = "phi[z][y]: phi[j][i] is at (y[i], z[j])";

#[derive(Debug, Clone, Serialize)]
pub struct PanelData {
    pub label: String,
    pub lambda: Option<f64>,
    #[serde(flatten)]
    pub panel: Panel,
    pub grid: Grid,
}

/// All panels of a `field` block, in the order given.
#[derive(Debug, Clone, Serialize)]
pub struct FieldData {
    pub width: f64,
    pub small_fraction: f64,
    pub columns: usize,
    pub panels: Vec<PanelData>,
}

impl Panel {
    pub fn phi(&self, y: f64, z: f64) -> f64 {
        match self {
            Panel::Flat { small_fraction, .. } => {
                if z < *small_fraction {
                    1.0
                } else {
                    0.0
                }
            }
            Panel::Wave { wave, .. } => wave.phi(y, z),
        }
    }
}

/// `Λ` as the paper writes it: `3/2` rather than `1.5`.
pub fn lambda_label(lambda: Option<f64>) -> String {
    match lambda {
        None => "Λ = ∞".into(),
        Some(l) if (l - 1.5).abs() < 1e-12 => "Λ = 3/2".into(),
        Some(l) => format!("Λ = {l}"),
    }
}

/// The panels of a figure, one per `Λ` (`None` for `Λ = ∞`), each with a `[ny, nz]` grid of
/// `φ^s` at cell centres, laid out `columns` to a row.
pub fn compute(
    lambdas: &[Option<f64>],
    [ny, nz]: [usize; 2],
    columns: usize,
    flow: &Flow,
) -> Result<FieldData, WaveError> {
    let (width, small_fraction) = (flow.width, flow.small_fraction);
    let panels = lambdas
        .iter()
        .map(|&lam| {
            let panel = match lam {
                None => Panel::Flat {
                    small_fraction,
                    width,
                },
                Some(v) => {
                    let wave = Wave::solve(v, width, small_fraction)?;
                    let boundaries = Boundary::ALL
                        .iter()
                        .map(|&b| (b, wave.boundary_curve(b, 96)))
                        .collect();
                    Panel::Wave { wave, boundaries }
                }
            };
            let y: Vec<f64> = (0..ny)
                .map(|i| width * (i as f64 + 0.5) / ny as f64)
                .collect();
            let z: Vec<f64> = (0..nz).map(|j| (j as f64 + 0.5) / nz as f64).collect();
            let phi = z
                .iter()
                .map(|&zz| y.iter().map(|&yy| panel.phi(yy, zz)).collect())
                .collect();
            Ok(PanelData {
                label: lambda_label(lam),
                lambda: lam,
                panel,
                grid: Grid {
                    layout: GRID_LAYOUT,
                    y,
                    z,
                    phi,
                },
            })
        })
        .collect::<Result<Vec<_>, WaveError>>()?;
    Ok(FieldData {
        width,
        small_fraction,
        columns,
        panels,
    })
}
