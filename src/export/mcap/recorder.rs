//! The recorder: schemas, channels and the scene at the start, every block of samples encoded
//! on the rayon pool and written by a thread of its own, the metadata and the scene file at
//! the end.

use super::line::{LineMeasures, line_message};
use super::playback::{TRAIL_POINTS, TRAIL_SPAN, encode_cloud, is_frame};
use super::samples::{TracerSamples, encode_samples};
use super::{RecordError, log_time, metadata, scene_updates};
use crate::paths::{Frames, PathsData, SampleSink, SinkError};
use crate::tracer::Species;
use foxglove::Encode;
use foxglove::messages::{PointCloud, SceneUpdate};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// How the chunks of a recording are compressed.
///
/// Measured on 1,000 small tracers × 2,001 samples (2 cores): uncompressed 224 MiB in about
/// 0.6 s of encoding and writing, zstd 169 MiB in about 0.9 s, lz4 183 MiB in about 0.9 s. The
/// samples are binary floats, which compress by a quarter at most, so the default writes them
/// as they are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    #[default]
    None,
    Zstd,
    Lz4,
}

/// zstd level of the chunks.
const ZSTD_LEVEL: u32 = 1;

/// Uncompressed bytes per chunk: large enough for zstd's two workers to share a chunk.
pub(super) const CHUNK_BYTES: u64 = 4 << 20;

fn encode<T: Encode>(m: &T, size_hint: usize) -> Result<Vec<u8>, RecordError>
where
    T::Error: Send + Sync + 'static,
{
    let mut buf = Vec::with_capacity(m.encoded_len().unwrap_or(size_hint));
    m.encode(&mut buf)
        .map_err(|e| RecordError::Protobuf(Box::new(e)))?;
    Ok(buf)
}

fn add_schema<T: Encode, W: Write + Seek>(w: &mut mcap::Writer<W>) -> Result<u16, RecordError> {
    let s = T::get_schema().ok_or(RecordError::NoSchema(std::any::type_name::<T>()))?;
    Ok(w.add_schema(&s.name, &s.encoding, &s.data)?)
}

/// What a recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Recording {
    pub bytes: u64,
    pub messages: u64,
    /// Wall time spent encoding and writing, seconds.
    pub seconds: f64,
    /// Wall time of the whole block, from the first run to the file synced on disk (set by
    /// whoever closes the file; 0 until then).
    pub wall_seconds: f64,
}

/// Channels of a begun recording.
struct Channels {
    tracers: Vec<u16>,
    playback: Vec<u16>,
    /// Per species, its `/line` channel and its measures' encoded messages by sample index.
    line: Vec<(u16, BTreeMap<usize, Vec<u8>>)>,
    species: Vec<Species>,
    width: f64,
    wave: Option<crate::wave::Wave>,
    trail_stride: usize,
    /// A playback cloud every this many samples, and at the last ([`super::playback::is_frame`]).
    frame_stride: usize,
    last_sample: usize,
}

/// One sample time's messages, per species: the samples and, at a frame, the playback cloud.
type PerSpecies = Vec<(Vec<u8>, Option<Vec<u8>>)>;

/// A message ready to write.
struct Encoded {
    channel_id: u16,
    sequence: u32,
    log_time: u64,
    bytes: Vec<u8>,
}

/// Writes `m` to `w`.
fn put<W: Write + Seek>(w: &mut mcap::Writer<W>, m: &Encoded) -> Result<(), RecordError> {
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: m.channel_id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.log_time,
        },
        &m.bytes,
    )?;
    Ok(())
}

/// Batches of encoded messages in flight to the writer thread, at most: with the one being
/// encoded and the one being written they bound what the recording holds besides the samples.
const BATCHES_IN_FLIGHT: usize = 2;

/// Encoded bytes a batch holds, about: sample times are batched up to this (and at most 32).
const BATCH_BYTES: usize = 4 << 20;

/// Encoded bytes of one tracer at one sample time: its sample (about 42) and its playback
/// point with the trail (16 a point).
const BYTES_PER_TRACER_FRAME: usize = 42 + 16 * (TRAIL_POINTS + 1);

type Worker<W> = std::thread::JoinHandle<Result<mcap::Writer<W>, RecordError>>;

/// A recording written while the samples are made: [`SampleSink::begin`] writes the schemas,
/// the channels and the scene at `t̃ = 0`, [`SampleSink::frames`] every block of samples in time
/// order, and [`Recorder::finish`] the metadata and the scene file.
///
/// Messages are encoded on the rayon pool and written (compressed, checksummed) by a thread of
/// the recorder's own, so that writing overlaps the making of the next samples.
pub struct Recorder<W: Write + Seek + Send + 'static> {
    /// The writer until the stream starts; then it lives on the writer thread.
    w: Option<mcap::Writer<W>>,
    tx: Option<std::sync::mpsc::SyncSender<Vec<Encoded>>>,
    worker: Option<Worker<W>>,
    channels: Option<Channels>,
    messages: u64,
    seconds: f64,
    /// Free bytes on the recording's disk, when known: checked against the recording's size
    /// once the scene messages are encoded, before the stream starts.
    disk_free: Option<u64>,
}

impl<W: Write + Seek + Send + 'static> Recorder<W> {
    /// A recording into `out`, its chunks compressed as asked.
    pub fn new(out: W, compression: Compression) -> Result<Self, RecordError> {
        // The crate's defaults (indexes, summary, CRCs) with 4 MiB chunks, which zstd's two
        // workers share, and zstd at level 1, its fastest.
        let w = mcap::WriteOptions::new()
            .compression(match compression {
                Compression::None => None,
                Compression::Zstd => Some(mcap::Compression::Zstd),
                Compression::Lz4 => Some(mcap::Compression::Lz4),
            })
            .compression_level(ZSTD_LEVEL)
            .chunk_size(Some(CHUNK_BYTES))
            .create(out)?;
        Ok(Recorder {
            w: Some(w),
            tx: None,
            worker: None,
            channels: None,
            messages: 0,
            seconds: 0.0,
            disk_free: None,
        })
    }

    /// Refuses, once the surface is known, a recording that would not fit in `free` bytes.
    pub fn with_disk_free(mut self, free: Option<u64>) -> Self {
        self.disk_free = free;
        self
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<W>, RecordError> {
        self.w.as_mut().ok_or(RecordError::NotBegun)
    }

    /// Hands `batch` to the writer thread, starting it on first use.
    fn send(&mut self, batch: Vec<Encoded>) -> Result<(), RecordError> {
        self.messages += batch.len() as u64;
        if self.tx.is_none() {
            let mut w = self.w.take().ok_or(RecordError::NotBegun)?;
            let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<Encoded>>(BATCHES_IN_FLIGHT);
            self.worker = Some(
                std::thread::Builder::new()
                    .name("mcap-writer".into())
                    .spawn(move || {
                        for batch in rx {
                            for m in &batch {
                                put(&mut w, m)?;
                            }
                        }
                        Ok(w)
                    })?,
            );
            self.tx = Some(tx);
        }
        let tx = self.tx.as_ref().ok_or(RecordError::NotBegun)?;
        if tx.send(batch).is_err() {
            // The writer thread stopped: its error says why.
            return Err(self.join().err().unwrap_or(RecordError::NotBegun));
        }
        Ok(())
    }

    /// Stops the writer thread and takes the writer back.
    fn join(&mut self) -> Result<(), RecordError> {
        self.tx = None;
        if let Some(h) = self.worker.take() {
            let w = h.join().map_err(|_| RecordError::WriterPanicked)??;
            self.w = Some(w);
        }
        Ok(())
    }

    fn start(&mut self, data: &PathsData) -> Result<(), RecordError> {
        let t0 = std::time::Instant::now();
        // The surface is refined by now: the recording's size is known but for rounding, and
        // is checked before anything is written.
        let updates = scene_updates(data)
            .iter()
            .map(|u| encode(u, 1 << 20))
            .collect::<Result<Vec<_>, _>>()?;
        if let Some(free) = self.disk_free {
            let scene_bytes = updates.iter().map(|u| u.len() as u64).sum();
            data.check_disk(scene_bytes, updates.len() as u64, free)?;
        }
        let no_meta = BTreeMap::new();
        let w = self.writer()?;
        let scene_schema = add_schema::<SceneUpdate, W>(w)?;
        let cloud_schema = add_schema::<PointCloud, W>(w)?;
        let tracer_schema = add_schema::<TracerSamples, W>(w)?;
        let line_schema = add_schema::<LineMeasures, W>(w)?;
        let scene = w.add_channel(scene_schema, "/scene", "protobuf", &no_meta)?;
        let mut tracers = Vec::new();
        let mut playback = Vec::new();
        let mut line = Vec::new();
        for (s, sp) in data.species.iter().enumerate() {
            let mut m = BTreeMap::new();
            m.insert("species".to_string(), sp.species.name().to_string());
            let name = sp.species.name();
            playback.push(w.add_channel(
                cloud_schema,
                &format!("/playback/{name}"),
                "protobuf",
                &m,
            )?);
            tracers.push(w.add_channel(
                tracer_schema,
                &format!("/tracers/{name}"),
                "protobuf",
                &m,
            )?);
            let channel = w.add_channel(line_schema, &format!("/line/{name}"), "protobuf", &m)?;
            let mut by_k = BTreeMap::new();
            if let Some(l) = data.line.get(s) {
                for t in &l.times {
                    by_k.insert(t.k, encode(&line_message(l, t), 256)?);
                }
            }
            line.push((channel, by_k));
        }
        let n_updates = updates.len() as u64;
        for (i, bytes) in updates.into_iter().enumerate() {
            put(
                w,
                &Encoded {
                    channel_id: scene,
                    sequence: i as u32,
                    log_time: 0,
                    bytes,
                },
            )?;
        }
        self.messages += n_updates;
        self.channels = Some(Channels {
            tracers,
            playback,
            line,
            species: data.species.iter().map(|s| s.species).collect(),
            width: data.width,
            wave: data.wave,
            // A trail reaches back as far as the samples a block carries before its first.
            trail_stride: ((TRAIL_SPAN / TRAIL_POINTS as f64 / data.dt).round() as usize)
                .clamp(1, crate::paths::HISTORY_SAMPLES / TRAIL_POINTS),
            frame_stride: super::playback::frame_stride(data.dt),
            last_sample: data.samples.saturating_sub(1),
        });
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Writes the metadata and the scene file, closes the recording and returns its writer.
    pub fn finish(
        mut self,
        data: &PathsData,
        scene_json: &str,
        mix: &str,
    ) -> Result<(W, Recording), RecordError> {
        let t0 = std::time::Instant::now();
        self.join()?;
        let mut w = self.w.take().ok_or(RecordError::NotBegun)?;
        w.write_metadata(&mcap::records::Metadata {
            name: "stripes.wave".into(),
            metadata: metadata(data, mix),
        })?;
        w.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: "scene.json".into(),
            media_type: "application/json".into(),
            data: std::borrow::Cow::Borrowed(scene_json.as_bytes()),
        })?;
        w.finish()?;
        let mut out = w.into_inner();
        let bytes = out.stream_position()?;
        self.seconds += t0.elapsed().as_secs_f64();
        Ok((
            out,
            Recording {
                bytes,
                messages: self.messages,
                seconds: self.seconds,
                wall_seconds: 0.0,
            },
        ))
    }
}

impl<W: Write + Seek + Send + 'static> SampleSink for Recorder<W> {
    fn begin(&mut self, data: &PathsData) -> Result<(), SinkError> {
        Ok(self.start(data)?)
    }

    fn frames(&mut self, frames: &Frames) -> Result<(), SinkError> {
        let t0 = std::time::Instant::now();
        let c = self.channels.take().ok_or(RecordError::NotBegun)?;
        let r = self.write_frames(frames, &c);
        self.channels = Some(c);
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(r?)
    }
}

impl<W: Write + Seek + Send + 'static> Recorder<W> {
    fn write_frames(&mut self, frames: &Frames, c: &Channels) -> Result<(), RecordError> {
        // Messages are encoded in parallel a few sample times at a time, then written in time
        // order.
        let tracers: usize = frames.blocks.iter().map(|b| b.tracers()).sum();
        let batch = (BATCH_BYTES / (BYTES_PER_TRACER_FRAME * tracers).max(1)).clamp(1, 32);
        for first in (frames.k0..frames.k0 + frames.len).step_by(batch) {
            let ks: Vec<usize> = (first..(first + batch).min(frames.k0 + frames.len)).collect();
            let encoded: Vec<PerSpecies> = ks
                .par_iter()
                .map(|&k| {
                    let ns = log_time(k as f64 * frames.dt);
                    let frame = is_frame(k, c.frame_stride, c.last_sample);
                    (0..c.species.len())
                        .map(|s| {
                            let cloud = frame
                                .then(|| {
                                    encode_cloud(
                                        &frames.blocks[s],
                                        s,
                                        k,
                                        ns,
                                        (c.trail_stride, c.width),
                                    )
                                })
                                .transpose()
                                .map_err(|e| RecordError::Protobuf(Box::new(e)))?;
                            Ok((
                                encode_samples(
                                    &frames.blocks[s],
                                    k,
                                    frames.dt,
                                    c.species[s],
                                    c.wave.as_ref(),
                                ),
                                cloud,
                            ))
                        })
                        .collect::<Result<Vec<_>, RecordError>>()
                })
                .collect::<Result<_, _>>()?;
            let mut batch = Vec::with_capacity(2 * ks.len() * c.species.len());
            for (&k, per_species) in ks.iter().zip(encoded) {
                let log_time = log_time(k as f64 * frames.dt);
                for (s, (samples, cloud)) in per_species.into_iter().enumerate() {
                    let sequence = k as u32;
                    if let Some(cloud) = cloud {
                        batch.push(Encoded {
                            channel_id: c.playback[s],
                            sequence,
                            log_time,
                            bytes: cloud,
                        });
                    }
                    batch.push(Encoded {
                        channel_id: c.tracers[s],
                        sequence,
                        log_time,
                        bytes: samples,
                    });
                    let (channel_id, by_k) = &c.line[s];
                    if let Some(bytes) = by_k.get(&k) {
                        batch.push(Encoded {
                            channel_id: *channel_id,
                            sequence,
                            log_time,
                            bytes: bytes.clone(),
                        });
                    }
                }
            }
            self.send(batch)?;
        }
        Ok(())
    }
}
