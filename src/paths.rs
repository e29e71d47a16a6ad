//! 3-D tracer paths (7.1)-(7.4) released along `x = 0, z = 1/2`, sampled at a fixed interval:
//! the material of figures 13, 14, 16 and 17 and of the MCAP recordings.

use crate::flow::Flow;
use crate::integrate::{Goal, Settings, Stats, Status, run};
use crate::observe::Observer;
use crate::tracer::{Species, Tracer};
use crate::wave::{Wave, WaveError};
use rayon::prelude::*;
use serde::Serialize;

/// A release of tracers along `x = 0, z = 1/2`: evenly across each species' domain, sampled
/// every `dt` to `t_end`.
#[derive(Debug, Clone, PartialEq)]
pub struct Release {
    pub species: Vec<Species>,
    pub tracers: usize,
    pub t_end: f64,
    pub dt: f64,
    pub settings: Settings,
}

/// Bytes each sample holds while a scene runs, measured: the position (3 × f64) in its path, its
/// JSON message text while a batch is encoded, and its share of the recording held until the
/// file is written (632 MiB for 1,000 tracers × 2,001 samples, 330 bytes a sample).
const BYTES_PER_SAMPLE: u64 = 330;

/// The most samples a tracer may take.
pub const MAX_SAMPLES: f64 = 1e8;

impl Release {
    /// Samples per tracer, `t = 0, dt, ..., t_end` (at most [`MAX_SAMPLES`] + 1; see
    /// `PathsSpec::validate`).
    pub fn samples(&self) -> usize {
        (self.t_end / self.dt + 1e-9).floor().min(MAX_SAMPLES) as usize + 1
    }

    /// Memory the release's samples would need while it runs.
    pub fn memory_needed(&self) -> u64 {
        (self.species.len() as u64)
            .saturating_mul(self.tracers as u64)
            .saturating_mul(self.samples() as u64)
            .saturating_mul(BYTES_PER_SAMPLE)
    }

    /// Samples of every tracer, or `None` when the count overflows.
    pub fn total_samples(&self) -> Option<u64> {
        (self.species.len() as u64)
            .checked_mul(self.tracers as u64)?
            .checked_mul(self.samples() as u64)
    }
}

/// A release too large for memory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "paths.tracers = {tracers}: {species} species × {tracers} tracers × {samples} samples would need {} of memory; this machine has {}",
    human_bytes(*need),
    human_bytes(*available)
)]
pub struct MemoryError {
    pub species: usize,
    pub tracers: usize,
    pub samples: usize,
    pub need: u64,
    pub available: u64,
}

impl Release {
    /// Refuses a release whose samples would not fit in `available` bytes.
    pub fn check_memory(&self, available: u64) -> Result<(), MemoryError> {
        let need = self.memory_needed();
        if need > available {
            return Err(MemoryError {
                species: self.species.len(),
                tracers: self.tracers,
                samples: self.samples(),
                need,
                available,
            });
        }
        Ok(())
    }
}

/// `1.5 GiB` and the like.
pub fn human_bytes(b: u64) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < units.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", units[u])
}

/// One species' tracers.
#[derive(Debug, Clone, Serialize)]
pub struct SpeciesPaths {
    pub species: Species,
    /// Release points `y0` on `x = 0, z = 1/2`.
    pub starts: Vec<f64>,
    /// `samples[i][k] = (x, y, z)` of tracer `i` at `t = k·dt`; shorter when its run failed.
    pub samples: Vec<Vec<[f64; 3]>>,
    pub status: Vec<Status>,
    pub stats: Stats,
    /// Where the release line is at the end time, refined until neighbours are at most
    /// [`END_LINE_GAP`]`·W` apart in `(ỹ, z̃)`, as `(x, y, z)` in release order.
    pub end_line: Vec<[f64; 3]>,
    /// The refinement stopped at [`END_LINE_CAP`] added tracers before every gap closed.
    pub end_line_capped: bool,
}

/// The largest gap allowed between neighbouring points of the end-time line, as a share of W.
pub const END_LINE_GAP: f64 = 0.01;
/// The most tracers added to refine one species' end-time line.
pub const END_LINE_CAP: usize = 20_000;

/// Refines the end-time line of `starts` (ends `None` where a run failed): adds a tracer midway
/// between neighbours whose end points are more than `END_LINE_GAP·W` apart in `(y, z)`, until
/// none are or [`END_LINE_CAP`] tracers were added. The added tracers are integrated to `t_end`
/// alone, unsampled; the streamed tracers stay the ones asked for.
fn refine_end_line(
    tracer: &Tracer,
    settings: &Settings,
    t_end: f64,
    line: Vec<(f64, Option<[f64; 3]>)>,
) -> (Vec<[f64; 3]>, bool, Stats) {
    let gap = END_LINE_GAP * tracer.cell().width;
    let far = |a: &[f64; 3], b: &[f64; 3]| (a[1] - b[1]).hypot(a[2] - b[2]) > gap;
    let mut line = line;
    let mut added = 0;
    let mut stats = Stats::default();
    let mut capped = false;
    loop {
        let mids: Vec<f64> = line
            .windows(2)
            .filter_map(|w| match (w[0], w[1]) {
                ((y0, Some(a)), (y1, Some(b))) if far(&a, &b) => {
                    let m = 0.5 * (y0 + y1);
                    (m > y0 && m < y1).then_some(m)
                }
                _ => None,
            })
            .collect();
        if mids.is_empty() {
            break;
        }
        if added + mids.len() > END_LINE_CAP {
            capped = true;
            break;
        }
        added += mids.len();
        let ends: Vec<(f64, Option<[f64; 3]>, Stats)> = mids
            .par_iter()
            .map(|&y0| {
                let r = run::<3, 4>(tracer, y0, settings, Goal::Until(t_end), None);
                let end = (r.status == Status::Ok).then(|| [r.state[2], r.state[0], r.state[1]]);
                (y0, end, r.stats)
            })
            .collect();
        for e in &ends {
            stats += e.2;
        }
        line.extend(ends.into_iter().map(|(y, e, _)| (y, e)));
        line.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    (
        line.into_iter().filter_map(|p| p.1).collect(),
        capped,
        stats,
    )
}

/// Everything a `paths` block produces.
#[derive(Debug, Clone, Serialize)]
pub struct PathsData {
    pub lambda: f64,
    pub width: f64,
    pub small_fraction: f64,
    pub wave: Option<Wave>,
    pub settings: Settings,
    pub dt: f64,
    pub t_end: f64,
    pub samples: usize,
    pub species: Vec<SpeciesPaths>,
    /// Wall time of the integration, seconds.
    pub seconds: f64,
}

impl PathsData {
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }
}

/// Why a release could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReleaseError {
    #[error(transparent)]
    Wave(#[from] WaveError),
    #[error(transparent)]
    Memory(#[from] MemoryError),
}

impl Release {
    /// Integrates every tracer in parallel. A release whose samples would not fit in
    /// `memory_available` bytes is refused before any work.
    pub fn run(
        &self,
        flow: &Flow,
        memory_available: u64,
        observer: &dyn Observer,
    ) -> Result<PathsData, ReleaseError> {
        self.check_memory(memory_available)?;
        let start = std::time::Instant::now();
        let needs_wave = self.species.iter().any(|s| *s != Species::Bulk);
        let wave = if needs_wave {
            Some(Wave::solve(flow.lambda, flow.width, flow.small_fraction)?)
        } else {
            None
        };
        observer.begin("paths", (self.species.len() * self.tracers) as u64);
        let species = self
            .species
            .iter()
            .map(|&sp| {
                let tracer = Tracer::new(sp, wave, flow.cell());
                let starts = tracer.even_starts(self.tracers);
                let runs: Vec<(Vec<[f64; 3]>, Status, Stats)> = starts
                    .par_iter()
                    .map(|&y0| {
                        let r = run::<3, 4>(
                            &tracer,
                            y0,
                            &self.settings,
                            Goal::Until(self.t_end),
                            Some(self.dt),
                        );
                        observer.advance(1);
                        let path = r.samples.iter().map(|s| [s[2], s[0], s[1]]).collect();
                        (path, r.status, r.stats)
                    })
                    .collect();
                let mut stats: Stats = runs.iter().map(|r| r.2).sum();
                let samples_per_tracer = self.samples();
                let line = starts
                    .iter()
                    .zip(&runs)
                    .map(|(&y0, r)| {
                        let end = (r.0.len() == samples_per_tracer).then(|| r.0[r.0.len() - 1]);
                        (y0, end)
                    })
                    .collect();
                let (end_line, end_line_capped, extra) =
                    refine_end_line(&tracer, &self.settings, self.t_end, line);
                stats += extra;
                let (samples, status): (Vec<_>, Vec<_>) =
                    runs.into_iter().map(|(p, s, _)| (p, s)).unzip();
                SpeciesPaths {
                    species: sp,
                    starts,
                    samples,
                    status,
                    stats,
                    end_line,
                    end_line_capped,
                }
            })
            .collect();
        observer.end();
        Ok(PathsData {
            lambda: flow.lambda,
            width: flow.width,
            small_fraction: flow.small_fraction,
            wave,
            settings: self.settings,
            dt: self.dt,
            t_end: self.t_end,
            samples: self.samples(),
            species,
            seconds: start.elapsed().as_secs_f64(),
        })
    }
}

impl PathsData {
    /// The paths of `sp` that reached the end time.
    pub fn complete<'a>(&self, sp: &'a SpeciesPaths) -> impl Iterator<Item = &'a Vec<[f64; 3]>> {
        let n = self.samples;
        sp.samples.iter().filter(move |p| p.len() == n)
    }

    /// Where the release line of `sp` is at the end time, refined (see
    /// [`SpeciesPaths::end_line`]), in release order.
    pub fn end_line<'a>(&self, sp: &'a SpeciesPaths) -> &'a [[f64; 3]] {
        &sp.end_line
    }

    /// The five highlighted tracers of figures 13/14 and 16/17, in the paper's colour order
    /// (magenta, yellow, cyan, white, green): from the cell edge towards the centre (bulk),
    /// `ỹ_A` (small) or `ỹ_C` (large).
    pub fn highlighted(&self, sp: &SpeciesPaths) -> [usize; 5] {
        let (edge, target) = match (sp.species, &self.wave) {
            (Species::Small, Some(w)) => (0.0, w.xi_a),
            (Species::Large, Some(w)) => (self.width, w.xi_c),
            _ => (0.0, 0.5 * self.width),
        };
        let fractions = [0.03, 0.3, 0.55, 0.8, 0.97];
        fractions.map(|f| {
            let y = edge + (target - edge) * f;
            sp.starts
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - y).abs().total_cmp(&(b.1 - y).abs()))
                .map(|(i, _)| i)
                .unwrap_or(0)
        })
    }
}

/// Indices of every `stride`-th sample of `len`, and the last one, each once.
pub fn thinned(len: usize, stride: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..len).step_by(stride.max(1)).collect();
    if let Some(last) = len.checked_sub(1)
        && idx.last() != Some(&last)
    {
        idx.push(last);
    }
    idx
}
