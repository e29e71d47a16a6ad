//! 3-D tracer paths (7.1)-(7.4) released along `x = 0, z = 1/2`, sampled at a fixed interval:
//! the material of figures 13, 14, 16 and 17 and of the MCAP recordings.
//!
//! A release runs in three stages, so that what it holds is bounded by the tracer count and not
//! by the run's length:
//! 1. every tracer is integrated to the end time, keeping only where the pieces of its run
//!    start ([`crate::integrate::Traced`]);
//! 2. the surface swept out by the release line is built as a mesh of tracers × times, and
//!    refined with added tracers until neighbours stay within [`END_LINE_GAP`]`·W` of each
//!    other at every mesh time; its last column is the end-time line. The five highlighted
//!    paths are sampled whole;
//! 3. the samples of the tracers asked for are made a block of time at a time, from the
//!    method's continuous output ([`crate::integrate::Sampler`]), and handed to a
//!    [`SampleSink`] (the MCAP recording) in time order.

use crate::flow::Flow;
use crate::integrate::{Goal, Sampler, Settings, Stats, Status, Traced, last_sample, trace};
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

/// The most samples a tracer may take.
pub const MAX_SAMPLES: f64 = 1e8;

/// The largest end time: log times are `t̃ × 1e9` ns, and Foxglove's timestamps hold seconds
/// in 32 bits (4.29e9).
pub const MAX_T_END: f64 = 4e9;

/// The smallest sample interval: samples closer than the recording's 1 ns would share a time.
pub const MIN_DT: f64 = 1e-9;

/// Samples made per block of time: the stream holds this many (plus the trail) per tracer.
pub const BLOCK_SAMPLES: usize = 256;

/// How many earlier samples each block carries before its first, for the playback trails.
pub const HISTORY_SAMPLES: usize = 64;

/// Columns (times) of the swept-surface mesh, at most, besides `t = 0`.
pub const MESH_COLUMNS: usize = 100;

/// The most points a highlighted path keeps (it is thinned evenly beyond that).
pub const HIGHLIGHT_POINTS: usize = 4000;

/// Bytes of memory a streamed tracer holds, with a margin: its pieces, two blocks of samples
/// with their trail, its surface rows and its share of the messages in flight. Measured peak
/// resident memory: 48 MiB for 1,000 small tracers × 2,001 samples, 324 MiB for 10,000.
const BYTES_PER_TRACER: u64 = 40_000;
/// Memory a release holds whatever its size: the wave, the writer's chunk and its compressor.
const BYTES_FIXED: u64 = 64 << 20;
/// Bytes a sample takes in the recording (compressed; measured 60-70 on 1,000 × 2,001), with a
/// margin.
pub const FILE_BYTES_PER_SAMPLE: u64 = 100;
/// Bytes each species' messages at one sample time take besides their samples (headers, the
/// point cloud's fields and pose; measured 330), with a margin.
pub const FILE_BYTES_PER_FRAME: u64 = 500;

impl Release {
    /// Samples per tracer, `t = 0, dt, ..., t_end` (at most [`MAX_SAMPLES`] + 1; see
    /// `PathsSpec::validate`).
    pub fn samples(&self) -> usize {
        last_sample(self.t_end, self.dt).min(MAX_SAMPLES as usize) + 1
    }

    /// Memory the release needs while it runs, at most (its surface refined to the cap), or
    /// `None` when the count overflows.
    pub fn memory_needed(&self) -> Option<u64> {
        let species = self.species.len() as u64;
        let tracers = species.checked_mul(self.tracers as u64)?;
        // The refined surface at its cap: rows of (x, y, z) at every mesh time; and its mesh
        // message at most (2,000 rows, about 200 bytes a vertex while it is built).
        let surface = species.checked_mul(
            END_LINE_CAP as u64 * (MESH_COLUMNS as u64 + 1) * 24
                + 2000 * (MESH_COLUMNS as u64 + 1) * 200,
        )?;
        tracers
            .checked_mul(BYTES_PER_TRACER)?
            .checked_add(surface)?
            .checked_add(BYTES_FIXED)
    }

    /// Samples of every tracer, or `None` when the count overflows.
    pub fn total_samples(&self) -> Option<u64> {
        (self.species.len() as u64)
            .checked_mul(self.tracers as u64)?
            .checked_mul(self.samples() as u64)
    }

    /// The size the recording will have, about, or `None` when it overflows.
    pub fn file_needed(&self) -> Option<u64> {
        // Two messages per species and sample time, each with its record header, and the
        // point cloud's field list; then the scene messages.
        let frames = (self.species.len() as u64).checked_mul(self.samples() as u64)?;
        self.total_samples()?
            .checked_mul(FILE_BYTES_PER_SAMPLE)?
            .checked_add(frames.checked_mul(FILE_BYTES_PER_FRAME)?)?
            .checked_add(self.species.len() as u64 * (32 << 20))
    }
}

/// A release too large for this machine: for its memory, or for the disk it is written to.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoomError {
    #[error(
        "paths.tracers = {tracers}: {species} species × {tracers} tracers would need {} of memory; this machine has {}",
        need.map_or("more than 16 EiB".into(), human_bytes),
        human_bytes(*available)
    )]
    Memory {
        species: usize,
        tracers: usize,
        need: Option<u64>,
        available: u64,
    },
    #[error(
        "paths.dt = {dt}: {species} species × {tracers} tracers × {samples} samples would make a recording of about {}; the output folder's disk has {} free",
        need.map_or("more than 16 EiB".into(), human_bytes),
        human_bytes(*available)
    )]
    Disk {
        dt: f64,
        species: usize,
        tracers: usize,
        samples: usize,
        need: Option<u64>,
        available: u64,
    },
}

impl Release {
    /// Refuses a release that would not fit in `available` bytes of memory.
    pub fn check_memory(&self, available: u64) -> Result<(), RoomError> {
        let need = self.memory_needed();
        if need.is_none_or(|n| n > available) {
            return Err(RoomError::Memory {
                species: self.species.len(),
                tracers: self.tracers,
                need,
                available,
            });
        }
        Ok(())
    }

    /// Refuses a release whose recording would not fit in `available` bytes of disk.
    pub fn check_disk(&self, available: u64) -> Result<(), RoomError> {
        let need = self.file_needed();
        if need.is_none_or(|n| n > available) {
            return Err(RoomError::Disk {
                dt: self.dt,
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

/// The surface swept out by a species' release line: `points[r][c]` is where the tracer
/// released at `starts[r]` is at `t = times[c]`, as `(x, y, z)`. Rows are in release order and
/// hold the tracers asked for and those added to refine it; only tracers that reached the end
/// time are rows.
#[derive(Debug, Clone, Serialize)]
pub struct Surface {
    pub times: Vec<f64>,
    pub starts: Vec<f64>,
    pub points: Vec<Vec<[f64; 3]>>,
}

impl Surface {
    /// Rows that keep every face within `gap` in `(y, z)`: from the first, each next kept row
    /// is the farthest one still within `gap` of it at every time (the rows between lie in
    /// the face). The last row is always kept. With `gap >= MESH_GAP·W` the refined surface
    /// loses no row a face would need.
    pub fn merged_rows(&self, gap: f64) -> Vec<usize> {
        let n = self.points.len();
        let close = |a: usize, b: usize| {
            self.points[a]
                .iter()
                .zip(&self.points[b])
                .all(|(p, q)| self::gap(p, q) <= gap)
        };
        let mut rows = Vec::new();
        let mut r = 0;
        while r < n {
            rows.push(r);
            let mut next = r + 1;
            while next + 1 < n && close(r, next + 1) {
                next += 1;
            }
            r = next;
        }
        if n > 0 && rows.last() != Some(&(n - 1)) {
            rows.push(n - 1);
        }
        rows
    }

    /// Triangles over the rows `rows` (indices into [`Surface::points`]), as index triples into
    /// the vertices of those rows, row-major: two per quad between neighbouring kept rows and
    /// columns.
    pub fn triangles_over(&self, rows: usize) -> Vec<[usize; 3]> {
        let n = self.times.len();
        let mut t = Vec::with_capacity(2 * rows.saturating_sub(1) * n);
        for r in 1..rows {
            for c in 1..n {
                let (a, b) = ((r - 1) * n + c - 1, r * n + c - 1);
                t.push([a, b, b + 1]);
                t.push([a, b + 1, a + 1]);
            }
        }
        t
    }
}

fn gap(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (a[1] - b[1]).hypot(a[2] - b[2])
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
    /// The five highlighted tracers (see [`PathsData::highlighted`]), and their paths as
    /// `(x, y, z)` at `t = k·highlight_stride·dt` (and the last sample).
    pub highlighted: [usize; 5],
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

/// The largest gap allowed between neighbouring rows of the surface at any mesh time (and so
/// between points of the end-time line), as a share of W.
pub const END_LINE_GAP: f64 = 0.01;
/// The largest gap allowed between neighbouring rows of the surface before the end time, as a
/// share of W: faces of the mesh are at most this wide.
pub const MESH_GAP: f64 = 0.04;
/// The most tracers added to refine one species' surface.
pub const END_LINE_CAP: usize = 20_000;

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
    pub species: Vec<SpeciesPaths>,
    /// Wall time of the run, seconds: integration, samples and handing them to the sink.
    pub seconds: f64,
}

impl PathsData {
    /// Where the release line of `sp` is at the end time, refined (see
    /// [`SpeciesPaths::end_line`]), in release order.
    pub fn end_line<'a>(&self, sp: &'a SpeciesPaths) -> &'a [[f64; 3]] {
        &sp.end_line
    }

    /// The five highlighted tracers of figures 13/14 and 16/17 (see [`highlighted`]).
    pub fn highlighted(&self, sp: &SpeciesPaths) -> [usize; 5] {
        sp.highlighted
    }
}

/// The five highlighted tracers of figures 13/14 and 16/17 among `starts`, in the paper's colour
/// order (magenta, yellow, cyan, white, green): from the cell edge towards the centre (bulk),
/// `ỹ_A` (small) or `ỹ_C` (large).
pub fn highlighted(
    species: Species,
    wave: Option<&Wave>,
    width: f64,
    starts: &[f64],
) -> [usize; 5] {
    let (edge, target) = match (species, wave) {
        (Species::Small, Some(w)) => (0.0, w.xi_a),
        (Species::Large, Some(w)) => (width, w.xi_c),
        _ => (0.0, 0.5 * width),
    };
    let fractions = [0.03, 0.3, 0.55, 0.8, 0.97];
    fractions.map(|f| {
        let y = edge + (target - edge) * f;
        starts
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - y).abs().total_cmp(&(b.1 - y).abs()))
            .map(|(i, _)| i)
            .unwrap_or(0)
    })
}

/// A block of samples handed to a [`SampleSink`]: for species `s` and tracer `i`,
/// `rows[s][i][j]` is `(x, y, z)` at `t = (k0 - lead + j)·dt`. A row is shorter where its
/// tracer's run failed; `lead` earlier samples come first, for trails.
pub struct Frames<'a> {
    pub k0: usize,
    /// Samples in the block proper, `k0 .. k0 + len`.
    pub len: usize,
    pub lead: usize,
    pub dt: f64,
    pub species: &'a [Species],
    pub rows: &'a [Vec<Vec<[f64; 3]>>],
}

/// Where the samples of a release go: first what the release knows before its samples (the
/// surface, the end-time line, the highlighted paths), then the samples in time order, a block
/// at a time.
pub trait SampleSink {
    fn begin(&mut self, data: &PathsData) -> Result<(), SinkError>;
    fn frames(&mut self, frames: &Frames) -> Result<(), SinkError>;
}

/// A sink that keeps nothing (a release run for its figures alone).
pub struct Discard;

impl SampleSink for Discard {
    fn begin(&mut self, _: &PathsData) -> Result<(), SinkError> {
        Ok(())
    }
    fn frames(&mut self, _: &Frames) -> Result<(), SinkError> {
        Ok(())
    }
}

/// Why a sink could not take its samples.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SinkError(pub String);

/// Why a release could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReleaseError {
    #[error(transparent)]
    Wave(#[from] WaveError),
    #[error(transparent)]
    Room(#[from] RoomError),
    #[error("recording: {0}")]
    Sink(#[from] SinkError),
}

/// A surface row: `(x, y, z)` at every mesh time.
type Row = Vec<[f64; 3]>;

/// A run's state rotated into `(x, y, z)`.
fn xyz(s: &crate::integrate::State<3>) -> [f64; 3] {
    [s[2], s[0], s[1]]
}

/// One tracer's surface row: where it is at every mesh time (the run's marks, then its end),
/// or `None` if its run failed.
fn surface_row(traced: &Traced<3>, stride: usize, last: usize, width: f64) -> Option<Row> {
    if traced.run.status != Status::Ok {
        return None;
    }
    let mut row: Vec<[f64; 3]> = traced
        .marks()
        .iter()
        .enumerate()
        .filter(|(j, _)| j * stride < last)
        .map(|(_, s)| xyz(s))
        .collect();
    row.push(xyz(&traced.run.state));
    row.iter().all(|p| in_cell(p, width)).then_some(row)
}

/// Whether `(x, y, z)` is finite and in the cell, `0 <= y <= W`, `0 <= z <= 1` (within 1e-6 of
/// its size): a path outside it was stepped too coarsely.
pub fn in_cell(p: &[f64; 3], width: f64) -> bool {
    p[0].is_finite() && crate::flow::in_cell(p[1], p[2], width)
}

/// Runs a tracer to the end time with marks at the mesh times (every `stride` samples), and
/// its surface row. A run that ended well but whose path left the cell is `left-cell`.
fn mesh_row(
    tracer: &Tracer,
    settings: &Settings,
    y0: f64,
    (t_end, dt): (f64, f64),
    (stride, last): (usize, usize),
) -> (Traced<3>, Option<Row>) {
    let mut t = trace::<3, 4>(
        tracer,
        y0,
        settings,
        Goal::Until(t_end),
        Some(dt * stride as f64),
    );
    let row = surface_row(&t, stride, last, tracer.cell().width);
    if row.is_none() && t.run.status == Status::Ok {
        t.run.status = Status::LeftCell;
    }
    (t, row)
}

/// Mesh columns: grid indices `0, stride, 2·stride, …` below `last`, then `last`.
fn mesh_columns(last: usize) -> (usize, Vec<usize>) {
    let stride = last.div_ceil(MESH_COLUMNS).max(1);
    let mut cols: Vec<usize> = (0..last).step_by(stride).collect();
    cols.push(last);
    (stride, cols)
}

/// A refined surface: its rows, whether the cap stopped it, its work, the gaps it could not
/// close (neighbours whose release points are a rounding apart: the flow map jumps there) and
/// the added tracers whose runs failed.
struct Refined {
    rows: Vec<(f64, Option<Row>)>,
    capped: bool,
    stats: Stats,
    gaps: usize,
    failed: usize,
}

/// Refines `rows` (release point, surface row or `None` for a failed run) by adding a tracer
/// midway between neighbours more than `END_LINE_GAP·W` apart at the end time (or
/// `MESH_GAP·W` before it), until none are or [`END_LINE_CAP`] tracers were added. The added
/// tracers are not sampled otherwise.
fn refine(
    tracer: &Tracer,
    settings: &Settings,
    t_end: f64,
    dt: f64,
    (stride, last): (usize, usize),
    mut rows: Vec<(f64, Option<Row>)>,
) -> Refined {
    let limit = END_LINE_GAP * tracer.cell().width;
    // The end-time line within `END_LINE_GAP·W`, every earlier column within `MESH_GAP·W`.
    let mesh = MESH_GAP * tracer.cell().width;
    let far = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        let n = a.len().min(b.len());
        n > 0
            && (gap(&a[n - 1], &b[n - 1]) > limit
                || a[..n - 1].iter().zip(b).any(|(p, q)| gap(p, q) > mesh))
    };
    let mut added = 0;
    let mut stats = Stats::default();
    let mut failed = 0;
    let finish = |rows: Vec<(f64, Option<Row>)>, capped, stats, failed| {
        let gaps = rows
            .windows(2)
            .filter(|w| matches!((&w[0].1, &w[1].1), (Some(a), Some(b)) if far(a, b)))
            .count();
        Refined {
            rows,
            capped,
            stats,
            gaps,
            failed,
        }
    };
    loop {
        let mids: Vec<f64> = rows
            .windows(2)
            .filter_map(|w| match (&w[0], &w[1]) {
                ((y0, Some(a)), (y1, Some(b))) if far(a, b) => {
                    let m = 0.5 * (y0 + y1);
                    (m > *y0 && m < *y1).then_some(m)
                }
                _ => None,
            })
            .collect();
        if mids.is_empty() {
            return finish(rows, false, stats, failed);
        }
        if added + mids.len() > END_LINE_CAP {
            return finish(rows, true, stats, failed);
        }
        added += mids.len();
        let new: Vec<(f64, Option<Row>, Stats)> = mids
            .par_iter()
            .map(|&y0| {
                let (t, row) = mesh_row(tracer, settings, y0, (t_end, dt), (stride, last));
                (y0, row, t.run.stats)
            })
            .collect();
        for n in &new {
            stats += n.2;
        }
        failed += new.iter().filter(|n| n.1.is_none()).count();
        rows.extend(new.into_iter().map(|(y, r, _)| (y, r)));
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
}

/// A highlighted path from its run of stage 1, thinned to every `stride`-th sample and the last.
fn highlight_path(
    t: Traced<3>,
    tracer: &Tracer,
    settings: &Settings,
    (t_end, dt): (f64, f64),
    stride: usize,
) -> (Vec<[f64; 3]>, Stats) {
    let ok = t.run.status == Status::Ok;
    let end = xyz(&t.run.state);
    let mut sampler = t.sampler(tracer, settings, dt * stride as f64);
    let mut out = Vec::new();
    let _ = sampler.until(usize::MAX, &mut out);
    let stats = sampler.stats();
    let mut path: Vec<[f64; 3]> = out.iter().map(xyz).collect();
    // The end itself, once, unless the last thinned sample is the end.
    let last = last_sample(t_end, dt);
    if ok && !path.is_empty() && (path.len() - 1) * stride != last {
        path.push(end);
    }
    // Only the part inside the cell (a path stepped too coarsely leaves it).
    let inside = path
        .iter()
        .take_while(|p| in_cell(p, tracer.cell().width))
        .count();
    path.truncate(inside);
    (path, stats)
}

impl Release {
    /// Integrates every tracer in parallel and hands its samples to `sink` in time order, a
    /// block of time at a time. A release that would not fit in `memory_available` bytes is
    /// refused before any work.
    pub fn run(
        &self,
        flow: &Flow,
        memory_available: u64,
        observer: &dyn Observer,
        sink: &mut (dyn SampleSink + Send),
    ) -> Result<PathsData, ReleaseError> {
        self.check_memory(memory_available)?;
        let start = std::time::Instant::now();
        let needs_wave = self.species.iter().any(|s| *s != Species::Bulk);
        let wave = if needs_wave {
            Some(Wave::solve(flow.lambda, flow.width, flow.small_fraction)?)
        } else {
            None
        };
        let samples = self.samples();
        let last = samples - 1;
        let (stride, cols) = mesh_columns(last);
        let highlight_stride = samples.div_ceil(HIGHLIGHT_POINTS).max(1);
        let tracers: Vec<Tracer> = self
            .species
            .iter()
            .map(|&sp| Tracer::new(sp, wave, flow.cell()))
            .collect();
        let n = self.tracers as u64 * self.species.len() as u64;
        // Stages 1 and 2: runs, the refined surface and the highlighted paths.
        observer.begin("paths: runs and surface", n);
        let mut species = Vec::new();
        let mut traced: Vec<Vec<Traced<3>>> = Vec::new();
        for (&sp, tracer) in self.species.iter().zip(&tracers) {
            let starts = tracer.even_starts(self.tracers);
            let rows: Vec<(f64, Option<Row>, Stats, Traced<3>)> = starts
                .par_iter()
                .map(|&y0| {
                    let (t, row) = mesh_row(
                        tracer,
                        &self.settings,
                        y0,
                        (self.t_end, self.dt),
                        (stride, last),
                    );
                    observer.advance(1);
                    (y0, row, t.run.stats, t)
                })
                .collect();
            let mut stats: Stats = rows.iter().map(|r| r.2).sum();
            let status: Vec<Status> = rows.iter().map(|r| r.3.run.status).collect();
            let (rows, runs): (Vec<_>, Vec<Traced<3>>) =
                rows.into_iter().map(|r| ((r.0, r.1), r.3)).unzip();
            let refined = refine(
                tracer,
                &self.settings,
                self.t_end,
                self.dt,
                (stride, last),
                rows,
            );
            stats += refined.stats;
            let capped = refined.capped;
            let rows = refined.rows;
            let (s_starts, points): (Vec<f64>, Vec<Vec<[f64; 3]>>) = rows
                .into_iter()
                .filter_map(|(y, r)| r.map(|r| (y, r)))
                .unzip();
            let end_line = points.iter().filter_map(|r| r.last().copied()).collect();
            let highlighted = highlighted(sp, wave.as_ref(), flow.width, &starts);
            let hl: Vec<(Vec<[f64; 3]>, Stats)> = highlighted
                .par_iter()
                .map(|&i| {
                    highlight_path(
                        runs[i].clone(),
                        tracer,
                        &self.settings,
                        (self.t_end, self.dt),
                        highlight_stride,
                    )
                })
                .collect();
            traced.push(runs);
            for h in &hl {
                stats += h.1;
            }
            species.push(SpeciesPaths {
                species: sp,
                starts,
                reached: Vec::new(),
                status,
                stats,
                highlighted,
                highlight_paths: hl.into_iter().map(|h| h.0).collect(),
                highlight_stride,
                surface: Surface {
                    times: cols.iter().map(|&k| k as f64 * self.dt).collect(),
                    starts: s_starts,
                    points,
                },
                end_line,
                end_line_capped: capped,
                gaps_left: refined.gaps,
                refine_failed: refined.failed,
            });
        }
        observer.end();
        let mut data = PathsData {
            lambda: flow.lambda,
            width: flow.width,
            small_fraction: flow.small_fraction,
            wave,
            settings: self.settings,
            dt: self.dt,
            t_end: self.t_end,
            samples,
            species,
            seconds: 0.0,
        };
        sink.begin(&data)?;
        // Stage 3: the stream, from the runs of stage 1.
        observer.begin("paths: samples", samples as u64);
        let mut samplers: Vec<Vec<(Sampler<'_, 3>, Status)>> = traced
            .into_iter()
            .zip(&tracers)
            .map(|(runs, tracer)| {
                runs.into_iter()
                    .map(|t| {
                        let status = t.run.status;
                        (t.sampler(tracer, &self.settings, self.dt), status)
                    })
                    .collect()
            })
            .collect();
        // Block b+1 is sampled while block b is handed to the sink (encoded and written).
        let mut current = sample_block(&mut samplers, None, 0, BLOCK_SAMPLES.min(samples));
        loop {
            let (k0, len, lead) = current.0;
            let frames = Frames {
                k0,
                len,
                lead,
                dt: self.dt,
                species: &self.species,
                rows: &current.1,
            };
            let next_k0 = k0 + len;
            if next_k0 >= samples {
                sink.frames(&frames)?;
                observer.advance(len as u64);
                break;
            }
            let next_len = BLOCK_SAMPLES.min(samples - next_k0);
            let (r, next) = rayon::join(
                || sink.frames(&frames),
                || sample_block(&mut samplers, Some(&current), next_k0, next_len),
            );
            r?;
            observer.advance(len as u64);
            current = next;
        }
        for (sp, sps) in data.species.iter_mut().zip(&samplers) {
            for (i, (sampler, status)) in sps.iter().enumerate() {
                sp.reached.push(sampler.next());
                sp.stats += sampler.stats();
                if sp.status[i] == Status::Ok {
                    sp.status[i] = *status;
                }
            }
        }
        observer.end();
        data.seconds = start.elapsed().as_secs_f64();
        Ok(data)
    }
}

/// A block of samples: where it starts, its length and its lead, and for species `s` and tracer
/// `i` the samples from `k0 - lead` on (see [`Frames`]).
type Block = ((usize, usize, usize), Vec<Vec<Vec<[f64; 3]>>>);

/// Samples `k0 .. k0 + len` of every tracer, after the last samples of `previous` as the lead.
/// A tracer whose run failed stops where it did.
fn sample_block(
    samplers: &mut [Vec<(Sampler<'_, 3>, Status)>],
    previous: Option<&Block>,
    k0: usize,
    len: usize,
) -> Block {
    let lead = HISTORY_SAMPLES.min(k0);
    let rows = samplers
        .iter_mut()
        .enumerate()
        .map(|(s, sps)| {
            sps.par_iter_mut()
                .enumerate()
                .map(|(i, (sampler, status))| {
                    let mut row = Vec::with_capacity(lead + len);
                    if let Some(((pk0, _, plead), prows)) = previous {
                        // The previous row starts at `pk0 - plead`: keep its last `lead` samples.
                        let from = (k0 - lead) - (pk0 - plead);
                        row.extend(prows[s][i].iter().skip(from));
                    }
                    let mut out = Vec::with_capacity(len);
                    if let Err(e) = sampler.until(k0 + len - 1, &mut out)
                        && *status == Status::Ok
                    {
                        *status = e;
                    }
                    row.extend(out.iter().map(xyz));
                    row
                })
                .collect()
        })
        .collect();
    ((k0, len, lead), rows)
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
