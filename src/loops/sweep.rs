//! Sweeps: many starts measured in parallel, each alone, and the `loops` block's sweep of
//! species and starts.

use super::{LoopResult, Measure, Solver, measure_with, sweep_checked};
use crate::flow::Flow;
use crate::observe::Observer;
use crate::tracer::{Species, StartError, Tracer};
use crate::wave::{Wave, WaveError};
use rayon::prelude::*;
use serde::Serialize;

/// Measures every start in parallel; the results come back in the order of `starts`, and each
/// is computed alone, so the numbers do not depend on the thread count.
pub fn sweep(
    tracer: &Tracer,
    starts: &[f64],
    solver: &Solver,
    what: Measure,
    observer: &dyn Observer,
) -> Vec<LoopResult> {
    each_start(starts, observer, |y0| {
        measure_with(tracer, y0, solver, what)
    })
}

/// `measure` of every start in parallel, in the order of `starts`, each counted on `observer`.
pub(super) fn each_start(
    starts: &[f64],
    observer: &dyn Observer,
    measure: impl Fn(f64) -> LoopResult + Sync,
) -> Vec<LoopResult> {
    starts
        .par_iter()
        .map(|&y0| {
            let r = measure(y0);
            observer.advance(1);
            r
        })
        .collect()
}

/// Which starts a sweep takes for each species.
#[derive(Debug, Clone, PartialEq)]
pub enum Starts {
    /// This many, evenly spaced and cell-centred across each species' domain.
    Even(usize),
    /// These, for every species.
    Given(Vec<f64>),
}

impl Starts {
    pub fn for_tracer(&self, tracer: &Tracer) -> Vec<f64> {
        match self {
            Starts::Even(n) => tracer.even_starts(*n),
            Starts::Given(y) => y.clone(),
        }
    }
}

/// A figure-15 sweep: species, starts and how to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub species: Vec<Species>,
    pub starts: Starts,
    pub solver: Solver,
    pub drift: bool,
    /// Top of the figure's period axis.
    pub period_axis_max: f64,
}

/// Everything a sweep produces.
#[derive(Debug, Clone, Serialize)]
pub struct LoopsData {
    pub lambda: f64,
    pub width: f64,
    pub small_fraction: f64,
    /// Present when a species other than bulk was asked for.
    pub wave: Option<Wave>,
    #[serde(rename = "settings")]
    pub solver: Solver,
    pub period_axis_max: f64,
    pub results: Vec<LoopResult>,
}

/// Why a sweep could not run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Wave(#[from] WaveError),
    #[error("loops.y0[{index}] = {}: {}", .start.y0, start_rule(.start))]
    Start { index: usize, start: StartError },
}

fn start_rule(e: &StartError) -> String {
    format!(
        "{} tracers start on the midline where {}, i.e. {} < y0 < {}",
        e.species, e.rule, e.lo, e.hi
    )
}

/// A sweep ready to run: the wave (when built) and each tracer with its checked starts.
pub type Prepared = (Option<Wave>, Vec<(Tracer, Vec<f64>)>);

impl Sweep {
    /// The tracers and their starts, every start checked against its domain. The wave is built
    /// only when a species other than bulk is asked for.
    pub fn prepare(&self, flow: &Flow) -> Result<Prepared, SweepError> {
        let wave = crate::tracer::wave_for(&self.species, flow)?;
        let mut jobs = Vec::new();
        for &sp in &self.species {
            let tracer = Tracer::new(sp, wave, flow.cell());
            let starts = self.starts.for_tracer(&tracer);
            for (index, &y0) in starts.iter().enumerate() {
                tracer
                    .check_start(y0)
                    .map_err(|start| SweepError::Start { index, start })?;
            }
            jobs.push((tracer, starts));
        }
        Ok((wave, jobs))
    }

    /// Runs the sweep. Starts outside a species' domain are refused before any work.
    pub fn run(&self, flow: &Flow, observer: &dyn Observer) -> Result<LoopsData, SweepError> {
        let (wave, jobs) = self.prepare(flow)?;
        let what = if self.drift {
            Measure::PeriodAndDrift
        } else {
            Measure::Period
        };
        observer.begin("loops", jobs.iter().map(|j| j.1.len() as u64).sum());
        let mut results = Vec::new();
        for (tracer, starts) in &jobs {
            results.extend(sweep_checked(tracer, starts, &self.solver, what, observer));
        }
        observer.end();
        Ok(LoopsData {
            lambda: flow.lambda,
            width: flow.width,
            small_fraction: flow.small_fraction,
            wave,
            solver: self.solver,
            period_axis_max: self.period_axis_max,
            results,
        })
    }
}
