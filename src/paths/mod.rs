//! 3-D tracer paths (7.1)-(7.4) released along `x = 0, z = 1/2`, sampled at a fixed interval:
//! the material of figures 13, 14, 16 and 17 and of the MCAP recordings.
//!
//! A release runs in three stages, so that what it holds is bounded by the tracer count and not
//! by the run's length:
//! 1. every tracer is integrated to the end time, keeping where the pieces of its run start
//!    ([`crate::integrate::Traced`]), and, in a release of [`ONE_PASS_MIN_SAMPLES`] samples or
//!    more whose samples fit in [`ONE_PASS_BYTES`], its samples, made in the same pass
//!    ([`crate::integrate::trace_sampled`]);
//! 2. the surface swept out by the release line is built as a mesh of tracers × times, and
//!    refined with added tracers until neighbours stay within [`END_LINE_GAP`]`·W` of each
//!    other at every mesh time; its last column is the end-time line. The five highlighted
//!    paths are sampled whole;
//! 3. the samples of the tracers asked for are handed to a [`SampleSink`] (the recording, the
//!    table, the VTK series) a block of time at a time, in time order: those of stage 1's
//!    pass as they are, the others made now from the method's continuous output
//!    ([`crate::integrate::Sampler`]), a second integration of every piece. The first block
//!    is made while stage 2 runs, since it needs only the runs.
//!
//! The pieces: [`budget`] (the memory a release needs), `surface` (the swept surface and its
//! refinement), [`stream`] (the samples handed to a [`SampleSink`] a block at a time), and
//! `release` (the run of the three stages and the highlighted paths); here the release and
//! what it produces.

pub mod budget;
mod release;
pub mod stream;
mod surface;

pub use budget::{RoomError, human_bytes};
pub use release::{HIGHLIGHT_POINTS, highlighted};
pub use stream::{
    BLOCK_SAMPLES, ByTime, Discard, Frames, HISTORY_SAMPLES, SampleSink, SinkError, Tee,
};
pub use surface::{END_LINE_CAP, END_LINE_GAP, MESH_COLUMNS, MESH_GAP, Surface};

use crate::integrate::{Settings, Stats, Status, last_sample};
use crate::tracer::Species;
use crate::wave::{Wave, WaveError};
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
    /// The most tracers added to refine each species' surface, at most [`END_LINE_CAP`]: what
    /// the block's budget of tracer time leaves once the tracers asked for are counted (each
    /// added tracer runs to `t_end` too).
    pub refine_cap: usize,
    /// The largest gap left between neighbouring rows of the surface before the end time, as
    /// a share of W (default [`MESH_GAP`]); the end-time line is refined to a quarter of it.
    /// The released line's length and layers are resolved to it.
    pub resolution: f64,
}

/// A release of at least this many samples a tracer, by Dop853, whose samples take at most
/// [`ONE_PASS_BYTES`], makes them in stage 1, each run with its continuous output
/// ([`crate::integrate::trace_sampled`]), instead of integrating every piece a second time in
/// stage 3: that second integration was 3.1 M of the 8.9 M right-hand sides of 1,000 small
/// tracers × 2,001 samples. Fewer samples leave most pieces without one, which a second
/// integration skips, while the pass pays three more right-hand sides for every step.
pub const ONE_PASS_MIN_SAMPLES: usize = 64;

/// The most samples a tracer may take to make them in one pass: the crate steps its output
/// times by repeated addition, which over a dense run of 256 samples drifts by up to
/// `256 ε t_end`; below this count that stays within the `1e-9 dt` that a sample time is
/// matched to. Past it a pass could lose its samples part way (seen: one tracer × 2.5 M
/// samples, its pass lost and run again, 1.5 times the work) and the second integration
/// takes them.
pub const ONE_PASS_MAX_SAMPLES: usize = 16_384;

/// The most bytes of samples a release holds whole to make them in one pass (1,000 tracers ×
/// 2,001 samples are 46 MiB); a larger one streams them from a second integration, in bounded
/// memory.
pub const ONE_PASS_BYTES: u64 = 64 << 20;

/// The most samples a tracer may take.
pub const MAX_SAMPLES: f64 = 1e8;

impl Release {
    /// Samples per tracer, `t = 0, dt, ..., t_end` (at most [`MAX_SAMPLES`] + 1; see
    /// `PathsSpec::validate`).
    pub fn samples(&self) -> usize {
        last_sample(self.t_end, self.dt).min(MAX_SAMPLES as usize) + 1
    }

    /// The gap the end-time line is refined to, share of W: a quarter of [`Release::resolution`].
    pub fn end_gap(&self) -> f64 {
        self.resolution * (END_LINE_GAP / MESH_GAP)
    }

    /// Whether the tracers make their samples in their own runs ([`one_pass_bytes`]).
    ///
    /// [`one_pass_bytes`]: Release::one_pass_bytes
    pub fn one_pass(&self) -> bool {
        (ONE_PASS_MIN_SAMPLES..=ONE_PASS_MAX_SAMPLES).contains(&self.samples())
            && self.settings.method.info().scheme == crate::integrate::Scheme::Dop853
            && self.one_pass_bytes().is_some_and(|b| b <= ONE_PASS_BYTES)
    }

    /// The bytes of every tracer's samples held whole, as a release made in one pass holds
    /// them from stage 1 to the stream; `None` when the count overflows.
    pub fn one_pass_bytes(&self) -> Option<u64> {
        self.total_samples()?.checked_mul(24)
    }

    /// Samples of every tracer, or `None` when the count overflows.
    pub fn total_samples(&self) -> Option<u64> {
        (self.species.len() as u64)
            .checked_mul(self.tracers as u64)?
            .checked_mul(self.samples() as u64)
    }
}

/// One species' tracers.
#[derive(Debug, Clone, Serialize)]
pub struct SpeciesPaths {
    pub species: Species,
    /// Release points `y0` on `x = 0, z = 1/2`.
    pub starts: Vec<f64>,
    /// Samples each tracer reached (all of them unless its run failed).
    pub reached: Vec<usize>,
    pub status: Vec<Status>,
    /// Work of the runs, their samples, the refinement and the highlighted paths.
    pub stats: Stats,
    /// The highlighted tracers, each once (see [`PathsData::highlighted`]), and their paths as
    /// `(x, y, z)` at `t = k·highlight_stride·dt` (and the last sample).
    pub highlighted: Vec<usize>,
    pub highlight_paths: Vec<Vec<[f64; 3]>>,
    pub highlight_stride: usize,
    /// The swept surface, refined.
    pub surface: Surface,
    /// Where the release line is at the end time: the surface's last column, as `(x, y, z)`
    /// in release order, neighbours at most [`END_LINE_GAP`]`·W` apart in `(ỹ, z̃)`.
    pub end_line: Vec<[f64; 3]>,
    /// The refinement stopped at [`END_LINE_CAP`] added tracers before every gap closed.
    pub end_line_capped: bool,
    /// Gaps over the limits left between neighbouring rows: where the cap stopped the
    /// refinement, or release points a rounding apart end far apart (the flow map jumps, as
    /// next to a fan centre).
    pub gaps_left: usize,
    /// Tracers added by the refinement whose runs failed (left out of the surface).
    pub refine_failed: usize,
}

impl SpeciesPaths {
    /// Tracers whose runs or samples did not end well.
    pub fn failed(&self) -> usize {
        self.status.iter().filter(|st| **st != Status::Ok).count()
    }
}

/// Everything a `paths` block produces besides its stream of samples.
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
    /// The most tracers the refinement could add to each species (see [`Release::refine_cap`]).
    pub refine_cap: usize,
    /// The surface's resolution, share of W (see [`Release::resolution`]).
    pub resolution: f64,
    pub species: Vec<SpeciesPaths>,
    /// The released line of each species over time, in the order of `species`.
    pub line: Vec<crate::line::SpeciesLine>,
    /// Wall time of the line's measures, seconds (part of `seconds`).
    pub line_seconds: f64,
    /// Wall time of the run, seconds: integration, samples and handing them to the sink.
    pub seconds: f64,
}

impl PathsData {
    /// Where the release line of `sp` is at the end time, refined (see
    /// [`SpeciesPaths::end_line`]), in release order.
    pub fn end_line<'a>(&self, sp: &'a SpeciesPaths) -> &'a [[f64; 3]] {
        &sp.end_line
    }

    /// The highlighted tracers of figures 13/14 and 16/17, five but in a release of few
    /// tracers (see [`highlighted`]).
    pub fn highlighted<'a>(&self, sp: &'a SpeciesPaths) -> &'a [usize] {
        &sp.highlighted
    }
}

/// Why a release could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReleaseError {
    #[error(transparent)]
    Wave(#[from] WaveError),
    #[error(transparent)]
    Room(#[from] RoomError),
    #[error("recording")]
    Sink(#[from] SinkError),
}

/// A surface row: `(x, y, z)` at every mesh time.
pub(crate) type Row = Vec<[f64; 3]>;

/// A run's state rotated into `(x, y, z)`.
pub(crate) fn xyz(s: &crate::integrate::State<3>) -> [f64; 3] {
    [s[2], s[0], s[1]]
}

/// Whether `(x, y, z)` is finite and in the cell, `0 <= y <= W`, `0 <= z <= 1` (within 1e-6 of
/// its size): a path outside it was stepped too coarsely.
pub fn in_cell(p: &[f64; 3], width: f64) -> bool {
    p[0].is_finite() && crate::flow::in_cell(p[1], p[2], width)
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
