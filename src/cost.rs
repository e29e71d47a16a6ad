//! What a piece of work will cost, counted before it starts: the loops, samples and tracer time
//! it asks for, the bytes of its recording, and a time from costs measured per unit of work.
//!
//! The counts are exact; the time is an estimate, good to a factor of about two, so that a
//! person knows before a long run whether to wait for it (the CLI prints it for runs over a few
//! seconds and beside every scene's measured time, so the calibration can be checked on any
//! machine). The costs are CPU seconds measured on the reference machine of the README (2 cores,
//! release build), and the wall time divides them among rayon's threads.

use crate::integrate::Settings;
use crate::loops::{Solver, Starts, Sweep};
use crate::paths::Release;
use crate::tracer::Species;

/// CPU seconds of one loop of a bulk tracer (no wave to cross) by an integrator at the default
/// tolerance; measured 2.7e-5 (`stripes period --species bulk --starts 100000`: 1.34 s).
const BULK_LOOP: f64 = 2.7e-5;
/// The same for a small or large tracer, through the wave; measured 6.7e-5 and 6.3e-5.
const WAVE_LOOP: f64 = 6.8e-5;
/// CPU seconds of one closed-form loop (tanh-sinh over its pieces); measured 4.3e-4.
const EXACT_LOOP: f64 = 4.3e-4;
/// The accuracy study's CPU seconds per (configuration, species, start), its tight tolerances,
/// rk4's small steps and the approach starts included; measured 2.8e-4 to 3.6e-4 on the two
/// accuracy scenes.
const STUDY_POINT: f64 = 3.5e-4;
/// CPU seconds of one flow's mixing analysis with the closed form (0.1-0.3 s measured), per
/// species; with an integrator at the default tolerance, per species through the wave (about
/// 19 s of CPU each, `stripes mixing --method dop853-regions`) and for bulk (0.3 s).
const MIXING_FLOW_EXACT: f64 = 0.2;
const MIXING_INTEGRATED_WAVE: f64 = 19.0;
const MIXING_INTEGRATED_BULK: f64 = 0.3;
/// CPU seconds per unit of tracer time (species × tracers × `t̃`) of a release, its two passes
/// included; fitted to 2.2e-5-3.4e-5 on the default scenes' releases.
pub const TRACER_TIME: f64 = 3e-5;
/// Tracers the refinement adds per species and unit of `t_end` at the default resolution,
/// about (1,630, 1,816 and 3,931 rows for bulk, small and large at `t_end = 20`, 30:70); as many
/// more as the resolution is finer, and at most [`Release::refine_cap`].
const REFINED_PER_TIME: f64 = 100.0;
/// CPU seconds per sample of a release and per species and sample time (its two messages);
/// measured about 0.3 µs and 3 µs.
const SAMPLE: f64 = 0.3e-6;
const FRAME: f64 = 3e-6;

/// The work of a run, counted before it starts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Cost {
    /// Closed loops measured (periods, study points, mixing flows count their own).
    pub loops: u64,
    /// Samples recorded (species × tracers × sample times).
    pub samples: u64,
    /// Tracer time a release integrates, species × tracers × `t_end`, its refinement's
    /// expected tracers included.
    pub tracer_time: f64,
    /// Bytes of the recording at most, before its surface (see [`crate::paths::Release::file_needed`]);
    /// for a scene, of every file its `paths.formats` streams.
    pub bytes: u64,
    /// Estimated CPU seconds.
    pub cpu_seconds: f64,
}

impl std::ops::Add for Cost {
    type Output = Cost;
    fn add(self, o: Cost) -> Cost {
        Cost {
            loops: self.loops.saturating_add(o.loops),
            samples: self.samples.saturating_add(o.samples),
            tracer_time: self.tracer_time + o.tracer_time,
            bytes: self.bytes.saturating_add(o.bytes),
            cpu_seconds: self.cpu_seconds + o.cpu_seconds,
        }
    }
}

impl Cost {
    /// The estimated wall time on `threads` threads, seconds.
    pub fn seconds(&self, threads: usize) -> f64 {
        self.cpu_seconds / threads.max(1) as f64
    }
}

/// CPU seconds of one loop of `species` by `solver`.
fn loop_seconds(species: Species, solver: &Solver) -> f64 {
    match solver {
        Solver::Exact { .. } => EXACT_LOOP,
        Solver::Integrate(s) => {
            let base = if species == Species::Bulk {
                BULK_LOOP
            } else {
                WAVE_LOOP
            };
            base * tolerance_factor(s)
        }
    }
}

/// How much more a loop costs than at the default tolerance: steps grow as `rtol^{-1/(p+1)}`
/// for an adaptive method of order `p`, and a fixed step as `1/h` against its default.
fn tolerance_factor(s: &Settings) -> f64 {
    let d = Settings::default();
    let info = s.method.info();
    if info.adaptive() {
        (d.rtol / s.rtol)
            .powf(1.0 / (f64::from(info.order) + 1.0))
            .max(1.0)
    } else {
        (d.step / s.step).max(1.0)
    }
}

impl Sweep {
    /// The work of the sweep: one loop per species and start.
    pub fn cost(&self) -> Cost {
        let per_species = match &self.starts {
            Starts::Even(n) => *n,
            Starts::Given(v) => v.len(),
        } as u64;
        // Every integrated loop of a sweep is checked (`loops::measure_checked`): a second run
        // at a hundredth of the tolerance, about 1.5 times the first's evaluations.
        let check = match self.solver {
            Solver::Exact { .. } => 1.0,
            Solver::Integrate(_) => 2.5,
        };
        let cpu: f64 = self
            .species
            .iter()
            .map(|&sp| per_species as f64 * loop_seconds(sp, &self.solver) * check)
            .sum();
        Cost {
            loops: per_species * self.species.len() as u64,
            cpu_seconds: cpu,
            ..Cost::default()
        }
    }
}

impl crate::study::Plan {
    /// The work of the study: every configuration on every start of every species.
    pub fn cost(&self) -> Cost {
        let points = (self.configs.len() * self.species.len() * self.starts) as u64;
        Cost {
            loops: points,
            cpu_seconds: points as f64 * STUDY_POINT,
            ..Cost::default()
        }
    }
}

impl crate::mixing::Plan {
    /// The work of the analysis: the flow itself and each member of its families.
    pub fn cost(&self) -> Cost {
        let flows = (1 + self.lambdas.len() + self.mixes.len()) as f64;
        let per_flow: f64 = self
            .params
            .species
            .iter()
            .map(|&sp| match self.params.solver {
                Solver::Exact { .. } => MIXING_FLOW_EXACT,
                Solver::Integrate(s) if sp == Species::Bulk => {
                    MIXING_INTEGRATED_BULK * tolerance_factor(&s)
                }
                Solver::Integrate(s) => MIXING_INTEGRATED_WAVE * tolerance_factor(&s),
            })
            .sum();
        Cost {
            cpu_seconds: flows * per_flow,
            ..Cost::default()
        }
    }
}

impl Release {
    /// The work of the release: its tracer time, its samples and their recording.
    pub fn cost(&self) -> Cost {
        let species = self.species.len() as f64;
        let finer = crate::paths::MESH_GAP / self.resolution;
        let refined = (REFINED_PER_TIME * finer * self.t_end).min(self.refine_cap as f64);
        let tracer_time = species * (self.tracers as f64 + refined) * self.t_end;
        let samples = self.total_samples().unwrap_or(u64::MAX);
        let frames = species * self.samples() as f64;
        Cost {
            loops: 0,
            samples,
            tracer_time,
            bytes: self.file_needed().unwrap_or(u64::MAX),
            cpu_seconds: tracer_time * TRACER_TIME * tolerance_factor(&self.settings)
                + samples as f64 * SAMPLE
                + frames * FRAME,
        }
    }
}

impl crate::scenario::Scene {
    /// The work of every block of the scene.
    pub fn cost(&self) -> Cost {
        let mut c = Cost::default();
        if let Some(s) = &self.loops {
            c = c + s.sweep().cost();
        }
        if let Some(s) = &self.study {
            c = c + s.plan().cost();
        }
        if let Some(s) = &self.mixing {
            c = c + s.plan().cost();
        }
        if let Some(s) = &self.paths {
            // The release's cost counts its recording; the files are what `paths.formats`
            // asks for.
            use crate::export::Format;
            let release = s.release();
            let mut paths = release.cost();
            paths.bytes = 0;
            for f in &s.formats {
                let bytes = match f {
                    Format::Mcap => release.file_needed(),
                    Format::Parquet => crate::export::table::bytes_needed(
                        release.species.len() as u64,
                        release.tracers as u64,
                        release.samples() as u64,
                    ),
                    Format::Vtk => crate::export::vtk::bytes_needed(
                        release.species.len() as u64,
                        release.tracers as u64,
                        release.samples() as u64,
                        s.vtk_every as u64,
                    ),
                };
                paths.bytes = paths.bytes.saturating_add(bytes.unwrap_or(u64::MAX));
            }
            c = c + paths;
        }
        c
    }
}
