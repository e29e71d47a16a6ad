//! What a piece of work will cost, counted before it starts: the loops, samples and tracer time
//! it asks for, the bytes of its recording, and a time from costs measured per unit of work.
//!
//! The counts are exact; the time is an estimate, good to a factor of about two, so that a
//! person knows before a long run whether to wait for it (the CLI prints it for runs over a few
//! seconds and beside every scene's measured time, so the calibration can be checked on any
//! machine). The costs are CPU seconds measured on the reference machine of the README (2 cores,
//! release build), and the wall time divides them among rayon's threads. Where a fixed cost
//! does not follow the flow, a [`pilot`] measures a few runs of the work's own kind at it.

pub mod pilot;

use pilot::reference_rate;
pub use pilot::{
    PILOT_MARGIN, PILOT_RUNS, PILOT_TIME, Pilot, StudyFactors, StudyPilot, loop_pilot, path_pilot,
    study_pilot,
};

use crate::integrate::Settings;
use crate::loops::{Solver, Starts, Sweep};
use crate::paths::Release;
use crate::tracer::{Species, Tracer};

/// CPU seconds of one loop of a bulk tracer (no wave to cross) by an integrator at the default
/// tolerance; measured 2.7e-5 (`stripes period --species bulk --starts 100000`: 1.34 s).
const BULK_LOOP: f64 = 2.7e-5;
/// The same for a small or large tracer, through the wave; measured 6.7e-5 and 6.3e-5.
const WAVE_LOOP: f64 = 6.8e-5;
/// CPU seconds of one closed-form loop (tanh-sinh over its pieces); measured 4.3e-4.
const EXACT_LOOP: f64 = 4.3e-4;
/// The accuracy study's CPU seconds at the paper's flow with its default configurations
/// ([`STUDY_CONFIGS`]), per species: per configuration and start of its sweep (the start's
/// closed-form reference included); its approach study whole (every configuration at every
/// approach start, their references and their error bars); and per start of the sweep's error
/// bars (every method's checked loop at `study::BAR_RTOL`). Fitted to studies of one species at
/// 10 and 200 starts, with and without the approach (`scenarios/accuracy-30-70.json` so edited).
/// A cost per configuration and start alone (3.5e-4 s, fitted to the two accuracy scenes) put
/// a study of 10 starts of large grains at 0.2 s; it took 6.8 s of CPU, nearly all of it the
/// approach study, which does not grow with the starts.
fn study_units(species: Species) -> (f64, f64, f64) {
    match species {
        Species::Bulk => (7.3e-5, 0.94, 1.2e-3),
        Species::Small => (8.9e-5, 2.0, 1.05e-3),
        Species::Large => (1.08e-4, 6.7, 5.7e-3),
    }
}
/// Configurations of a study at its defaults (rk4 at its steps, every adaptive method at every
/// rtol): what `study_units` were measured with.
pub const STUDY_CONFIGS: usize = 52;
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

/// CPU seconds per right-hand side of a checked loop in a sweep, its events, checks and
/// bookkeeping included: measured 3.6e-8 to 5.8e-8 (4,000-start sweeps of each species at
/// Λ = 1.5 and 1e4, 30:70, one thread), where a loop's evaluations ran from 1,300 to 110,000.
pub const LOOP_RHS: f64 = 5e-8;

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
    /// Whether a pilot loop ran out its step cap and was counted at the work's own
    /// `max_steps`: the estimate is then an upper bound.
    pub at_most: bool,
    /// Whether a pilot loop ran out its step cap and was counted at the work it did, for a
    /// sample that stands for starts it did not run (a study's): the estimate is then rough,
    /// no bound either way. Seen, counted as an upper bound: "up to 19 s" for a study that ran
    /// past 150 s, and "up to 8.7 min" for one of 45 s.
    pub rough: bool,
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
            at_most: self.at_most || o.at_most,
            rough: self.rough || o.rough,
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
        let cpu: f64 = self
            .species
            .iter()
            .map(|&sp| per_species as f64 * self.checked_loop_seconds(sp))
            .sum();
        Cost {
            loops: per_species * self.species.len() as u64,
            cpu_seconds: cpu,
            ..Cost::default()
        }
    }
}

impl Sweep {
    /// CPU seconds of one loop of `species`, checked as a sweep checks it, at the fixed costs.
    fn checked_loop_seconds(&self, species: Species) -> f64 {
        // Every integrated loop of a sweep is checked (`loops::measure_checked`): a second run
        // at a hundredth of the tolerance, about 1.5 times the first's evaluations.
        let check = match self.solver {
            Solver::Exact { .. } => 1.0,
            Solver::Integrate(_) => 2.5,
        };
        loop_seconds(species, &self.solver) * check
    }

    /// [`Sweep::cost`], with each species' loops costed from a pilot of its own starts where it
    /// ran one ([`loop_pilot`]): `jobs` are the sweep's prepared tracers and starts.
    pub fn cost_with(&self, jobs: &[(Tracer, Vec<f64>)]) -> Cost {
        let pilot = loop_pilot(jobs, &self.solver);
        let mut cost = Cost::default();
        for (tracer, starts) in jobs {
            let n = starts.len() as u64;
            let per_loop = pilot.of(tracer.species()).map_or_else(
                || self.checked_loop_seconds(tracer.species()),
                |rhs| rhs * LOOP_RHS,
            );
            cost = cost
                + Cost {
                    loops: n,
                    cpu_seconds: n as f64 * per_loop,
                    at_most: pilot.capped,
                    ..Cost::default()
                };
        }
        cost
    }
}

impl crate::study::Plan {
    /// The work of the study at the paper's flow: every configuration on every start of every
    /// species, and the approach study when asked for.
    pub fn cost(&self) -> Cost {
        self.cost_with(&StudyPilot::default())
    }

    /// [`Plan::cost`](crate::study::Plan::cost), each species' loops costed at the study's
    /// flow by `pilot` ([`study_pilot`]) where it ran one.
    pub fn cost_with(&self, pilot: &StudyPilot) -> Cost {
        let configs = self.configs.len() as f64;
        // dopri5-regions' configurations at their own factors, the rest at the default
        // method's ([`StudyFactors`]).
        let dopri5_regions = self
            .configs
            .iter()
            .filter(|c| c.method == crate::integrate::Method::Dopri5Regions)
            .count() as f64;
        let others = configs - dopri5_regions;
        let mut cost = Cost::default();
        for &sp in &self.species {
            let (point, approach, bars) = study_units(sp);
            let f = pilot.of(sp).unwrap_or_default();
            // A loop of each configuration, at its method's factor.
            let per_start = others * f.sweep + dopri5_regions * f.sweep_dopri5_regions;
            let sweep = self.starts as f64 * point * per_start;
            let approach = if self.approach {
                approach / STUDY_CONFIGS as f64
                    * f.approach_starts
                    * (others * f.approach + dopri5_regions * f.approach_dopri5_regions)
                    + self.starts as f64 * bars * per_start / configs.max(1.0)
            } else {
                0.0
            };
            cost = cost
                + Cost {
                    loops: (self.configs.len() * self.starts) as u64,
                    cpu_seconds: sweep + approach,
                    rough: f.capped,
                    ..Cost::default()
                };
        }
        cost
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
        let unit = TRACER_TIME * tolerance_factor(&self.settings);
        self.cost_per_unit(|_| unit)
    }

    /// The work of the release, a unit of each species' tracer time costing `unit(species)`.
    fn cost_per_unit(&self, unit: impl Fn(Species) -> f64) -> Cost {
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
            cpu_seconds: tracer_time / species.max(1.0)
                * self.species.iter().map(|&sp| unit(sp)).sum::<f64>()
                + samples as f64 * SAMPLE
                + frames * FRAME,
            at_most: false,
            rough: false,
        }
    }

    /// The release's [`path_pilot`] at `flow`.
    pub fn pilot(&self, flow: &crate::flow::Flow) -> Result<Pilot, crate::wave::WaveError> {
        let wave = crate::tracer::wave_for(&self.species, flow)?;
        let tracers: Vec<Tracer> = self
            .species
            .iter()
            .map(|&sp| Tracer::new(sp, wave, flow.cell()))
            .collect();
        Ok(path_pilot(&tracers, &self.settings, self.t_end))
    }

    /// [`Release::cost`], with each species' tracer time costed at its flow and settings by
    /// `pilot` ([`path_pilot`]) instead of at the paper's flow and tolerance: [`TRACER_TIME`] a
    /// unit, and the right-hand sides a unit takes beyond the paper's flow at [`LOOP_RHS`] each
    /// (most of [`TRACER_TIME`] is not the right-hand sides: at Λ = 1e4 the release of 100
    /// small and 100 large tracers, refined within its budget, took 4.3 s, and `TRACER_TIME`
    /// scaled by the pilot's factors said 15 s; counted so, 4.1 s).
    pub fn cost_with(&self, pilot: &Pilot) -> Cost {
        self.cost_per_unit(|sp| match pilot.of(sp) {
            Some(f) => {
                TRACER_TIME * f.min(1.0) + (f - 1.0).max(0.0) * reference_rate(sp) * LOOP_RHS
            }
            None => TRACER_TIME * tolerance_factor(&self.settings),
        })
    }

    /// The tracer time the release's tracers integrate (its refinement aside), each species'
    /// counted at what a unit of it costs against the paper's flow ([`Pilot::weight`]): the
    /// measure a `paths` block's budget of tracer time holds it to.
    pub fn weighted_tracer_time(&self, pilot: &Pilot) -> f64 {
        let per_species = self.tracers as f64 * self.t_end;
        self.species
            .iter()
            .map(|&sp| per_species * pilot.weight(sp))
            .sum()
    }
}

impl crate::scenario::Scene {
    /// The work of every block of the scene: its loops and its release costed from pilots of
    /// their own flow ([`loop_pilot`], [`path_pilot`]) when the flow has a wave, else (or when
    /// the scene does not resolve) from the fixed costs.
    pub fn cost(&self) -> Cost {
        let mut c = Cost::default();
        let flow = self.flow.resolve().ok();
        if let Some(s) = &self.loops {
            let sweep = s.sweep();
            c = c + match flow.as_ref().map(|f| sweep.prepare(f)) {
                Some(Ok((_, jobs))) => sweep.cost_with(&jobs),
                _ => sweep.cost(),
            };
        }
        if let Some(s) = &self.study {
            let plan = s.plan();
            let wave = flow
                .as_ref()
                .and_then(|f| crate::wave::Wave::solve(f.lambda, f.width, f.small_fraction).ok());
            c = c + match wave {
                Some(w) => {
                    let tracers: Vec<Tracer> = plan
                        .species
                        .iter()
                        .map(|&sp| Tracer::new(sp, Some(w), w.cell))
                        .collect();
                    plan.cost_with(&study_pilot(&tracers, plan.approach))
                }
                None => plan.cost(),
            };
        }
        if let Some(s) = &self.mixing {
            c = c + s.plan().cost();
        }
        if let Some(s) = &self.paths {
            // The release's cost counts its recording; the files are what `paths.formats`
            // asks for.
            use crate::export::Format;
            let mut release = s.release();
            let pilot = flow.as_ref().and_then(|f| release.pilot(f).ok());
            let mut paths = match &pilot {
                Some(p) => {
                    // The refinement as the run caps it, within the budget at this flow.
                    release.refine_cap = s.check_work(&release, p).unwrap_or(release.refine_cap);
                    release.cost_with(p)
                }
                None => release.cost(),
            };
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
