//! The accuracy-cost study: every method at a ladder of tolerances (rk4 at a ladder of steps),
//! over a sweep of starts per species, against the exact reference periods of `reference`.

use crate::integrate::{Method, Settings, Status};
use crate::loops::{LoopResult, even_starts, measure};
use crate::observe::Observer;
use crate::reference::exact_loop;
use crate::scenario::SceneError;
use crate::tracer::{Field, Species};
use crate::wave::Wave;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The `study` block of a scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Default all three.
    #[serde(default = "all_species")]
    pub species: Vec<Species>,
    /// Evenly spaced starts per species, 10 to 10,000. Default 200.
    #[serde(default = "default_starts")]
    pub starts: usize,
    /// rk4's fixed steps, each in (0, 1]; at least one. Default 0.2 down to 0.001 (8 steps).
    #[serde(default = "default_steps")]
    pub rk4_steps: Vec<f64>,
    /// Relative tolerances of the adaptive methods, each in (0, 1); `atol = rtol / 100`.
    /// Default 1e-3 down to 1e-13 (11 values).
    #[serde(default = "default_rtols")]
    pub rtols: Vec<f64>,
    /// Default every integrator.
    #[serde(default = "default_methods")]
    pub methods: Vec<Method>,
    /// Starts closer than this to a singular or zero point are left out of the bars. Default 1e-3.
    #[serde(default = "default_margin")]
    pub singular_margin: f64,
}

fn all_species() -> Vec<Species> {
    Species::ALL.to_vec()
}
fn default_starts() -> usize {
    200
}
fn default_steps() -> Vec<f64> {
    vec![0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001]
}
fn default_rtols() -> Vec<f64> {
    (3..=13).map(|k| 10f64.powi(-k)).collect()
}
fn default_methods() -> Vec<Method> {
    Method::INTEGRATORS.to_vec()
}
fn default_margin() -> f64 {
    1e-3
}

impl StudySpec {
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.species.is_empty() {
            return Err(SceneError::new(
                "study.species",
                "[]",
                "must name at least one species",
            ));
        }
        if !(10..=10_000).contains(&self.starts) {
            return Err(SceneError::new(
                "study.starts",
                self.starts,
                "must be 10 to 10000",
            ));
        }
        if self.methods.is_empty() || self.methods.contains(&Method::Exact) {
            return Err(SceneError::new(
                "study.methods",
                format!(
                    "{:?}",
                    self.methods.iter().map(|m| m.name()).collect::<Vec<_>>()
                ),
                "must name at least one integrator (exact is the reference)",
            ));
        }
        if self.methods.contains(&Method::Rk4) && self.rk4_steps.is_empty() {
            return Err(SceneError::new(
                "study.rk4_steps",
                "[]",
                "must hold at least one step",
            ));
        }
        for (i, h) in self.rk4_steps.iter().enumerate() {
            if !(h.is_finite() && *h > 0.0 && *h <= 1.0) {
                return Err(SceneError::new(
                    format!("study.rk4_steps[{i}]"),
                    h,
                    "must lie in (0, 1]",
                ));
            }
        }
        if self.methods.iter().any(|m| !m.is_fixed_step()) && self.rtols.is_empty() {
            return Err(SceneError::new(
                "study.rtols",
                "[]",
                "must hold at least one tolerance",
            ));
        }
        for (i, r) in self.rtols.iter().enumerate() {
            if !(r.is_finite() && *r > 0.0 && *r < 1.0) {
                return Err(SceneError::new(
                    format!("study.rtols[{i}]"),
                    r,
                    "must lie in (0, 1)",
                ));
            }
        }
        crate::scenario::positive("study.singular_margin", self.singular_margin)?;
        Ok(())
    }

    /// Every (method, settings) pair of the study, in a fixed order.
    pub fn configs(&self) -> Vec<Settings> {
        let base = Settings::default();
        let mut out = Vec::new();
        for &m in &self.methods {
            if m.is_fixed_step() {
                for &h in &self.rk4_steps {
                    out.push(Settings {
                        method: m,
                        step: h,
                        ..base
                    });
                }
            } else {
                for &r in &self.rtols {
                    out.push(Settings {
                        method: m,
                        rtol: r,
                        atol: r * 1e-2,
                        ..base
                    });
                }
            }
        }
        out
    }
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
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Point {
    pub y0: f64,
    pub reference: f64,
    pub period: Option<f64>,
    pub rel_error: Option<f64>,
    pub status: Status,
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

/// The bars the study must clear.
#[derive(Debug, Clone, Serialize)]
pub struct Bars {
    /// Per species: the maximum relative error of dop853-regions at rtol 1e-12 away from singular
    /// points (must be <= 1e-10).
    pub dop853_regions_max_error_at_1e_12: Vec<(Species, Option<f64>)>,
    /// Per species: mean RHS evaluations of dop853-regions at rtol 1e-12 over bulk's (must be <= 1.5).
    pub eval_ratio_to_bulk_at_1e_12: Vec<(Species, f64)>,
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
    pub bars: Option<Bars>,
}

/// Points where periods blow up or vanish (`../shared/NOTES.md` §4).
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
pub fn run(
    spec: &StudySpec,
    lambda: f64,
    width: f64,
    small_fraction: f64,
    observer: &dyn Observer,
) -> Result<StudyData, crate::loops::LoopsError> {
    spec.validate()?;
    let start = Instant::now();
    let wave = Wave::solve(lambda, width, small_fraction)?;
    let configs = spec.configs();
    let total = (spec.species.len() * spec.starts * (configs.len() + 1)) as u64;
    observer.begin("study", total);
    let mut rows = Vec::new();
    let mut singular = Vec::new();
    for &sp in &spec.species {
        let field = Field::new(sp, Some(wave), wave.cell);
        let starts = even_starts(sp, width, Some(&wave), spec.starts);
        let sing = singular_points(sp, &wave);
        let references: Vec<Option<f64>> = starts
            .par_iter()
            .map(|&y0| {
                let r = exact_loop(&field, y0).ok().map(|e| e.period);
                observer.advance(1);
                r
            })
            .collect();
        for settings in &configs {
            let mut points: Vec<Point> = starts
                .par_iter()
                .zip(&references)
                .filter_map(|(&y0, reference)| {
                    let reference = (*reference)?;
                    let t0 = Instant::now();
                    let r: LoopResult = measure(&field, y0, settings);
                    let micros = t0.elapsed().as_secs_f64() * 1e6;
                    observer.advance(1);
                    let rel_error = r.period.map(|p| (p - reference).abs() / reference);
                    Some(Point {
                        y0,
                        reference,
                        period: r.period,
                        rel_error,
                        status: r.status,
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
        singular.push((sp, sing));
    }
    observer.end();
    let wall = start.elapsed().as_secs_f64();
    let bars = bars(&rows, wall);
    Ok(StudyData {
        lambda,
        width,
        small_fraction,
        wave,
        singular_points: singular,
        rows,
        bars,
    })
}

fn bars(rows: &[Row], wall_seconds: f64) -> Option<Bars> {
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
        ratio.push((sp, r.mean_rhs_evals / bulk.mean_rhs_evals));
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
    Some(Bars {
        dop853_regions_max_error_at_1e_12: e,
        eval_ratio_to_bulk_at_1e_12: ratio,
        plain_vs_regions_at_1e_12: plain,
        wall_seconds,
    })
}

/// The study as CSV: one row per configuration and species.
pub fn summary_csv(data: &StudyData) -> String {
    let mut s = String::from(
        "species,method,tolerance,starts,ok,failures,median_rel_error,max_rel_error,max_rel_error_regular,mean_rhs_evals,mean_micros\n",
    );
    let o = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
    for r in &data.rows {
        s.push_str(&format!(
            "{},{},{:e},{},{},{},{},{},{},{:.1},{:.3}\n",
            r.species.name(),
            r.method.name(),
            r.tolerance,
            r.starts,
            r.ok,
            r.failures,
            o(r.median_rel_error),
            o(r.max_rel_error),
            o(r.max_rel_error_regular),
            r.mean_rhs_evals,
            r.mean_micros
        ));
    }
    s
}

/// Every start of every configuration as CSV.
pub fn points_csv(data: &StudyData) -> String {
    let mut s = String::from(
        "species,method,tolerance,y0,reference,period,rel_error,status,rhs_evals,micros,failed,near_singular\n",
    );
    let o = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
    for r in &data.rows {
        for p in &r.points {
            s.push_str(&format!(
                "{},{},{:e},{:e},{:e},{},{},{},{},{:.3},{},{}\n",
                r.species.name(),
                r.method.name(),
                r.tolerance,
                p.y0,
                p.reference,
                o(p.period),
                o(p.rel_error),
                p.status.name(),
                p.rhs_evals,
                p.micros,
                p.failed,
                p.near_singular
            ));
        }
    }
    s
}
