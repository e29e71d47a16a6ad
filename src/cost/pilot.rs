//! Pilots: a few runs of a piece of work's own kind at its own flow, measured against the
//! paper's flow, for the estimates and budgets of [`super`] where a fixed cost does not follow
//! the flow (Λ, the mix, the tolerance).

use crate::integrate::{Goal, Method, Settings, Status};
use crate::loops::{Measure, Solver, measure_checked};
use crate::tracer::{Species, Tracer};
use rayon::prelude::*;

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
/// [`super::TRACER_TIME`] was fitted at. At Λ = 1e4 the pilot measures 28 and 126 times these for
/// small and large grains.
pub(super) fn reference_rate(species: Species) -> f64 {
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
/// runs them, their right-hand sides per unit of time over `reference_rate`.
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

/// What a study's loops of one species cost at its flow against the paper's ([`study_pilot`]):
/// the right-hand sides of a loop from its sweep's starts and from its approach starts, each
/// over the same at the paper's flow, and its approach starts over the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyFactors {
    pub sweep: f64,
    pub approach: f64,
    pub approach_starts: f64,
    /// The same two for the study's `dopri5-regions` configurations, which take the fans'
    /// steps differently (`integrate::fan_cap`): at Λ = 1e6, 90:10, its loops cost about
    /// 7,000 times the paper's where `dop853-regions`' cost 6 times, and a pilot of the default
    /// method alone put a study at a 230th of its work.
    pub sweep_dopri5_regions: f64,
    pub approach_dopri5_regions: f64,
    /// A pilot loop ran out its steps: the factors are then rough (see [`super::Cost::rough`]).
    pub capped: bool,
}

impl Default for StudyFactors {
    fn default() -> Self {
        StudyFactors {
            sweep: 1.0,
            approach: 1.0,
            approach_starts: 1.0,
            sweep_dopri5_regions: 1.0,
            approach_dopri5_regions: 1.0,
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

/// The starts a study's pilot runs on one tracer ([`study_starts`]).
struct StudyStarts {
    even: Vec<f64>,
    approach: Vec<f64>,
    /// How many approach starts the tracer has.
    of_approach: usize,
}

/// [`PILOT_RUNS`] of the tracer's even starts and, if `approach`, as many of its approach
/// starts (one from each of as many equal parts of their list, which runs over every point and
/// distances from 1e-1 to 1e-12). Only starts the closed form reaches are taken, as the study
/// runs no other: one it skips ran out 500,000 steps in a pilot at 50:50, which put a 5 s study
/// at "up to 2.3 min".
fn study_starts(tracer: &Tracer, approach: bool) -> StudyStarts {
    let all: Vec<f64> = crate::study::approach_starts(tracer)
        .iter()
        .map(|a| a.y0)
        .collect();
    let reached = |y0: &f64| crate::reference::exact_loop(tracer, *y0).is_ok();
    let parts = if approach {
        PILOT_RUNS.min(all.len())
    } else {
        0
    };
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
    StudyStarts {
        even,
        approach,
        of_approach: all.len(),
    }
}

/// The geometric mean of the right-hand sides of a loop by `method` at the default settings
/// (at most [`PILOT_STEPS`] steps) from the even starts and from the approach starts of
/// `starts`, and whether one ran out its steps.
fn study_sample(tracer: &Tracer, starts: &StudyStarts, method: Method) -> (f64, f64, bool) {
    let settings = pilot_settings(&Settings {
        method,
        ..Settings::default()
    });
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
    let (sweep, c1) = mean(&starts.even);
    let (near, c2) = mean(&starts.approach);
    (sweep, near, c1 || c2)
}

/// How much a study's loops cost at its flow (`tracers`, one per species) against the paper's
/// flow (Λ = 1.5, W = 1.85, 30:70), where `super::study_units` were measured:
/// `study_sample` at both, per species. At Λ = 1e4 a study of 10 small-grain starts took 21 s of CPU against
/// 2 s at 1.5, all but 0.3 s of it the approach study.
pub fn study_pilot(tracers: &[Tracer], approach: bool) -> StudyPilot {
    // Per species and method: its samples' means at the paper's flow and its approach starts
    // there.
    type Paper = ((Species, Method), (f64, f64, usize));
    static PAPER: std::sync::Mutex<Vec<Paper>> = std::sync::Mutex::new(Vec::new());
    let mut pilot = StudyPilot::default();
    let Ok(paper_wave) = crate::wave::Wave::solve(1.5, 1.85, 0.7) else {
        return pilot;
    };
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 1.0 };
    for tracer in tracers {
        let sp = tracer.species();
        let starts = study_starts(tracer, approach);
        let paper = Tracer::new(sp, Some(paper_wave), paper_wave.cell);
        // The paper's starts, chosen once for both methods, and only if either is not known.
        let mut paper_starts = None;
        // The factors of `method` ([`StudyFactors`]): its sweep, its approach, the approach
        // starts, and whether a pilot loop ran out its steps.
        let mut factors = |method: Method| {
            let key = (sp, method);
            let known = PAPER
                .lock()
                .ok()
                .and_then(|p| p.iter().find(|(k, _)| *k == key).map(|(_, v)| *v));
            let (paper_sweep, paper_near, paper_n) = known.unwrap_or_else(|| {
                // Both samples, once: the paper's side does not hang on the study.
                let s = paper_starts.get_or_insert_with(|| study_starts(&paper, true));
                let (a, b, _) = study_sample(&paper, s, method);
                let v = (a, b, s.of_approach);
                if let Ok(mut p) = PAPER.lock() {
                    p.push((key, v));
                }
                v
            });
            let (sweep, near, capped) = study_sample(tracer, &starts, method);
            (
                ratio(sweep, paper_sweep),
                ratio(near, paper_near),
                ratio(starts.of_approach as f64, paper_n as f64),
                capped,
            )
        };
        let (sweep, approach, approach_starts, c1) = factors(Method::Dop853Regions);
        let (sweep5, approach5, _, c2) = factors(Method::Dopri5Regions);
        pilot.per_species.push((
            sp,
            StudyFactors {
                sweep,
                approach,
                approach_starts,
                sweep_dopri5_regions: sweep5,
                approach_dopri5_regions: approach5,
                capped: c1 || c2,
            },
        ));
    }
    pilot
}
