//! Loop periods (figure 15): the time a tracer takes from the midline `z = 1/2` at `y0` back to
//! the midline in the same direction, for sweeps of starts run in parallel.

use crate::integrate::{Method, Settings, Status, run_loop};
use crate::observe::Observer;
use crate::scenario::SceneError;
use crate::tracer::{Field, Species};
use crate::wave::Wave;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One measured loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopResult {
    pub species: Species,
    pub y0: f64,
    /// `None` unless `status` is ok.
    pub period: Option<f64>,
    /// `|y_return - y0|`; `None` unless `status` is ok.
    pub closure_error: Option<f64>,
    /// Mean downslope speed over the loop, `Δx/T` (in the `x` units of the README); measured
    /// only when asked for, since it needs the 3-D system.
    pub drift: Option<f64>,
    pub rhs_evals: u64,
    pub steps: u64,
    pub rejected: u64,
    pub events: u64,
    pub status: Status,
}

/// The open interval of starts `y0` on the midline for a species (figure 15): bulk anywhere in
/// the cell, small where `φ^s(y0, 1/2) > 0` (`0 < y0 < ξ_C`), large where `φ^s(y0, 1/2) < 1`
/// (`ξ_A < y0 < W`).
pub fn domain(species: Species, width: f64, wave: Option<&Wave>) -> (f64, f64) {
    match (species, wave) {
        (Species::Small, Some(w)) => (0.0, w.xi_c),
        (Species::Large, Some(w)) => (w.xi_a, width),
        _ => (0.0, width),
    }
}

/// Why a start was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("y0 = {y0}: {species} tracers start on the midline where {rule}, i.e. {lo} < y0 < {hi}")]
pub struct StartError {
    pub y0: f64,
    pub species: &'static str,
    pub rule: &'static str,
    pub lo: f64,
    pub hi: f64,
}

pub fn check_start(field: &Field, y0: f64) -> Result<(), StartError> {
    let species = field.species();
    let (lo, hi) = domain(species, field.cell().width, field.wave());
    if y0.is_finite() && y0 > lo && y0 < hi {
        return Ok(());
    }
    Err(StartError {
        y0,
        species: species.name(),
        rule: match species {
            Species::Bulk => "the cell is (0 < y < W)",
            Species::Small => "φ^s(y0, 1/2) > 0",
            Species::Large => "φ^s(y0, 1/2) < 1",
        },
        lo,
        hi,
    })
}

/// `n` evenly spaced starts across the open domain (cell-centred, so no start sits on an end).
pub fn even_starts(species: Species, width: f64, wave: Option<&Wave>, n: usize) -> Vec<f64> {
    let (lo, hi) = domain(species, width, wave);
    (0..n)
        .map(|k| lo + (hi - lo) * (k as f64 + 0.5) / n as f64)
        .collect()
}

/// Measures one loop of the projected system (or gives the exact one, for `Method::Exact`).
pub fn measure(field: &Field, y0: f64, settings: &Settings) -> LoopResult {
    measure_with(field, y0, settings, false)
}

/// [`measure`], integrating `x` too when `drift` is set (the 3-D system) to give `Δx/T`.
pub fn measure_with(field: &Field, y0: f64, settings: &Settings, drift: bool) -> LoopResult {
    if settings.method == Method::Exact {
        let exact = crate::reference::exact_loop(field, y0);
        return LoopResult {
            species: field.species(),
            y0,
            period: exact.as_ref().ok().map(|e| e.period),
            drift: exact.as_ref().ok().filter(|_| drift).map(|e| e.drift),
            // The closed-form paths close exactly, (A20) and (B7).
            closure_error: exact.as_ref().ok().map(|_| 0.0),
            rhs_evals: 0,
            steps: 0,
            rejected: 0,
            events: 0,
            status: exact.map(|_| Status::Ok).unwrap_or_else(|e| e.status()),
        };
    }
    // (status, end time, y at the end, statistics, Δx)
    let (status, t, y_end, stats, dx) = if drift {
        let r = run_loop::<3, 4>(field, y0, settings);
        (r.status, r.t, r.state[0], r.stats, Some(r.state[2]))
    } else {
        let r = run_loop::<2, 3>(field, y0, settings);
        (r.status, r.t, r.state[0], r.stats, None)
    };
    let ok = status == Status::Ok;
    LoopResult {
        species: field.species(),
        y0,
        period: ok.then_some(t),
        drift: dx.filter(|_| ok).map(|dx| dx / t),
        closure_error: ok.then_some((y_end - y0).abs()),
        rhs_evals: stats.rhs_evals,
        steps: stats.steps,
        rejected: stats.rejected,
        events: stats.events,
        status,
    }
}

/// Measures every start in parallel; the results come back in the order of `starts`, and each
/// is computed alone, so the numbers do not depend on the thread count.
pub fn sweep(
    field: &Field,
    starts: &[f64],
    settings: &Settings,
    observer: &dyn Observer,
) -> Vec<LoopResult> {
    sweep_with(field, starts, settings, false, observer)
}

/// [`sweep`], measuring the drift `Δx/T` too when `drift` is set.
pub fn sweep_with(
    field: &Field,
    starts: &[f64],
    settings: &Settings,
    drift: bool,
    observer: &dyn Observer,
) -> Vec<LoopResult> {
    starts
        .par_iter()
        .map(|&y0| {
            let r = measure_with(field, y0, settings, drift);
            observer.advance(1);
            r
        })
        .collect()
}

/// The `loops` block of a scene: figure 15.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoopsSpec {
    /// Default all three.
    #[serde(default = "all_species")]
    pub species: Vec<Species>,
    /// Evenly spaced starts per species across its domain; 1 to 100,000. Default 400.
    #[serde(default)]
    pub starts: Option<usize>,
    /// Explicit starts, used for every species instead of `starts`.
    #[serde(default)]
    pub y0: Option<Vec<f64>>,
    #[serde(default)]
    pub method: Option<Method>,
    #[serde(default)]
    pub rtol: Option<f64>,
    #[serde(default)]
    pub atol: Option<f64>,
    #[serde(default)]
    pub step: Option<f64>,
    #[serde(default)]
    pub t_max: Option<f64>,
    /// Upper end of the period axis in the figure. Default 16.
    #[serde(default)]
    pub period_axis_max: Option<f64>,
    /// Also integrate `x` (the 3-D system) and report each loop's mean downslope speed
    /// `Δx/T`, with its own figure. Default false: periods need only the projected system.
    #[serde(default)]
    pub drift: bool,
}

fn all_species() -> Vec<Species> {
    Species::ALL.to_vec()
}

impl LoopsSpec {
    pub fn settings(&self) -> Settings {
        Settings::from_parts(self.method, self.rtol, self.atol, self.step, self.t_max)
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        if self.species.is_empty() {
            return Err(SceneError::new(
                "loops.species",
                "[]",
                "must name at least one species",
            ));
        }
        if let Some(n) = self.starts
            && !(1..=100_000).contains(&n)
        {
            return Err(SceneError::new("loops.starts", n, "must be 1 to 100000"));
        }
        if let Some(y) = &self.y0 {
            if y.is_empty() {
                return Err(SceneError::new(
                    "loops.y0",
                    "[]",
                    "must hold at least one start",
                ));
            }
            if let Some(bad) = y.iter().find(|v| !v.is_finite()) {
                return Err(SceneError::new(
                    "loops.y0",
                    bad,
                    "every start must be finite",
                ));
            }
        }
        if let Some(m) = self.period_axis_max {
            crate::scenario::positive("loops.period_axis_max", m)?;
        }
        self.settings()
            .validate()
            .map_err(|e| SceneError::settings("loops", e))
    }
}

/// Everything a `loops` block produces.
#[derive(Debug, Clone, Serialize)]
pub struct LoopsData {
    pub lambda: f64,
    pub width: f64,
    pub small_fraction: f64,
    /// Present when a species other than bulk was asked for.
    pub wave: Option<Wave>,
    pub settings: Settings,
    pub period_axis_max: f64,
    pub results: Vec<LoopResult>,
}

/// Runs a `loops` block. Starts outside a species' domain are refused before any work.
pub fn run_block(
    spec: &LoopsSpec,
    lambda: f64,
    width: f64,
    small_fraction: f64,
    observer: &dyn Observer,
) -> Result<LoopsData, LoopsError> {
    spec.validate()?;
    let settings = spec.settings();
    let needs_wave = spec.species.iter().any(|s| *s != Species::Bulk);
    let wave = if needs_wave {
        Some(Wave::solve(lambda, width, small_fraction)?)
    } else {
        None
    };
    let cell = crate::flow::Cell::new(width);
    let mut jobs = Vec::new();
    for &sp in &spec.species {
        let field = Field::new(sp, wave, cell);
        let starts = match &spec.y0 {
            Some(y) => y.clone(),
            None => even_starts(sp, width, wave.as_ref(), spec.starts.unwrap_or(400)),
        };
        for &y0 in &starts {
            check_start(&field, y0).map_err(|e| SceneError::new("loops.y0", y0, e.to_string()))?;
        }
        jobs.push((field, starts));
    }
    observer.begin("loops", jobs.iter().map(|j| j.1.len() as u64).sum());
    let mut results = Vec::new();
    for (field, starts) in &jobs {
        results.extend(sweep_with(field, starts, &settings, spec.drift, observer));
    }
    observer.end();
    Ok(LoopsData {
        lambda,
        width,
        small_fraction,
        wave,
        settings,
        period_axis_max: spec.period_axis_max.unwrap_or(16.0),
        results,
    })
}

#[derive(Debug, thiserror::Error)]
pub enum LoopsError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Wave(#[from] crate::wave::WaveError),
}

/// The results as CSV, one row per loop.
pub fn csv(results: &[LoopResult]) -> String {
    let mut s = String::from(
        "species,y0,period,drift,closure_error,rhs_evals,steps,rejected,events,status\n",
    );
    let opt = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
    for r in results {
        s.push_str(&format!(
            "{},{:e},{},{},{},{},{},{},{},{}\n",
            r.species.name(),
            r.y0,
            opt(r.period),
            opt(r.drift),
            opt(r.closure_error),
            r.rhs_evals,
            r.steps,
            r.rejected,
            r.events,
            r.status.name()
        ));
    }
    s
}
