//! A release run in its three stages: every tracer to the end time, the refined surface and
//! the highlighted paths (here), then the stream of samples ([`super::stream`]).

use super::stream::{first_block, samplers, stream};
use super::surface::{Surface, mesh_columns, mesh_row, refine};
use super::{PathsData, Release, ReleaseError, Row, SampleSink, SpeciesPaths, in_cell, xyz};
use crate::flow::Flow;
use crate::integrate::{Settings, Stats, Status, Traced, last_sample};
use crate::observe::Observer;
use crate::tracer::{Species, Tracer, wave_for};
use crate::wave::Wave;
use rayon::prelude::*;

/// The most points a highlighted path keeps (it is thinned evenly beyond that).
pub const HIGHLIGHT_POINTS: usize = 4000;

/// The five highlighted tracers of figures 13/14 and 16/17 among `starts`, in the paper's colour
/// order (magenta, yellow, cyan, white, green): from the cell edge towards the centre (bulk),
/// `ỹ_A` (small) or `ỹ_C` (large). Each once: a release of few tracers has fewer (three
/// tracers were highlighted five times, the same path drawn in several colours).
pub fn highlighted(
    species: Species,
    wave: Option<&Wave>,
    width: f64,
    starts: &[f64],
) -> Vec<usize> {
    let (edge, target) = match (species, wave) {
        (Species::Small, Some(w)) => (0.0, w.xi_a),
        (Species::Large, Some(w)) => (width, w.xi_c),
        _ => (0.0, 0.5 * width),
    };
    let fractions = [0.03, 0.3, 0.55, 0.8, 0.97];
    let mut chosen: Vec<usize> = Vec::new();
    for f in fractions {
        let y = edge + (target - edge) * f;
        let nearest = starts
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - y).abs().total_cmp(&(b.1 - y).abs()))
            .map(|(i, _)| i);
        if let Some(i) = nearest
            && !chosen.contains(&i)
        {
            chosen.push(i);
        }
    }
    chosen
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

/// What stage 1 leaves of one species: its release points, every tracer's surface row and
/// status, the work, and the runs of the highlighted tracers (the stream takes the others).
struct Stage1 {
    species: Species,
    starts: Vec<f64>,
    rows: Vec<(f64, Option<Row>)>,
    status: Vec<Status>,
    stats: Stats,
    highlighted: Vec<usize>,
    highlight_runs: Vec<Traced<3>>,
}

impl Release {
    /// Integrates every tracer in parallel and hands its samples to `sink` in time order, a
    /// block of time at a time. A release that would not fit in `memory_available` bytes is
    /// refused before any work.
    ///
    /// The first block of samples is made while the surface is refined and the line measured:
    /// their last tracers leave a core idle, and the samples need only the runs of stage 1.
    pub fn run(
        &self,
        flow: &Flow,
        memory_available: u64,
        observer: &dyn Observer,
        sink: &mut (dyn SampleSink + Send),
    ) -> Result<PathsData, ReleaseError> {
        self.check_memory(memory_available)?;
        let start = std::time::Instant::now();
        let wave = wave_for(&self.species, flow)?;
        let tracers: Vec<Tracer> = self
            .species
            .iter()
            .map(|&sp| Tracer::new(sp, wave, flow.cell()))
            .collect();
        let n = self.tracers as u64 * self.species.len() as u64;
        // Stage 1: every tracer's run and surface row.
        observer.begin("paths: runs and surface", n);
        let (stage1, runs): (Vec<Stage1>, Vec<Vec<Traced<3>>>) = self
            .species
            .iter()
            .zip(&tracers)
            .map(|(&sp, tracer)| self.stage_one(sp, tracer, wave.as_ref(), observer))
            .unzip();
        let mut samplers = samplers(self, runs, &tracers);
        // Stage 2, the refined surface and the highlighted paths, and the released line's
        // measures, beside the first block of samples.
        let ((species, line, line_seconds), first) = rayon::join(
            || {
                let species: Vec<SpeciesPaths> = stage1
                    .into_iter()
                    .zip(&tracers)
                    .map(|(one, tracer)| self.stage_two(one, tracer))
                    .collect();
                // The released line's measures, timed: they are promised to cost little
                // beside the release (the loops of its starts, then sums over the surface).
                let line_start = std::time::Instant::now();
                let line = species
                    .iter()
                    .zip(&tracers)
                    .map(|(sp, tracer)| {
                        crate::line::measure(
                            sp,
                            tracer,
                            &self.settings,
                            self.dt,
                            (self.resolution, self.end_gap()),
                        )
                    })
                    .collect();
                (species, line, line_start.elapsed().as_secs_f64())
            },
            || first_block(&mut samplers, self.samples()),
        );
        observer.end();
        let mut data = PathsData {
            lambda: flow.lambda,
            width: flow.width,
            small_fraction: flow.small_fraction,
            wave,
            settings: self.settings,
            dt: self.dt,
            t_end: self.t_end,
            samples: self.samples(),
            refine_cap: self.refine_cap.min(super::END_LINE_CAP),
            resolution: self.resolution,
            line,
            line_seconds,
            species,
            seconds: 0.0,
        };
        // Stage 3: the stream, from the runs of stage 1.
        stream(self, &mut data, samplers, first, observer, sink)?;
        data.seconds = start.elapsed().as_secs_f64();
        Ok(data)
    }

    /// Stage 1 for one species: every tracer run to the end time with its surface row; the
    /// runs, for the stream (the highlighted tracers' are kept for their paths too).
    fn stage_one(
        &self,
        sp: Species,
        tracer: &Tracer,
        wave: Option<&Wave>,
        observer: &dyn Observer,
    ) -> (Stage1, Vec<Traced<3>>) {
        let last = self.samples() - 1;
        let (stride, _) = mesh_columns(last);
        let times = (self.t_end, self.dt);
        let one_pass = self.one_pass();
        let starts = tracer.even_starts(self.tracers);
        let rows: Vec<(f64, Option<Row>, Stats, Traced<3>)> = starts
            .par_iter()
            .map(|&y0| {
                let (t, row) =
                    mesh_row(tracer, &self.settings, y0, times, (stride, last), one_pass);
                observer.advance(1);
                (y0, row, t.run.stats, t)
            })
            .collect();
        let stats: Stats = rows.iter().map(|r| r.2).sum();
        let status: Vec<Status> = rows.iter().map(|r| r.3.run.status).collect();
        let (rows, runs): (Vec<_>, Vec<Traced<3>>) =
            rows.into_iter().map(|r| ((r.0, r.1), r.3)).unzip();
        let highlighted = highlighted(sp, wave, tracer.cell().width, &starts);
        let highlight_runs = highlighted.iter().map(|&i| runs[i].clone()).collect();
        let one = Stage1 {
            species: sp,
            starts,
            rows,
            status,
            stats,
            highlighted,
            highlight_runs,
        };
        (one, runs)
    }

    /// Stage 2 for one species: the surface refined and the highlighted paths sampled from
    /// their runs.
    fn stage_two(&self, one: Stage1, tracer: &Tracer) -> SpeciesPaths {
        let samples = self.samples();
        let last = samples - 1;
        let (stride, cols) = mesh_columns(last);
        let highlight_stride = samples.div_ceil(HIGHLIGHT_POINTS).max(1);
        let times = (self.t_end, self.dt);
        let mut stats = one.stats;
        let refined = refine(
            tracer,
            &self.settings,
            times,
            (stride, last),
            one.rows,
            (self.refine_cap, self.resolution, self.end_gap()),
        );
        stats += refined.stats;
        let (s_starts, points): (Vec<f64>, Vec<Vec<[f64; 3]>>) = refined
            .rows
            .into_iter()
            .filter_map(|(y, r)| r.map(|r| (y, r)))
            .unzip();
        let end_line = points.iter().filter_map(|r| r.last().copied()).collect();
        let hl: Vec<(Vec<[f64; 3]>, Stats)> = one
            .highlight_runs
            .into_par_iter()
            .map(|run| highlight_path(run, tracer, &self.settings, times, highlight_stride))
            .collect();
        for h in &hl {
            stats += h.1;
        }
        SpeciesPaths {
            species: one.species,
            starts: one.starts,
            reached: Vec::new(),
            status: one.status,
            stats,
            highlighted: one.highlighted,
            highlight_paths: hl.into_iter().map(|h| h.0).collect(),
            highlight_stride,
            surface: Surface {
                times: cols.iter().map(|&k| k as f64 * self.dt).collect(),
                starts: s_starts,
                points,
            },
            end_line,
            end_line_capped: refined.capped,
            gaps_left: refined.gaps,
            refine_failed: refined.failed,
        }
    }
}
