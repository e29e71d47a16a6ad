//! Stage 3: the samples of every tracer, made a block of time at a time from the runs of stage
//! 1 and handed to a [`SampleSink`] in time order, the next block sampled while the sink takes
//! the last (the first while stage 2 refines the surface). A block is held by time
//! ([`ByTime`]), the order in which every sink reads it.

use super::{PathsData, Release, xyz};
use crate::integrate::{Sampler, State, Status, Traced};
use crate::observe::Observer;
use crate::tracer::{Species, Tracer};
use rayon::prelude::*;

/// Samples made per block of time: the stream holds this many (plus the trail) per tracer.
pub const BLOCK_SAMPLES: usize = 256;

/// How many earlier samples each block carries before its first, for the playback trails.
pub const HISTORY_SAMPLES: usize = 64;

/// A block of samples handed to a [`SampleSink`]: for species `s`, `blocks[s]` holds every
/// tracer's samples at `t = k·dt` for `k0 - lead <= k < k0 + len`, by time. A tracer whose run
/// failed has samples up to where it did; `lead` earlier samples come first, for trails.
pub struct Frames<'a> {
    pub k0: usize,
    /// Samples in the block proper, `k0 .. k0 + len`.
    pub len: usize,
    pub lead: usize,
    pub dt: f64,
    pub species: &'a [Species],
    pub blocks: &'a [ByTime],
}

/// One species' samples of a block, by time: the tracers at one sample time lie together,
/// since every sink reads them so (a recording's message, a table's batch of rows, a VTK file
/// are each one time). Read from rows of one tracer each, every sample of a time was a cache
/// miss, five for a playback point with its trail: the encoders took 15-17 % of a recording's
/// CPU, and 12-13 % held so.
#[derive(Debug, Clone, Default)]
pub struct ByTime {
    /// Grid index of the first time held, and of the first after the lead.
    base: usize,
    k0: usize,
    tracers: usize,
    /// Per tracer, the grid index past its last sample held (its samples are a prefix).
    ends: Vec<usize>,
    /// Tracer `i` at sample `k` is `points[(k - base)·tracers + i]`, where `k < ends[i]`.
    points: Vec<[f64; 3]>,
}

/// Sample times transposed at once, per task.
const TIMES_PER_TASK: usize = 16;

/// Tracers sampled before their rows are put in the block: what the rows hold besides it.
const TRACERS_PER_GROUP: usize = 256;

impl ByTime {
    /// Samples from grid index `base` on, one row per tracer.
    pub fn from_rows(base: usize, rows: &[Vec<[f64; 3]>]) -> ByTime {
        let len = rows.iter().map(Vec::len).max().unwrap_or(0);
        let mut block = ByTime::after(None, (base, base, len), rows.len());
        block.fill(0, rows, |p| *p);
        block
    }

    /// Room for the samples `k0 .. k0 + len` of `tracers` tracers (see [`ByTime::fill`]) after
    /// those of `previous` from `base` on, which it holds (`base .. k0`).
    fn after(
        previous: Option<&ByTime>,
        (base, k0, len): (usize, usize, usize),
        tracers: usize,
    ) -> ByTime {
        let n = tracers;
        let lead = k0 - base;
        let mut points = vec![[0.0; 3]; (lead + len) * n];
        let ends = match previous {
            Some(p) => {
                debug_assert!(p.base <= base && p.base + p.times() == k0 && p.tracers == n);
                let from = (base - p.base) * n;
                points[..lead * n].copy_from_slice(&p.points[from..from + lead * n]);
                p.ends.clone()
            }
            None => vec![k0; n],
        };
        ByTime {
            base,
            k0,
            tracers: n,
            ends,
            points,
        }
    }

    /// The new samples of tracers `first ..` (one row each, from the block's first new time
    /// on, shorter where a run failed), each `point(sample)`. A tracer with no new samples keeps
    /// where it ended.
    fn fill<R: AsRef<[T]> + Sync, T>(
        &mut self,
        first: usize,
        rows: &[R],
        point: impl Fn(&T) -> [f64; 3] + Sync,
    ) {
        let n = self.tracers;
        if n == 0 || rows.is_empty() {
            return;
        }
        self.points[(self.k0 - self.base) * n..]
            .par_chunks_mut(TIMES_PER_TASK * n)
            .enumerate()
            .for_each(|(c, chunk)| {
                let j0 = c * TIMES_PER_TASK;
                for (g, row) in rows.iter().enumerate() {
                    let row = row.as_ref();
                    for (dj, p) in row.iter().skip(j0).take(TIMES_PER_TASK).enumerate() {
                        chunk[dj * n + first + g] = point(p);
                    }
                }
            });
        for (g, row) in rows.iter().enumerate() {
            let row = row.as_ref();
            if !row.is_empty() {
                self.ends[first + g] = self.k0 + row.len();
            }
        }
    }

    /// Grid index of the first sample time held.
    pub fn base(&self) -> usize {
        self.base
    }

    /// Tracers of the species, whether or not they have samples here.
    pub fn tracers(&self) -> usize {
        self.tracers
    }

    /// Sample times held.
    pub fn times(&self) -> usize {
        self.points.len().checked_div(self.tracers).unwrap_or(0)
    }

    /// Tracer `i` at sample `k`, if it is held.
    pub fn get(&self, i: usize, k: usize) -> Option<&[f64; 3]> {
        (k >= self.base && k < self.ends[i])
            .then(|| &self.points[(k - self.base) * self.tracers + i])
    }

    /// Every tracer's entry at `k` (nothing where `k` is not held), whether it has a sample
    /// there or not.
    fn column(&self, k: usize) -> &[[f64; 3]] {
        let n = self.tracers;
        match k.checked_sub(self.base) {
            Some(j) if j < self.times() => &self.points[j * n..(j + 1) * n],
            _ => &[],
        }
    }

    /// The tracers with a sample at `k`, in release order, with their index.
    pub fn at(&self, k: usize) -> impl Iterator<Item = (usize, &[f64; 3])> {
        self.column(k)
            .iter()
            .zip(&self.ends)
            .enumerate()
            .filter(move |(_, (_, e))| k < **e)
            .map(|(i, (p, _))| (i, p))
    }

    /// The samples at `back` of the tracers with a sample at `k`, in release order: what
    /// trails behind them, if `back <= k` is held (a tracer that reaches `k` has every sample
    /// of the block before it).
    pub fn behind(&self, k: usize, back: usize) -> impl Iterator<Item = &[f64; 3]> {
        debug_assert!(back <= k);
        self.column(back)
            .iter()
            .zip(&self.ends)
            .filter(move |(_, e)| k < **e)
            .map(|(p, _)| p)
    }

    /// How many tracers have a sample at `k`.
    pub fn count_at(&self, k: usize) -> usize {
        if k < self.base || k >= self.base + self.times() {
            return 0;
        }
        self.ends.iter().filter(|&&e| k < e).count()
    }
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

/// A block of samples: where it starts, its length and its lead, and per species the samples
/// from `k0 - lead` on (see [`Frames`]).
type Block = ((usize, usize, usize), Vec<ByTime>);

/// Samples `k0 .. k0 + len` of every tracer, after the last samples of `previous` as the lead.
/// A tracer whose run failed stops where it did.
fn sample_block(
    samplers: &mut [Vec<(Sampler<'_, 3>, Status)>],
    previous: Option<&Block>,
    k0: usize,
    len: usize,
) -> Block {
    let lead = HISTORY_SAMPLES.min(k0);
    let blocks = samplers
        .iter_mut()
        .enumerate()
        .map(|(s, sps)| {
            let mut block =
                ByTime::after(previous.map(|p| &p.1[s]), (k0 - lead, k0, len), sps.len());
            // A group of tracers at a time, so that their rows wait for the block briefly.
            for (g, group) in sps.chunks_mut(TRACERS_PER_GROUP).enumerate() {
                let rows: Vec<Row> = group
                    .par_iter_mut()
                    .map(|(sampler, status)| {
                        let k_last = k0 + len - 1;
                        let (row, r) = if sampler.holds() {
                            let (held, r) = sampler.held(k_last);
                            (Row::Held(held), r)
                        } else {
                            let mut out = Vec::with_capacity(len);
                            let r = sampler.until(k_last, &mut out);
                            (Row::Made(out), r)
                        };
                        if let Err(e) = r
                            && *status == Status::Ok
                        {
                            *status = e;
                        }
                        row
                    })
                    .collect();
                block.fill(g * TRACERS_PER_GROUP, &rows, xyz);
            }
            block
        })
        .collect();
    ((k0, len, lead), blocks)
}

/// One tracer's new samples in a block: lent by a sampler that holds them (made in stage 1's
/// pass, and put in the block without a copy in between), or made now.
enum Row<'a> {
    Held(&'a [State<3>]),
    Made(Vec<State<3>>),
}

impl AsRef<[State<3>]> for Row<'_> {
    fn as_ref(&self) -> &[State<3>] {
        match self {
            Row::Held(s) => s,
            Row::Made(v) => v,
        }
    }
}

/// Every tracer's sampler, per species, with how its run ended.
pub(super) type Samplers<'a> = Vec<Vec<(Sampler<'a, 3>, Status)>>;

/// The samplers of `runs` (per species, per tracer: the runs of stage 1).
pub(super) fn samplers<'a>(
    release: &'a Release,
    runs: Vec<Vec<Traced<3>>>,
    tracers: &'a [Tracer],
) -> Samplers<'a> {
    runs.into_iter()
        .zip(tracers)
        .map(|(runs, tracer)| {
            runs.into_iter()
                .map(|t| {
                    let status = t.run.status;
                    (t.sampler(tracer, &release.settings, release.dt), status)
                })
                .collect()
        })
        .collect()
}

/// The first block of samples, which needs nothing but the runs.
pub(super) fn first_block(samplers: &mut Samplers<'_>, samples: usize) -> Block {
    sample_block(samplers, None, 0, BLOCK_SAMPLES.min(samples))
}

/// Begins `sink` with `data` and hands it the samples, from the `first` block on, in time
/// order; records in `data` how far each tracer's samples reached, their work, and how a
/// sampling that failed ended.
pub(super) fn stream(
    release: &Release,
    data: &mut PathsData,
    mut samplers: Samplers<'_>,
    first: Block,
    observer: &dyn Observer,
    sink: &mut (dyn SampleSink + Send),
) -> Result<(), SinkError> {
    let samples = data.samples;
    observer.begin("paths: samples", samples as u64);
    // The next block is sampled while the sink takes the last (with the beginning, whose scene
    // messages are encoded on one core, before the first): two blocks are held at a time.
    let mut current = first;
    let mut begun = false;
    loop {
        let (k0, len, lead) = current.0;
        let frames = Frames {
            k0,
            len,
            lead,
            dt: release.dt,
            species: &release.species,
            blocks: &current.1,
        };
        let take = |sink: &mut (dyn SampleSink + Send)| {
            if !begun {
                sink.begin(data)?;
            }
            sink.frames(&frames)
        };
        let next_k0 = k0 + len;
        if next_k0 >= samples {
            take(sink)?;
            observer.advance(len as u64);
            break;
        }
        let next_len = BLOCK_SAMPLES.min(samples - next_k0);
        let (r, next) = rayon::join(
            || take(sink),
            || sample_block(&mut samplers, Some(&current), next_k0, next_len),
        );
        r?;
        begun = true;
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
