//! The `/line/<species>` channel: the released line's measures at each mesh time (see
//! [`crate::line`]), one message per time, for Foxglove's Plot panel to draw against log time
//! while the surface plays.

use crate::line::{LineTime, SpeciesLine};

/// The released line of one species at one mesh time (schema `linemeasures.LineMeasures`,
/// derived by the SDK).
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct LineMeasures {
    /// Time `t̃` in rotation units `1/Ω`.
    pub t: f64,
    pub species: String,
    /// Mean and standard deviation over the released tracers; `x` in units `u*/Ω`.
    pub x_mean: f64,
    pub x_std: f64,
    pub y_mean: f64,
    pub y_std: f64,
    pub z_mean: f64,
    pub z_std: f64,
    /// `σ_x/t`, which tends to `ballistic_limit` (0 at `t = 0`).
    pub x_std_over_t: f64,
    pub ballistic_limit: Option<f64>,
    /// The line's length in the cross-section and in 3-D, and their uncertainties.
    pub length_2d: f64,
    pub length_2d_error: f64,
    pub length_3d: f64,
    pub length_3d_error: f64,
    /// The lengths inside the cores about A and C, at this resolution (lower bounds).
    pub length_2d_core: f64,
    pub length_3d_core: f64,
    /// Crossings of the probe `ỹ = probe_y`.
    pub layers: u32,
    pub probe_y: f64,
    /// The widest gap left between neighbouring rows, and the gaps over the target.
    pub resolution: f64,
    pub unresolved: u32,
}

/// The message of `line` at `time`.
pub fn line_message(line: &SpeciesLine, time: &LineTime) -> LineMeasures {
    LineMeasures {
        t: time.t,
        species: line.species.name().to_string(),
        x_mean: time.x_mean,
        x_std: time.x_std,
        y_mean: time.y_mean,
        y_std: time.y_std,
        z_mean: time.z_mean,
        z_std: time.z_std,
        x_std_over_t: if time.t > 0.0 {
            time.x_std / time.t
        } else {
            0.0
        },
        ballistic_limit: line.ballistic_limit,
        length_2d: time.length_2d,
        length_2d_error: time.length_2d_error,
        length_3d: time.length_3d,
        length_3d_error: time.length_3d_error,
        length_2d_core: time.length_2d_core,
        length_3d_core: time.length_3d_core,
        layers: u32::try_from(time.layers).unwrap_or(u32::MAX),
        probe_y: line.probe_y,
        resolution: time.resolution,
        unresolved: u32::try_from(time.unresolved).unwrap_or(u32::MAX),
    }
}
