//! The `paths` block of a scene: tracers released along a line, sampled, recorded and
//! measured, with the budgets that bound them.

use super::blocks::{IntegrationSpec, check_species, yes};
use super::{SceneError, positive};
use crate::integrate::Method;
use crate::paths::Release;
use crate::tracer::Species;
use serde::{Deserialize, Serialize};

/// The `paths` block of a scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PathsSpec {
    /// Default all three.
    #[serde(default = "Species::all")]
    pub species: Vec<Species>,
    /// Tracers released evenly across each species' domain, 1 to 100,000. Default 200.
    #[serde(default = "default_tracers")]
    pub tracers: usize,
    /// End time, in (0, 4e9]. Default 20 (the paper's).
    #[serde(default = "default_t_end")]
    pub t_end: f64,
    /// Sample interval, in [1e-9, t_end]. Default 0.01.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Method (an integrator), `rtol`, `atol`, `step`.
    #[serde(flatten)]
    pub integration: IntegrationSpec<Method>,
    /// Draw figures 13/16 and 14/17 (SVG). Default true.
    #[serde(default = "yes")]
    pub figures: bool,
    /// Compression of the recording's chunks: `none` (default), `zstd` or `lz4`.
    #[serde(default)]
    pub compression: crate::export::mcap::Compression,
    /// Files streamed while the block runs, each at most once: `mcap` (`paths.mcap`, for
    /// Foxglove), `parquet` (`tracers.parquet`, a row per tracer and sample) and `vtk`
    /// (`paths.pvd` over `vtk/*.vtp`, for ParaView). Default `["mcap"]`; `[]` streams nothing
    /// (the figures and the line's files are still made).
    #[serde(default = "default_formats")]
    pub formats: Vec<crate::export::Format>,
    /// The VTK series writes every this many samples (and the last), in [1, 1e8], at most
    /// 10,000 files. Default 10.
    #[serde(default = "default_vtk_every")]
    pub vtk_every: usize,
    /// The most samples (species × tracers × samples per tracer) the block may make, in
    /// [1, 1e12]. Default 5e7: about 5 GB of recording and 20 s of sampling.
    #[serde(default = "default_max_samples")]
    pub max_samples: f64,
    /// The most tracer time (species × tracers × `t_end`) the block may integrate, in
    /// [1, 1e12]. Default 1e6: about a minute of integration on two cores.
    #[serde(default = "default_max_tracer_time")]
    pub max_tracer_time: f64,
    /// The largest gap left between neighbouring tracers of the refined surface before the end
    /// time, as a share of W, in [1e-3, 0.04]; the end-time line is refined to a quarter of it.
    /// Coarser than the default, the line's length bar misses whole windings (seen: 4 times its
    /// bar at 0.2, with no gap left unresolved), so it is not offered.
    /// The released line's length and layers are resolved to it. Default 0.04.
    #[serde(default = "default_resolution")]
    pub resolution: f64,
}

fn default_vtk_every() -> usize {
    crate::export::vtk::DEFAULT_EVERY
}

/// The most sample times a VTK series writes, a file each.
pub const MAX_VTK_FILES: usize = 10_000;

fn default_formats() -> Vec<crate::export::Format> {
    vec![crate::export::Format::Mcap]
}

fn default_resolution() -> f64 {
    crate::paths::MESH_GAP
}

fn default_tracers() -> usize {
    200
}
fn default_t_end() -> f64 {
    20.0
}
fn default_dt() -> f64 {
    0.01
}

/// A `paths` block's default budget of samples (species × tracers × samples per tracer).
pub const DEFAULT_MAX_SAMPLES: f64 = 5e7;
/// A `paths` block's default budget of tracer time (species × tracers × `t_end`).
pub const DEFAULT_MAX_TRACER_TIME: f64 = 1e6;

fn default_max_samples() -> f64 {
    DEFAULT_MAX_SAMPLES
}

fn default_max_tracer_time() -> f64 {
    DEFAULT_MAX_TRACER_TIME
}

impl PathsSpec {
    pub fn validate(&self) -> Result<(), SceneError> {
        check_species("paths", &self.species)?;
        if !(1..=100_000).contains(&self.tracers) {
            return Err(SceneError::new(
                "paths.tracers",
                self.tracers,
                "must be 1 to 100000",
            ));
        }
        positive("paths.t_end", self.t_end)?;
        // The recording's clock: nanoseconds (so samples at least 1 ns apart) and seconds that
        // fit Foxglove's unsigned 32-bit timestamps.
        if self.t_end > crate::export::mcap::MAX_T_END {
            return Err(SceneError::new(
                "paths.t_end",
                self.t_end,
                format!(
                    "must be at most {:e}: the recording's log time is t̃ × 1e9 ns, in seconds that fit 32 bits",
                    crate::export::mcap::MAX_T_END
                ),
            ));
        }
        if self.dt.is_finite() && self.dt > 0.0 && self.dt < crate::export::mcap::MIN_DT {
            return Err(SceneError::new(
                "paths.dt",
                self.dt,
                format!(
                    "must be at least {:e}: the recording's log time is t̃ × 1e9 ns, so samples closer than 1 ns would share a time",
                    crate::export::mcap::MIN_DT
                ),
            ));
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= self.t_end) {
            return Err(SceneError::new(
                "paths.dt",
                self.dt,
                "must lie in (0, t_end]",
            ));
        }
        let per_tracer = self.t_end / self.dt;
        if per_tracer > crate::paths::MAX_SAMPLES {
            return Err(SceneError::new(
                "paths.dt",
                self.dt,
                format!(
                    "is too small: t_end/dt = {per_tracer:e} samples per tracer, at most {:e}",
                    crate::paths::MAX_SAMPLES
                ),
            ));
        }
        super::within(
            "paths.resolution",
            self.resolution,
            1e-3,
            crate::paths::MESH_GAP,
        )?;
        for (i, f) in self.formats.iter().enumerate() {
            if self.formats[..i].contains(f) {
                return Err(SceneError::new(
                    format!("paths.formats[{i}]"),
                    format!("{:?}", f.name()),
                    "must not repeat a format (each of \"mcap\", \"parquet\", \"vtk\" at most once)",
                ));
            }
        }
        if !(1..=100_000_000).contains(&self.vtk_every) {
            return Err(SceneError::new(
                "paths.vtk_every",
                self.vtk_every,
                "must be 1 to 100000000",
            ));
        }
        if self.formats.contains(&crate::export::Format::Vtk) {
            let samples = self.release().samples();
            let files = (samples - 1) / self.vtk_every + 1;
            if files > MAX_VTK_FILES {
                return Err(SceneError::new(
                    "paths.vtk_every",
                    self.vtk_every,
                    format!(
                        "writes {files} VTK files of {samples} samples; at most {MAX_VTK_FILES}: must be at least {}",
                        (samples - 1).div_ceil(MAX_VTK_FILES - 1).max(1)
                    ),
                ));
            }
        }
        self.check_budget()?;
        self.release()
            .settings
            .validate()
            .map_err(|e| SceneError::settings("paths", e))
    }

    /// Refuses a release whose work is over its budget, with the estimate and the field that
    /// raises it: samples cost about 100 bytes of recording and 0.3 µs each (3 M/s measured),
    /// integration `cost::TRACER_TIME` CPU seconds a tracer and unit of `t̃`.
    fn check_budget(&self) -> Result<(), SceneError> {
        let max_samples = super::within("paths.max_samples", self.max_samples, 1.0, 1e12)?;
        let max_time = super::within("paths.max_tracer_time", self.max_tracer_time, 1.0, 1e12)?;
        let species = self.species.len() as f64;
        let samples = species * self.tracers as f64 * (self.t_end / self.dt + 1.0).floor();
        if samples > max_samples {
            return Err(SceneError::new(
                "paths",
                format!(
                    "{} species × {} tracers × {:e} samples",
                    self.species.len(),
                    self.tracers,
                    (self.t_end / self.dt + 1.0).floor()
                ),
                format!(
                    "makes {samples:.3e} samples, about {:.1} GB of recording and {:.0} s of sampling; \
                     the budget is {max_samples:e} (raise paths.max_samples to run it)",
                    samples * 100.0 / 1e9,
                    samples * 0.3e-6
                ),
            ));
        }
        let tracer_time = species * self.tracers as f64 * self.t_end;
        if tracer_time > max_time {
            return Err(SceneError::new(
                "paths",
                self.work_asked(),
                format!(
                    "integrates {tracer_time:.3e} units of tracer time, about {:.0} s on two cores; \
                     the budget is {max_time:e} (raise paths.max_tracer_time to run it)",
                    tracer_time * crate::cost::TRACER_TIME / 2.0
                ),
            ));
        }
        Ok(())
    }

    /// Holds `release` (this block's) to the budget of tracer time at its own flow, as
    /// `pilot` measured it ([`crate::cost::path_pilot`]): a unit of tracer time counts as many
    /// units as it costs against the paper's flow, where that is over
    /// [`crate::cost::PILOT_MARGIN`] (at Λ = 1e4, 30:70, 28 for small grains and 126 for
    /// large). The budget's count alone let a release through
    /// that took 127 s where its tracer time promised about 1 s. Gives the refinement's cap
    /// within what is left.
    pub fn check_work(
        &self,
        release: &Release,
        pilot: &crate::cost::Pilot,
    ) -> Result<usize, SceneError> {
        let weighted = release.weighted_tracer_time(pilot);
        let asked = self.species.len() as f64 * self.tracers as f64 * self.t_end;
        if weighted > self.max_tracer_time {
            let costs: Vec<String> = self
                .species
                .iter()
                .map(|&sp| format!("{} {:.3}", sp.name(), pilot.weight(sp)))
                .collect();
            return Err(SceneError::new(
                "paths",
                self.work_asked(),
                format!(
                    "integrates {asked:.3e} units of tracer time, which at this flow cost {} \
                     times a unit at the paper's flow (a pilot of {} tracers a species): \
                     {weighted:.3e} units' worth, about {:.0} s on two cores; the budget is \
                     {:e} (raise paths.max_tracer_time to at least {weighted:.3e} to run it)",
                    costs.join(", "),
                    crate::cost::PILOT_RUNS,
                    Release {
                        refine_cap: 0,
                        ..release.clone()
                    }
                    .cost_with(pilot)
                    .seconds(2),
                    self.max_tracer_time
                ),
            ));
        }
        let per_added: f64 = self
            .species
            .iter()
            .map(|&sp| pilot.weight(sp) * self.t_end)
            .sum();
        let left = ((self.max_tracer_time - weighted) / per_added).max(0.0);
        Ok(if left.is_finite() {
            release.refine_cap.min(left.floor() as usize)
        } else {
            release.refine_cap
        })
    }

    /// The work the block asks for, as a budget's refusal shows it.
    fn work_asked(&self) -> String {
        format!(
            "{} species × {} tracers × t_end {}",
            self.species.len(),
            self.tracers,
            self.t_end
        )
    }

    pub fn release(&self) -> Release {
        let method = self.integration.method.unwrap_or_default();
        Release {
            species: self.species.clone(),
            tracers: self.tracers,
            t_end: self.t_end,
            dt: self.dt,
            settings: self.integration.settings(method, Some(self.t_end)),
            refine_cap: self.refine_cap(),
            resolution: self.resolution,
        }
    }

    /// The refinement's share of the budget of tracer time: what is left once the tracers
    /// asked for are counted, in added tracers per species (each runs to `t_end`).
    fn refine_cap(&self) -> usize {
        let species = self.species.len().max(1) as f64;
        let asked = species * self.tracers as f64 * self.t_end;
        let left = (self.max_tracer_time - asked).max(0.0) / (species * self.t_end);
        if left.is_finite() {
            (left.floor() as usize).min(crate::paths::END_LINE_CAP)
        } else {
            0
        }
    }
}
