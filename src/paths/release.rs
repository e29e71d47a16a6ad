//! A release run in its three stages: every tracer to the end time, the refined surface and
//! the highlighted paths (here), then the stream of samples ([`super::stream`]).

use super::stream::stream;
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
        let wave = wave_for(&self.species, flow)?;
        let tracers: Vec<Tracer> = self
            .species
            .iter()
            .map(|&sp| Tracer::new(sp, wave, flow.cell()))
            .collect();
        let n = self.tracers as u64 * self.species.len() as u64;
        // Stages 1 and 2: runs, the refined surface and the highlighted paths.
        observer.begin("paths: runs and surface", n);
        let (species, runs): (Vec<SpeciesPaths>, Vec<Vec<Traced<3>>>) = self
            .species
            .iter()
            .zip(&tracers)
            .map(|(&sp, tracer)| self.species_paths(sp, tracer, wave.as_ref(), observer))
            .unzip();
        observer.end();
        // The released line's measures, timed: they are promised to cost little beside the
        // release (the loops of its starts, then sums over the surface).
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
        let line_seconds = line_start.elapsed().as_secs_f64();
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
        sink.begin(&data)?;
        // Stage 3: the stream, from the runs of stage 1.
        stream(self, &mut data, runs, &tracers, observer, sink)?;
        data.seconds = start.elapsed().as_secs_f64();
        Ok(data)
    }

    /// Stages 1 and 2 for one species: every tracer run to the end time with its surface row,
    /// the surface refined, the highlighted paths sampled from their runs; and the runs, for
    /// the stream.
    fn species_paths(
        &self,
        sp: Species,
        tracer: &Tracer,
        wave: Option<&Wave>,
        observer: &dyn Observer,
    ) -> (SpeciesPaths, Vec<Traced<3>>) {
        let samples = self.samples();
        let last = samples - 1;
        let (stride, cols) = mesh_columns(last);
        let highlight_stride = samples.div_ceil(HIGHLIGHT_POINTS).max(1);
        let times = (self.t_end, self.dt);
        let starts = tracer.even_starts(self.tracers);
        let rows: Vec<(f64, Option<Row>, Stats, Traced<3>)> = starts
            .par_iter()
            .map(|&y0| {
                let (t, row) = mesh_row(tracer, &self.settings, y0, times, (stride, last));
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
            times,
            (stride, last),
            rows,
            (self.refine_cap, self.resolution, self.end_gap()),
        );
        stats += refined.stats;
        let (s_starts, points): (Vec<f64>, Vec<Vec<[f64; 3]>>) = refined
            .rows
            .into_iter()
            .filter_map(|(y, r)| r.map(|r| (y, r)))
            .unzip();
        let end_line = points.iter().filter_map(|r| r.last().copied()).collect();
        let highlighted = highlighted(sp, wave, tracer.cell().width, &starts);
        let hl: Vec<(Vec<[f64; 3]>, Stats)> = highlighted
            .par_iter()
            .map(|&i| {
                highlight_path(
                    runs[i].clone(),
                    tracer,
                    &self.settings,
                    times,
                    highlight_stride,
                )
            })
            .collect();
        for h in &hl {
            stats += h.1;
        }
        let paths = SpeciesPaths {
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
            end_line_capped: refined.capped,
            gaps_left: refined.gaps,
            refine_failed: refined.failed,
        };
        (paths, runs)
    }
}
