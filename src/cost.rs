//! What a piece of work will cost, counted before it starts: the loops, samples and tracer time
//! it asks for, the bytes of its recording, and a time from costs measured per unit of work.
//!
//! The counts are exact; the time is an estimate, good to a factor of about two, so that a
//! person knows before a long run whether to wait for it (the CLI prints it for runs over a few
//! seconds and beside every scene's measured time, so the calibration can be checked on any
//! machine). The costs are CPU seconds measured on the reference machine of the README (2 cores,
//! release build), and the wall time divides them among rayon's threads.

use crate::integrate::{Goal, Settings, Status};
use crate::loops::{Measure, Solver, Starts, Sweep, measure_checked};
use crate::paths::Release;
use crate::tracer::{Species, Tracer};
use rayon::prelude::*;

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
/// rtol): what [`study_units`] were measured with.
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

/// Runs a pilot takes per species ([`loop_pilot`], [`path_pilot`]): the work of a loop or of a
/// unit of tracer time hangs on Λ, the mix and the tolerance by factors no fixed cost follows.
/// At Λ = 1e4 a checked loop took 47,000 right-hand sides (small grains, 30:70) to 320,000
/// (small grains, 90:10) against 1,300-1,600 at Λ = 1.5, about Λ times 2 to 30 above Λ ≈ 100
/// (2-5 million at 1e6); a release of 100 small and 100 large tracers to `t̃ = 20` took 127 s
/// at Λ = 1e4 where it was estimated (and took) about 1 s at 1.5.
pub const PILOT_RUNS: usize = 8;
/// The tracer time each pilot tracer of a release runs, at most its `t_end`.
pub const PILOT_TIME: f64 = 10.0;
/// The most steps a pilot's run may take (a checked loop at Λ = 1e6 took 150,000-400,000):
/// a pilot loop that reaches it is counted at [`RUNS_PER_LOOP`] times the work's own
/// `max_steps`, an upper bound.
const PILOT_STEPS: u64 = 500_000;
/// The runs a checked loop may make, each of at most `max_steps`: the run, a small loop's second
/// run in its own units, and two checks (the sibling's next to a fan centre). Counting a capped
/// pilot loop at its run alone, "up to" was exceeded twice over (an adversarial round: large
/// grains at Λ = 1e4, 2:998, announced up to 20 s, took 37 s; one loop took 96 M right-hand
/// sides against 24 M counted).
const RUNS_PER_LOOP: f64 = 4.0;
/// Right-hand sides per unit of tracer time of `species` at the paper's flow (Λ = 1.5, 30:70,
/// W = 1.85) at a `paths` block's default settings, as [`path_pilot`] measures them: what
/// [`TRACER_TIME`] was fitted at. At Λ = 1e4 the pilot measures 28 and 126 times these for
/// small and large grains.
fn reference_rate(species: Species) -> f64 {
    match species {
        Species::Bulk => 68.0,
        Species::Small => 128.4,
        Species::Large => 165.5,
    }
}

/// What a pilot measured: per species, the mean right-hand sides of a checked loop
/// ([`loop_pilot`]) or the cost of a unit of tracer time against the paper's flow
/// ([`path_pilot`]); and whether a loop of it reached its step cap and was counted as running
/// out the work's own steps (the estimate is then an upper bound).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pilot {
    pub per_species: Vec<(Species, f64)>,
    pub capped: bool,
}

/// A [`path_pilot`] factor up to this counts as the paper's flow's own cost in a budget: the
/// pilot measures 8 tracers for `t̃ = 10`, which at the paper's flow and a long release's own
/// settings came out up to about 1.3 times the reference.
pub const PILOT_MARGIN: f64 = 2.0;

impl Pilot {
    /// What a unit of `species`' tracer time counts for in a budget: the [`path_pilot`]'s
    /// factor where it is over [`PILOT_MARGIN`], else one.
    pub fn weight(&self, species: Species) -> f64 {
        match self.of(species) {
            Some(f) if f > PILOT_MARGIN => f,
            _ => 1.0,
        }
    }

    /// The pilot's measure for `species`, if it ran one.
    pub fn of(&self, species: Species) -> Option<f64> {
        self.per_species
            .iter()
            .find(|(s, _)| *s == species)
            .map(|(_, v)| *v)
    }
}

/// Settings for a pilot's runs: the work's own, with at most [`PILOT_STEPS`] steps.
fn pilot_settings(s: &Settings) -> Settings {
    Settings {
        max_steps: s.max_steps.min(PILOT_STEPS),
        ..*s
    }
}

/// `PILOT_RUNS` of `starts`, evenly spread (the centres of equal parts).
fn pilot_starts(starts: &[f64]) -> Vec<f64> {
    (0..PILOT_RUNS)
        .map(|i| starts[(2 * i + 1) * starts.len() / (2 * PILOT_RUNS)])
        .collect()
}

/// Mean right-hand sides of a checked loop (its check included) of each job's species, from
/// [`PILOT_RUNS`] of its own starts; only for jobs of more than twice as many starts (a smaller
/// sweep costs little at any flow but the most extreme, and the pilot would double it), and
/// only for an integrator.
pub fn loop_pilot(jobs: &[(Tracer, Vec<f64>)], solver: &Solver) -> Pilot {
    let Solver::Integrate(settings) = solver else {
        return Pilot::default();
    };
    let pilot_settings = pilot_settings(settings);
    let cap = pilot_settings.max_steps;
    let solver = Solver::Integrate(pilot_settings);
    let mut pilot = Pilot::default();
    for (tracer, starts) in jobs {
        if starts.len() <= 2 * PILOT_RUNS {
            continue;
        }
        let runs: Vec<(f64, bool)> = pilot_starts(starts)
            .par_iter()
            .map(|&y0| {
                let r = measure_checked(tracer, y0, &solver, Measure::Period);
                let rhs = (r.rhs_evals + r.check_rhs_evals) as f64;
                // A loop that ran out the pilot's steps, or whose check did: at most the
                // work's own steps for each of its runs, at the rate the pilot's run took them.
                let capped = r.status == Status::MaxSteps
                    || (r.status == Status::Uncertain && r.period_error.is_none());
                if capped && cap < settings.max_steps {
                    let per_step = r.rhs_evals as f64 / r.steps.max(1) as f64;
                    let bound = RUNS_PER_LOOP * settings.max_steps as f64 * per_step;
                    (bound.max(rhs), true)
                } else {
                    (rhs, false)
                }
            })
            .collect();
        pilot.capped |= runs.iter().any(|r| r.1);
        let mean = runs.iter().map(|r| r.0).sum::<f64>() / runs.len() as f64;
        pilot.per_species.push((tracer.species(), mean));
    }
    pilot
}

/// How much a unit of tracer time of each of `tracers` costs at their flow and `settings`,
/// against the paper's flow at the default tolerances: [`PILOT_RUNS`] tracers per species,
/// evenly spread across its domain, each run for [`PILOT_TIME`] (at most `t_end`) as a release
/// runs them, their right-hand sides per unit of time over [`reference_rate`].
pub fn path_pilot(tracers: &[Tracer], settings: &Settings, t_end: f64) -> Pilot {
    // A scene's release is costed, checked and run: the same pilot each time (it is
    // deterministic), made once. Seen: three pilots of 3.4 s each for a release of 1.4 s at
    // Λ = 1e6.
    static MADE: std::sync::Mutex<Vec<(String, Pilot)>> = std::sync::Mutex::new(Vec::new());
    let key = format!(
        "{:?}",
        (
            tracers
                .iter()
                .map(|t| (t.species(), t.wave(), t.cell().width))
                .collect::<Vec<_>>(),
            settings,
            t_end
        )
    );
    if let Ok(made) = MADE.lock()
        && let Some((_, p)) = made.iter().find(|(k, _)| *k == key)
    {
        return p.clone();
    }
    let pilot = run_path_pilot(tracers, settings, t_end);
    if let Ok(mut made) = MADE.lock() {
        if made.len() >= PILOTS_KEPT {
            made.remove(0);
        }
        made.push((key, pilot.clone()));
    }
    pilot
}

/// The most [`path_pilot`]s kept for reuse.
const PILOTS_KEPT: usize = 16;

fn run_path_pilot(tracers: &[Tracer], settings: &Settings, t_end: f64) -> Pilot {
    let settings = pilot_settings(settings);
    let until = PILOT_TIME.min(t_end);
    let mut pilot = Pilot::default();
    for tracer in tracers {
        let runs: Vec<(u64, f64)> = tracer
            .even_starts(PILOT_RUNS)
            .par_iter()
            .map(|&y0| {
                // A run that stopped early (on its step cap, say) measured its rate over the
                // time it reached.
                let t = crate::integrate::trace::<3, 4>(
                    tracer,
                    y0,
                    &settings,
                    Goal::Until(until),
                    None,
                );
                (t.run.stats.rhs_evals, t.run.t)
            })
            .collect();
        let rhs: f64 = runs.iter().map(|r| r.0 as f64).sum();
        let time: f64 = runs.iter().map(|r| r.1).sum();
        let reference = reference_rate(tracer.species());
        let rate = if time > 0.0 {
            rhs / time
        } else {
            rhs / until.max(f64::MIN_POSITIVE)
        };
        pilot.per_species.push((tracer.species(), rate / reference));
    }
    pilot
}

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
        let mut cost = Cost::default();
        for &sp in &self.species {
            let (point, approach, bars) = study_units(sp);
            let f = pilot.of(sp).unwrap_or_default();
            let sweep = configs * self.starts as f64 * point * f.sweep;
            let approach = if self.approach {
                approach * configs / STUDY_CONFIGS as f64 * f.approach * f.approach_starts
                    + self.starts as f64 * bars * f.sweep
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

/// What a study's loops of one species cost at its flow against the paper's ([`study_pilot`]):
/// the right-hand sides of a loop from its sweep's starts and from its approach starts, each
/// over the same at the paper's flow, and its approach starts over the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyFactors {
    pub sweep: f64,
    pub approach: f64,
    pub approach_starts: f64,
    /// A pilot loop ran out its steps: the factors are then rough (see [`Cost::rough`]).
    pub capped: bool,
}

impl Default for StudyFactors {
    fn default() -> Self {
        StudyFactors {
            sweep: 1.0,
            approach: 1.0,
            approach_starts: 1.0,
            capped: false,
        }
    }
}

/// A study's [`StudyFactors`], per species.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StudyPilot {
    pub per_species: Vec<(Species, StudyFactors)>,
}

impl StudyPilot {
    /// The factors of `species`, if the pilot ran it.
    pub fn of(&self, species: Species) -> Option<StudyFactors> {
        self.per_species
            .iter()
            .find(|(s, _)| *s == species)
            .map(|(_, f)| *f)
    }
}

/// The geometric mean of the right-hand sides of a loop at the default settings (at most
/// [`PILOT_STEPS`] steps) from [`PILOT_RUNS`] of the tracer's even starts and, if `approach`,
/// as many of its approach starts (one from each of as many equal parts of their list, which runs over every point and distances from 1e-1 to
/// 1e-12); and whether one ran out its steps. Only starts the closed form reaches are taken, as
/// the study runs no other: one it skips ran out 500,000 steps in a pilot at 50:50, which put a
/// 5 s study at "up to 2.3 min".
fn study_sample(tracer: &Tracer, approach: bool) -> (f64, f64, bool) {
    let settings = pilot_settings(&Settings::default());
    let mean = |starts: &[f64]| -> (f64, bool) {
        if starts.is_empty() {
            return (0.0, false);
        }
        let runs: Vec<(u64, bool)> = starts
            .par_iter()
            .map(|&y0| {
                let r = crate::loops::measure(tracer, y0, &settings);
                (r.rhs_evals, r.status == Status::MaxSteps)
            })
            .collect();
        // The geometric mean: a loop's work spreads over starts by factors of a thousand (at
        // Λ = 1e4, 423 to 4 million right-hand sides among eight approach starts), and the
        // study's looser configurations spread it less. The arithmetic mean of the sample put
        // that study at 4.8 min; it took 16 s, as the geometric means' ratios (9.5 and 3.4
        // there, against 11 and 6 measured with and without the approach) say, within two.
        let worked: Vec<f64> = runs
            .iter()
            .filter(|r| r.0 > 0)
            .map(|r| (r.0 as f64).ln())
            .collect();
        let rhs = if worked.is_empty() {
            0.0
        } else {
            (worked.iter().sum::<f64>() / worked.len() as f64).exp()
        };
        (rhs, runs.iter().any(|r| r.1))
    };
    let all: Vec<f64> = if approach {
        crate::study::approach_starts(tracer)
            .iter()
            .map(|a| a.y0)
            .collect()
    } else {
        Vec::new()
    };
    let reached = |y0: &f64| crate::reference::exact_loop(tracer, *y0).is_ok();
    let parts = PILOT_RUNS.min(all.len());
    let approach: Vec<f64> = (0..parts)
        .into_par_iter()
        .filter_map(|i| {
            // From the middle of the part outwards.
            let (a, b) = (i * all.len() / parts, (i + 1) * all.len() / parts);
            let mid = (a + b) / 2;
            (0..b - a)
                .map(|j| {
                    if j % 2 == 0 {
                        mid + j / 2
                    } else {
                        mid - j.div_ceil(2)
                    }
                })
                .filter(|&k| (a..b).contains(&k))
                .map(|k| all[k])
                .find(reached)
        })
        .collect();
    let even: Vec<f64> = tracer
        .even_starts(PILOT_RUNS)
        .into_iter()
        .filter(reached)
        .collect();
    let (sweep, c1) = mean(&even);
    let (near, c2) = mean(&approach);
    (sweep, near, c1 || c2)
}

/// How much a study's loops cost at its flow (`tracers`, one per species) against the paper's
/// flow (Λ = 1.5, W = 1.85, 30:70), where [`study_units`] were measured: [`study_sample`] at
/// both, per species. At Λ = 1e4 a study of 10 small-grain starts took 21 s of CPU against
/// 2 s at 1.5, all but 0.3 s of it the approach study.
pub fn study_pilot(tracers: &[Tracer], approach: bool) -> StudyPilot {
    // Per species: its samples' means at the paper's flow and its approach starts there.
    type Paper = (Species, (f64, f64, usize));
    static PAPER: std::sync::Mutex<Vec<Paper>> = std::sync::Mutex::new(Vec::new());
    let mut pilot = StudyPilot::default();
    let Ok(paper_wave) = crate::wave::Wave::solve(1.5, 1.85, 0.7) else {
        return pilot;
    };
    for tracer in tracers {
        let sp = tracer.species();
        let known = PAPER
            .lock()
            .ok()
            .and_then(|p| p.iter().find(|(s, _)| *s == sp).map(|(_, v)| *v));
        let (paper_sweep, paper_near, paper_n) = known.unwrap_or_else(|| {
            let t = Tracer::new(sp, Some(paper_wave), paper_wave.cell);
            // Both samples, once: the paper's side does not hang on the study.
            let (a, b, _) = study_sample(&t, true);
            let v = (a, b, crate::study::approach_starts(&t).len());
            if let Ok(mut p) = PAPER.lock() {
                p.push((sp, v));
            }
            v
        });
        let (sweep, near, capped) = study_sample(tracer, approach);
        let n = crate::study::approach_starts(tracer).len();
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 1.0 };
        pilot.per_species.push((
            sp,
            StudyFactors {
                sweep: ratio(sweep, paper_sweep),
                approach: ratio(near, paper_near),
                approach_starts: ratio(n as f64, paper_n as f64),
                capped,
            },
        ));
    }
    pilot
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
