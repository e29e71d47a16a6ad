//! 3-D tracer paths (7.1)-(7.4) released along `x = 0, z = 1/2`, sampled at a fixed interval:
//! the material of figures 13, 14, 16 and 17 and of the MCAP recordings.

use crate::flow::Cell;
use crate::integrate::{Goal, Method, Settings, Stats, Status, run};
use crate::loops::even_starts;
use crate::observe::Observer;
use crate::scenario::SceneError;
use crate::tracer::{Field, Species};
use crate::wave::Wave;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The `paths` block of a scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PathsSpec {
    /// Default all three.
    #[serde(default = "all_species")]
    pub species: Vec<Species>,
    /// Tracers released evenly across each species' domain, 1 to 100,000. Default 200.
    #[serde(default = "default_tracers")]
    pub tracers: usize,
    /// End time, > 0. Default 20 (the paper's).
    #[serde(default = "default_t_end")]
    pub t_end: f64,
    /// Sample interval, in (0, t_end]. Default 0.01.
    #[serde(default = "default_dt")]
    pub dt: f64,
    #[serde(default)]
    pub method: Option<Method>,
    #[serde(default)]
    pub rtol: Option<f64>,
    #[serde(default)]
    pub atol: Option<f64>,
    #[serde(default)]
    pub step: Option<f64>,
    /// Draw figures 13/16 and 14/17 (SVG). Default true.
    #[serde(default = "yes")]
    pub figures: bool,
}

fn all_species() -> Vec<Species> {
    Species::ALL.to_vec()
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
fn yes() -> bool {
    true
}

/// Bytes each sample holds while a scene runs: the position (3 × f64) and, at most, its share of
/// the JSON messages and compressed recording kept in memory until the file is written.
const BYTES_PER_SAMPLE: u64 = 24 + 96;

impl PathsSpec {
    pub fn samples(&self) -> usize {
        (self.t_end / self.dt + 1e-9).floor() as usize + 1
    }

    pub fn settings(&self) -> Settings {
        Settings::from_parts(
            self.method,
            self.rtol,
            self.atol,
            self.step,
            Some(self.t_end),
        )
    }

    /// Memory the scene's samples would need while it runs.
    pub fn memory_needed(&self) -> u64 {
        (self.species.len() as u64)
            .saturating_mul(self.tracers as u64)
            .saturating_mul(self.samples() as u64)
            .saturating_mul(BYTES_PER_SAMPLE)
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        if self.species.is_empty() {
            return Err(SceneError::new(
                "paths.species",
                "[]",
                "must name at least one species",
            ));
        }
        if !(1..=100_000).contains(&self.tracers) {
            return Err(SceneError::new(
                "paths.tracers",
                self.tracers,
                "must be 1 to 100000",
            ));
        }
        crate::scenario::positive("paths.t_end", self.t_end)?;
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= self.t_end) {
            return Err(SceneError::new(
                "paths.dt",
                self.dt,
                "must lie in (0, t_end]",
            ));
        }
        if self.method == Some(Method::Exact) {
            return Err(SceneError::new(
                "paths.method",
                "exact",
                "must be an integrator: the exact solution gives loop periods, not sampled paths",
            ));
        }
        let s = self.settings();
        s.validate()
            .map_err(|e| SceneError::new(format!("paths.{}", e.field), e.value, e.allowed))
    }

    /// Refuses a scene whose samples would not fit in `available` bytes.
    pub fn check_memory(&self, available: u64) -> Result<(), SceneError> {
        let need = self.memory_needed();
        if need > available {
            return Err(SceneError::new(
                "paths.tracers",
                self.tracers,
                format!(
                    "{} species × {} tracers × {} samples would need {} of memory; this machine has {}",
                    self.species.len(),
                    self.tracers,
                    self.samples(),
                    human_bytes(need),
                    human_bytes(available)
                ),
            ));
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

/// Total memory of this machine (Linux `/proc/meminfo`), if it can be read.
pub fn machine_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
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

/// Integrates every tracer of a `paths` block in parallel.
pub fn run_block(
    spec: &PathsSpec,
    lambda: f64,
    width: f64,
    small_fraction: f64,
    memory_available: u64,
    observer: &dyn Observer,
) -> Result<PathsData, crate::loops::LoopsError> {
    spec.validate()?;
    spec.check_memory(memory_available)?;
    let start = std::time::Instant::now();
    let settings = spec.settings();
    let needs_wave = spec.species.iter().any(|s| *s != Species::Bulk);
    let wave = if needs_wave {
        Some(Wave::solve(lambda, width, small_fraction)?)
    } else {
        None
    };
    let cell = Cell::new(width);
    observer.begin("paths", (spec.species.len() * spec.tracers) as u64);
    let species = spec
        .species
        .iter()
        .map(|&sp| {
            let field = Field::new(sp, wave, cell);
            let starts = even_starts(sp, width, wave.as_ref(), spec.tracers);
            let runs: Vec<(Vec<[f64; 3]>, Status, Stats)> = starts
                .par_iter()
                .map(|&y0| {
                    let r = run::<3, 4>(
                        &field,
                        y0,
                        &settings,
                        Goal::Until(spec.t_end),
                        Some(spec.dt),
                    );
                    observer.advance(1);
                    let path = r.samples.iter().map(|s| [s[2], s[0], s[1]]).collect();
                    (path, r.status, r.stats)
                })
                .collect();
            let mut stats = Stats::default();
            for (_, _, s) in &runs {
                stats.rhs_evals += s.rhs_evals;
                stats.steps += s.steps;
                stats.rejected += s.rejected;
                stats.events += s.events;
            }
            let (samples, status): (Vec<_>, Vec<_>) =
                runs.into_iter().map(|(p, s, _)| (p, s)).unzip();
            SpeciesPaths {
                species: sp,
                starts,
                samples,
                status,
                stats,
            }
        })
        .collect();
    observer.end();
    Ok(PathsData {
        lambda,
        width,
        small_fraction,
        wave,
        settings,
        dt: spec.dt,
        t_end: spec.t_end,
        samples: spec.samples(),
        species,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The five highlighted tracers of figures 13/14 and 16/17, in the paper's colour order
/// (magenta, yellow, cyan, white, green): from the cell edge towards the centre (bulk), `ỹ_A`
/// (small) or `ỹ_C` (large).
pub fn highlighted(paths: &SpeciesPaths, width: f64, wave: Option<&Wave>) -> [usize; 5] {
    let (edge, target) = match (paths.species, wave) {
        (Species::Small, Some(w)) => (0.0, w.xi_a),
        (Species::Large, Some(w)) => (width, w.xi_c),
        _ => (0.0, 0.5 * width),
    };
    let fractions = [0.03, 0.3, 0.55, 0.8, 0.97];
    fractions.map(|f| {
        let y = edge + (target - edge) * f;
        paths
            .starts
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - y).abs().total_cmp(&(b.1 - y).abs()))
            .map(|(i, _)| i)
            .unwrap_or(0)
    })
}
