//! The accuracy-cost study: every method at a ladder of tolerances (rk4 at a ladder of steps),
//! over a sweep of starts per species, against the exact reference periods of `reference`.

use crate::flow::Flow;
use crate::integrate::{Method, Settings, Status};
use crate::loops::{LoopResult, measure};
use crate::observe::Observer;
use crate::reference::exact_loop;
use crate::tracer::{Species, Tracer};
use crate::wave::{Wave, WaveError};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// What a study runs: for each species, `starts` evenly spaced starts under every configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub species: Vec<Species>,
    pub starts: usize,
    /// Every (method, settings) pair, in the order of the charts.
    pub configs: Vec<Settings>,
    /// Starts closer than this to a singular or zero point are left out of the bars.
    pub singular_margin: f64,
    /// Also run every configuration on starts approaching the singular and grazing points
    /// ([`approach_starts`]).
    pub approach: bool,
}

/// The error above which a start counts as a failure: 100 times `rtol` for the adaptive methods.
/// rk4 promises no tolerance, and stepping blindly across the shocks it is only first order on
/// small and large tracers, so any `h⁴` scale would condemn every start; it fails instead where
/// its error exceeds 10 times its own median over the sweep, which shows where it breaks down.
pub fn failure_threshold(s: &Settings, median_error: Option<f64>) -> f64 {
    if s.method.is_fixed_step() {
        10.0 * median_error.unwrap_or(f64::INFINITY)
    } else {
        100.0 * s.rtol
    }
}

/// One start under one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    pub y0: f64,
    pub reference: f64,
    pub period: Option<f64>,
    pub rel_error: Option<f64>,
    pub status: Status,
    /// Why the status is not `ok` (see [`LoopResult::reason`]).
    pub reason: Option<String>,
    pub rhs_evals: u64,
    pub micros: f64,
    /// Status not ok, or error above the row's [`failure_threshold`].
    pub failed: bool,
    /// Within the singular margin of a singular or zero point.
    pub near_singular: bool,
}

/// One configuration over one species' sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub species: Species,
    pub method: Method,
    /// `rtol`, or the step for rk4.
    pub tolerance: f64,
    /// See [`failure_threshold`].
    pub failure_threshold: f64,
    pub starts: usize,
    pub ok: usize,
    pub failures: usize,
    pub median_rel_error: Option<f64>,
    pub max_rel_error: Option<f64>,
    /// Maximum over ok starts away from singular points.
    pub max_rel_error_regular: Option<f64>,
    pub mean_rhs_evals: f64,
    pub mean_micros: f64,
    pub points: Vec<Point>,
}

/// The cost of stepping blindly: mean RHS evaluations per loop and maximum relative error away
/// from singular points, of plain dop853 and of dop853-regions at the same tolerance.
#[derive(Debug, Clone, Serialize)]
pub struct PlainVsRegions {
    pub species: Species,
    pub plain_evals: f64,
    pub plain_max_error: Option<f64>,
    pub regions_evals: f64,
    pub regions_max_error: Option<f64>,
}

/// The accuracy and cost targets the study must meet (written as `bars.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Targets {
    /// Per species: the maximum relative error of dop853-regions at rtol 1e-12 away from singular
    /// points (must be <= 1e-10).
    pub dop853_regions_max_error_at_1e_12: Vec<(Species, Option<f64>)>,
    /// Per species: mean RHS evaluations of dop853-regions at rtol 1e-12 over bulk's (must be <= 1.5).
    /// `None` where either sweep has no start with a reference: a bar met on no data is not met.
    pub eval_ratio_to_bulk_at_1e_12: Vec<(Species, Option<f64>)>,
    /// Per species at rtol 1e-12: plain dop853 against dop853-regions.
    pub plain_vs_regions_at_1e_12: Vec<PlainVsRegions>,
    pub wall_seconds: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct StudyData {
    pub lambda: f64,
    pub width: f64,
    pub small_fraction: f64,
    pub wave: Wave,
    pub singular_points: Vec<(Species, Vec<f64>)>,
    pub rows: Vec<Row>,
    pub bars: Option<Targets>,
    /// Every configuration at every approach start with a reference, when asked for.
    pub approach: Vec<ApproachPoint>,
    /// Every method's error bar against its true error at [`BAR_RTOL`], on the approach starts
    /// and the sweep, when the approach study is asked for.
    pub error_bars: Vec<BarPoint>,
}

/// The tolerance at which the study checks every method's error bar (rk4: its default step).
pub const BAR_RTOL: f64 = 1e-10;

/// One method's checked loop ([`crate::loops::measure_checked`]) against the closed form.
#[derive(Debug, Clone, Serialize)]
pub struct BarPoint {
    pub species: Species,
    pub method: Method,
    /// `approach` or `sweep`.
    pub starts: &'static str,
    pub y0: f64,
    pub reference: f64,
    pub period: Option<f64>,
    /// `|period − reference|`.
    pub error: Option<f64>,
    pub period_error: Option<f64>,
    pub status: Status,
}

impl BarPoint {
    /// `ok`, but off by more than its bar.
    pub fn outside(&self) -> bool {
        self.status == Status::Ok
            && matches!((self.error, self.period_error), (Some(e), Some(b)) if e.is_nan() || e > b)
    }
}

/// Per method: `ok` results, how many of them lie outside their bar, and the median of
/// bar / error (the error floored at 100 ulp of the period).
pub fn bar_shares(points: &[BarPoint]) -> Vec<(Method, usize, usize, Option<f64>)> {
    Method::ALL
        .into_iter()
        .filter_map(|m| {
            let ok: Vec<_> = points
                .iter()
                .filter(|p| p.method == m && p.status == Status::Ok)
                .collect();
            if ok.is_empty() {
                return None;
            }
            let ratio = median(
                ok.iter()
                    .filter_map(|p| {
                        let floor = 100.0 * f64::EPSILON * p.reference;
                        Some(p.period_error? / p.error?.max(floor))
                    })
                    .collect(),
            );
            Some((
                m,
                ok.len(),
                ok.iter().filter(|p| p.outside()).count(),
                ratio,
            ))
        })
        .collect()
}

/// Every method, checked, on `starts` (with their references).
fn run_error_bars(tracer: &Tracer, starts: &[(&'static str, f64, f64)]) -> Vec<BarPoint> {
    let sp = tracer.species();
    let mut out = Vec::new();
    for method in Method::ALL {
        let settings = Settings {
            method,
            rtol: BAR_RTOL,
            ..Settings::default()
        };
        let solver = crate::loops::Solver::Integrate(settings);
        out.par_extend(starts.par_iter().map(|&(kind, y0, reference)| {
            let r =
                crate::loops::measure_checked(tracer, y0, &solver, crate::loops::Measure::Period);
            BarPoint {
                species: sp,
                method,
                starts: kind,
                y0,
                reference,
                period: r.period,
                error: r.period.map(|p| (p - reference).abs()),
                period_error: r.period_error,
                status: r.status,
            }
        }));
    }
    out
}

/// Distances from a singular or grazing point at which the approach study starts loops.
pub const APPROACH_DISTANCES: [f64; 12] = [
    1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12,
];

/// A start of the approach study: `y0 = at + side·distance`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ApproachStart {
    /// Which point: `wall-0`, `wall-W`, `A`, `C`, `W-A`, `W-C`, `centre`.
    pub point: &'static str,
    pub at: f64,
    pub side: f64,
    pub distance: f64,
    pub y0: f64,
}

/// The points of a tracer's domain where periods are singular or loops graze the wave (README,
/// "Where methods fail"): the walls, the fan centres A and C, and their mirrors `W - ξ_A`,
/// `W - ξ_C`, one of which is the core's edge whenever the core exists. Bulk loops have the
/// walls and the centre.
pub fn approach_points(tracer: &Tracer) -> Vec<(&'static str, f64)> {
    let width = tracer.cell().width;
    let (lo, hi) = tracer.domain();
    let all: Vec<(&'static str, f64)> = match tracer.wave() {
        None => vec![("wall-0", 0.0), ("centre", 0.5 * width), ("wall-W", width)],
        Some(w) => vec![
            ("wall-0", 0.0),
            ("A", w.xi_a),
            ("C", w.xi_c),
            ("W-A", width - w.xi_a),
            ("W-C", width - w.xi_c),
            ("wall-W", width),
        ],
    };
    all.into_iter()
        .filter(|(_, x)| *x >= lo && *x <= hi)
        .collect()
}

/// Starts at every [`APPROACH_DISTANCES`] on each side of each approach point that lies inside
/// the domain (and rounds to a start other than the point itself).
pub fn approach_starts(tracer: &Tracer) -> Vec<ApproachStart> {
    let (lo, hi) = tracer.domain();
    let mut out = Vec::new();
    for (point, at) in approach_points(tracer) {
        for distance in APPROACH_DISTANCES {
            for side in [-1.0, 1.0] {
                let y0 = at + side * distance;
                if y0 > lo && y0 < hi && y0 != at {
                    out.push(ApproachStart {
                        point,
                        at,
                        side,
                        distance,
                        y0,
                    });
                }
            }
        }
    }
    out
}

/// One configuration at one approach start.
#[derive(Debug, Clone, Serialize)]
pub struct ApproachPoint {
    pub species: Species,
    pub method: Method,
    /// `rtol`, or the step for rk4.
    pub tolerance: f64,
    pub start: ApproachStart,
    pub reference: f64,
    pub period: Option<f64>,
    pub rel_error: Option<f64>,
    pub status: Status,
    /// Why the status is not `ok` (see [`LoopResult::reason`]).
    pub reason: Option<String>,
    /// The relative error an `ok` result may have: `10⁴ rtol` (rk4: its row's failure
    /// threshold), and never less than `100 ulp(y0)/distance`, the conditioning of the
    /// period in its start.
    pub allowed: f64,
    /// `ok`, but off by more than allowed.
    pub silently_wrong: bool,
}

/// The allowance of [`ApproachPoint::allowed`].
pub fn approach_allowance(settings: &Settings, row_threshold: f64, start: &ApproachStart) -> f64 {
    let ulp = start.y0.abs().max(f64::MIN_POSITIVE) * f64::EPSILON;
    let by_tolerance = if settings.method.is_fixed_step() {
        row_threshold
    } else {
        1e4 * settings.rtol
    };
    by_tolerance.max(100.0 * ulp / start.distance)
}

/// Points where periods blow up or vanish (figure 15; see the README, "Tracers and loop periods").
pub fn singular_points(species: Species, w: &Wave) -> Vec<f64> {
    match species {
        Species::Bulk => vec![0.0, w.width],
        Species::Small => vec![0.0, w.xi_a, w.xi_c],
        Species::Large => vec![w.xi_a, w.xi_c, w.width],
    }
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

fn max(v: impl Iterator<Item = f64>) -> Option<f64> {
    v.fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
}

/// Runs the study. Work is counted in loops on the observer.
pub fn run(plan: &Plan, flow: &Flow, observer: &dyn Observer) -> Result<StudyData, WaveError> {
    let start = Instant::now();
    let Flow {
        lambda,
        width,
        small_fraction,
    } = *flow;
    let wave = Wave::solve(lambda, width, small_fraction)?;
    let spec = plan;
    let configs = &plan.configs;
    let total = (spec.species.len() * spec.starts * (configs.len() + 1)) as u64;
    observer.begin("study", total);
    let mut rows = Vec::new();
    let mut singular = Vec::new();
    let mut approach = Vec::new();
    let mut error_bars = Vec::new();
    for &sp in &spec.species {
        let tracer = Tracer::new(sp, Some(wave), wave.cell);
        let starts = tracer.even_starts(spec.starts);
        let sing = singular_points(sp, &wave);
        let references: Vec<Option<f64>> = starts
            .par_iter()
            .map(|&y0| {
                let r = exact_loop(&tracer, y0).ok().map(|e| e.period);
                observer.advance(1);
                r
            })
            .collect();
        for settings in configs {
            let mut points: Vec<Point> = starts
                .par_iter()
                .zip(&references)
                .filter_map(|(&y0, reference)| {
                    let reference = (*reference)?;
                    let t0 = Instant::now();
                    let r: LoopResult = measure(&tracer, y0, settings);
                    let micros = t0.elapsed().as_secs_f64() * 1e6;
                    observer.advance(1);
                    let rel_error = r.period.map(|p| (p - reference).abs() / reference);
                    Some(Point {
                        y0,
                        reference,
                        period: r.period,
                        rel_error,
                        status: r.status,
                        reason: r.reason,
                        rhs_evals: r.rhs_evals,
                        micros,
                        failed: r.status != Status::Ok,
                        near_singular: sing.iter().any(|s| (y0 - s).abs() < spec.singular_margin),
                    })
                })
                .collect();
            let errors: Vec<f64> = points.iter().filter_map(|p| p.rel_error).collect();
            let median_rel_error = median(errors.clone());
            let threshold = failure_threshold(settings, median_rel_error);
            for p in &mut points {
                p.failed |= p.rel_error.is_some_and(|e| e > threshold);
            }
            let n = points.len().max(1) as f64;
            rows.push(Row {
                species: sp,
                method: settings.method,
                tolerance: if settings.method.is_fixed_step() {
                    settings.step
                } else {
                    settings.rtol
                },
                failure_threshold: threshold,
                starts: points.len(),
                ok: points.iter().filter(|p| p.status == Status::Ok).count(),
                failures: points.iter().filter(|p| p.failed).count(),
                median_rel_error,
                max_rel_error: max(errors.iter().copied()),
                max_rel_error_regular: max(points
                    .iter()
                    .filter(|p| !p.near_singular)
                    .filter_map(|p| p.rel_error)),
                mean_rhs_evals: points.iter().map(|p| p.rhs_evals as f64).sum::<f64>() / n,
                mean_micros: points.iter().map(|p| p.micros).sum::<f64>() / n,
                points,
            });
        }
        if plan.approach {
            approach.extend(run_approach(&tracer, configs, &rows));
            let mut bar_starts: Vec<(&'static str, f64, f64)> = approach_starts(&tracer)
                .into_par_iter()
                .filter_map(|a| {
                    exact_loop(&tracer, a.y0)
                        .ok()
                        .map(|e| ("approach", a.y0, e.period))
                })
                .collect();
            bar_starts.extend(
                starts
                    .iter()
                    .zip(&references)
                    .filter_map(|(&y0, r)| r.map(|r| ("sweep", y0, r))),
            );
            error_bars.extend(run_error_bars(&tracer, &bar_starts));
        }
        singular.push((sp, sing));
    }
    observer.end();
    let wall = start.elapsed().as_secs_f64();
    let bars = targets(&rows, wall);
    Ok(StudyData {
        lambda,
        width,
        small_fraction,
        wave,
        singular_points: singular,
        rows,
        bars,
        approach,
        error_bars,
    })
}

/// The most steps an approach run may take before it counts as `max-steps`: a twentieth of a
/// loop's default. Since the closed form reaches loops through the wave from `1e-12` of the
/// cell off a wall, and from as close to C (small grains) and A (large), the study runs them
/// too; at loose tolerances the region methods' runs there cross and recross a boundary until
/// they stop on the default two million steps (`max-steps` at rtol 1e-3, small grains `1e-9`
/// off the wall, 30:70: 571,000 crossings, 62 million right-hand sides, 9-19 s), which made
/// each accuracy study take 400 s; with this budget, 30 s. The loops that do close there take
/// up to about 200,000 steps (dop853-regions, `1e-12 W`, rtol 1e-12) and count as `max-steps`
/// here: dop853-regions' flagged share over every tolerance at 30:70 is 11.3 % with the budget
/// against 9.9 % without.
const APPROACH_MAX_STEPS: u64 = 100_000;

/// Every configuration at every approach start of `tracer` that the exact reference answers.
fn run_approach(tracer: &Tracer, configs: &[Settings], rows: &[Row]) -> Vec<ApproachPoint> {
    let sp = tracer.species();
    let starts: Vec<(ApproachStart, f64)> = approach_starts(tracer)
        .into_par_iter()
        .filter_map(|a| exact_loop(tracer, a.y0).ok().map(|e| (a, e.period)))
        .collect();
    let mut out = Vec::new();
    for settings in configs {
        let tolerance = if settings.method.is_fixed_step() {
            settings.step
        } else {
            settings.rtol
        };
        let threshold = rows
            .iter()
            .find(|r| r.species == sp && r.method == settings.method && r.tolerance == tolerance)
            .map_or(f64::INFINITY, |r| r.failure_threshold);
        let settings = &Settings {
            max_steps: settings.max_steps.min(APPROACH_MAX_STEPS),
            ..*settings
        };
        out.par_extend(starts.par_iter().map(|(a, reference)| {
            let r = measure(tracer, a.y0, settings);
            let rel_error = r.period.map(|p| (p - reference).abs() / reference);
            let allowed = approach_allowance(settings, threshold, a);
            ApproachPoint {
                species: sp,
                method: settings.method,
                tolerance,
                start: *a,
                reference: *reference,
                period: r.period,
                rel_error,
                status: r.status,
                reason: r.reason,
                allowed,
                silently_wrong: rel_error.is_some_and(|e| e.is_nan() || e > allowed),
            }
        }));
    }
    out
}

/// Per method, the share of its approach results that are `ok` but off by more than allowed,
/// and the share flagged (not `ok`).
pub fn approach_shares(points: &[ApproachPoint]) -> Vec<(Method, f64, f64, usize)> {
    Method::ALL
        .into_iter()
        .filter_map(|m| {
            let ps: Vec<_> = points.iter().filter(|p| p.method == m).collect();
            if ps.is_empty() {
                return None;
            }
            let n = ps.len() as f64;
            let silent = ps.iter().filter(|p| p.silently_wrong).count() as f64 / n;
            let flagged = ps.iter().filter(|p| p.status != Status::Ok).count() as f64 / n;
            Some((m, silent, flagged, ps.len()))
        })
        .collect()
}

fn targets(rows: &[Row], wall_seconds: f64) -> Option<Targets> {
    let at = |sp: Species, m: Method| {
        rows.iter()
            .find(|r| r.species == sp && r.method == m && (r.tolerance - 1e-12).abs() < 1e-20)
    };
    let bulk = at(Species::Bulk, Method::Dop853Regions)?;
    let mut e = Vec::new();
    let mut ratio = Vec::new();
    let mut plain = Vec::new();
    for sp in Species::ALL {
        let Some(r) = at(sp, Method::Dop853Regions) else {
            continue;
        };
        e.push((sp, r.max_rel_error_regular));
        let measured = r.starts > 0 && bulk.starts > 0;
        ratio.push((sp, measured.then(|| r.mean_rhs_evals / bulk.mean_rhs_evals)));
        if let Some(p) = at(sp, Method::Dop853) {
            plain.push(PlainVsRegions {
                species: sp,
                plain_evals: p.mean_rhs_evals,
                plain_max_error: p.max_rel_error_regular,
                regions_evals: r.mean_rhs_evals,
                regions_max_error: r.max_rel_error_regular,
            });
        }
    }
    Some(Targets {
        dop853_regions_max_error_at_1e_12: e,
        eval_ratio_to_bulk_at_1e_12: ratio,
        plain_vs_regions_at_1e_12: plain,
        wall_seconds,
    })
}
