//! Stage 3: the samples of every tracer, made a block of time at a time from the runs of stage
//! 1 and handed to a [`SampleSink`] in time order, the next block sampled while the sink takes
//! the last.

use super::{PathsData, Release, xyz};
use crate::integrate::{Sampler, Status, Traced};
use crate::observe::Observer;
use crate::tracer::{Species, Tracer};
use rayon::prelude::*;

/// Samples made per block of time: the stream holds this many (plus the trail) per tracer.
pub const BLOCK_SAMPLES: usize = 256;

/// How many earlier samples each block carries before its first, for the playback trails.
pub const HISTORY_SAMPLES: usize = 64;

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

/// Several sinks fed the same stream: each block goes to all of them at once (on the rayon
/// pool), so that a second format costs its own encoding time only where it is the slower one.
pub struct Tee<'a>(pub Vec<&'a mut (dyn SampleSink + Send)>);

impl SampleSink for Tee<'_> {
    fn begin(&mut self, data: &PathsData) -> Result<(), SinkError> {
        self.0.iter_mut().try_for_each(|s| s.begin(data))
    }
    fn frames(&mut self, frames: &Frames) -> Result<(), SinkError> {
        self.0.par_iter_mut().try_for_each(|s| s.frames(frames))
    }
}

/// Why a sink could not take its samples: the sink's own error, whole, with its causes.
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
pub struct SinkError(pub Box<dyn std::error::Error + Send + Sync>);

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

/// Hands the samples of `runs` (per species, per tracer: the runs of stage 1) to `sink` in time
/// order, and records in `data` how far each tracer's samples reached, their work, and how a
/// sampling that failed ended.
pub(super) fn stream(
    release: &Release,
    data: &mut PathsData,
    runs: Vec<Vec<Traced<3>>>,
    tracers: &[Tracer],
    observer: &dyn Observer,
    sink: &mut (dyn SampleSink + Send),
) -> Result<(), SinkError> {
    let samples = data.samples;
    observer.begin("paths: samples", samples as u64);
    let mut samplers: Vec<Vec<(Sampler<'_, 3>, Status)>> = runs
        .into_iter()
        .zip(tracers)
        .map(|(runs, tracer)| {
            runs.into_iter()
                .map(|t| {
                    let status = t.run.status;
                    (t.sampler(tracer, &release.settings, release.dt), status)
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
            dt: release.dt,
            species: &release.species,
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
    Ok(())
}
