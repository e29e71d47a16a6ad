//! Recording 3-D paths to MCAP for Foxglove and the `mcap` readers, written as a stream while
//! the samples are made ([`Recorder`], a [`SampleSink`]).
//!
//! Channels:
//! - `/scene`: a `foxglove.SceneUpdate` per species at `t̃ = 0` that stays: the release line
//!   and the five highlighted paths (`paths/<species>`), the end-time line
//!   (`paths/<species>/end-line`) and the swept surface as a triangle mesh coloured by depth
//!   (`paths/<species>/surface`).
//! - `/playback/<species>`: a `foxglove.PointCloud` at every sample time: every tracer where it
//!   is then, with a trail of its recent path, so that playback in the 3D panel moves.
//! - `/tracers/<species>`: a `tracersamples.TracerSamples` message at every sample time, every
//!   tracer's `x, y, z` (and `φ^s` with a wave), for plots.
//!
//! Every channel is protobuf with its descriptor set as the schema: the Foxglove messages are
//! the SDK's own types (`foxglove::messages`), and the samples' schema is derived from
//! [`TracerSamples`] by the SDK's `Encode` derive. Foxglove and the official protobuf decoders
//! read them from the file alone; protobuf also keeps the samples at 40 bytes where JSON took
//! 100, which is what lets the recording keep up with the integration.
//!
//! Time base: log time is `t̃ × 10⁹` nanoseconds, `t̃ = 0` at the Unix epoch (1970-01-01
//! 00:00:00 UTC): one unit of `t̃` (the rotation time `1/Ω`) plays as one second. Messages are
//! written in time order, with the crate's defaults (zstd chunks, indexes, summary, CRCs), and
//! `finish()` is checked.

use super::palette::{END_LINE, HIGHLIGHT, RELEASE, phi_colour, unit_rgb};
use super::{Artefact, Exported};
use crate::paths::{Frames, PathsData, SampleSink, SinkError, SpeciesPaths, human_bytes};
use crate::tracer::Species;
use foxglove::Encode;
use foxglove::messages::{
    Color, Duration, KeyValuePair, LinePrimitive, PackedElementField, Point3, PointCloud, Pose,
    Quaternion, SceneEntity, SceneUpdate, Timestamp, TriangleListPrimitive, Vector3,
    line_primitive, packed_element_field,
};
use rayon::prelude::*;
use serde::Serialize;
use serde_json::json;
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

/// Nanoseconds of log time per unit of `t̃`.
pub const NANOS_PER_TIME_UNIT: f64 = 1e9;

/// zstd level of the chunks.
const ZSTD_LEVEL: u32 = 1;

/// Uncompressed bytes per chunk: large enough for zstd's two workers to share a chunk.
const CHUNK_BYTES: u64 = 4 << 20;

/// Points of a playback trail behind each tracer.
pub const TRAIL_POINTS: usize = 3;
/// The trail spans about this much `t̃` (less when `dt` is so small that this is more than
/// [`crate::paths::HISTORY_SAMPLES`] samples).
pub const TRAIL_SPAN: f64 = 0.3;

/// One tracer at one sample time (schema `tracersamples.TracerSample`, derived by the SDK).
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct TracerSample {
    /// Index of the tracer in release order.
    pub id: u32,
    /// Downslope, in units `u*/Ω`.
    pub x: f64,
    /// Cross-slope, `0 <= y <= W`.
    pub y: f64,
    /// Normal to the slope, `0 <= z <= 1`.
    pub z: f64,
    /// `φ^s` at the tracer; absent without a wave.
    pub phi: Option<f64>,
}

/// Every tracer of one species at one sample time (schema `tracersamples.TracerSamples`).
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct TracerSamples {
    /// Time `t̃` in rotation units `1/Ω`.
    pub t: f64,
    pub species: String,
    pub tracers: Vec<TracerSample>,
}

/// Log time of `t̃`, nanoseconds from the Unix epoch.
pub fn log_time(t: f64) -> u64 {
    (t * NANOS_PER_TIME_UNIT).round() as u64
}

fn stamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn color(c: [f64; 3], a: f64) -> Color {
    Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a,
    }
}

fn point(p: &[f64; 3]) -> Point3 {
    Point3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Species side by side in the 3-D view: this far apart in `y`.
pub fn y_offset(width: f64, index: usize) -> f64 {
    index as f64 * (width + 0.6)
}

fn pose(y_offset: f64) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: 0.0,
            y: y_offset,
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn strip(points: Vec<Point3>, c: [f64; 3], thickness: f64, y_offset: f64) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose(y_offset)),
        thickness,
        scale_invariant: false,
        points,
        color: Some(color(c, 1.0)),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The most rows of a recorded mesh.
pub const MESH_ROWS: usize = 2000;

/// The swept surface of one species as one indexed triangle list, coloured by depth `z̃` as in
/// figures 13 and 16: the refined surface's rows, merged where they stay within
/// `MESH_GAP·W` of each other at every time (no face is wider than the refined mesh allows).
pub fn surface_mesh(sp: &SpeciesPaths, width: f64, y_offset: f64) -> TriangleListPrimitive {
    let s = &sp.surface;
    let mut gap = crate::paths::MESH_GAP * width;
    let mut rows = s.merged_rows(gap);
    // A surface refined far (thousands of windings round a fan centre) is coarsened until its
    // message stays within MESH_ROWS rows (about 25 MiB).
    while rows.len() > MESH_ROWS {
        gap *= 1.5;
        rows = s.merged_rows(gap);
    }
    let vertices = || rows.iter().flat_map(|&r| &s.points[r]);
    let points = vertices().map(point).collect();
    let lut = depth_lut();
    let colors = vertices()
        .map(|p| {
            let c = lut[(p[2].clamp(0.0, 1.0) * 255.0) as usize];
            color(unit_rgb(plotters::style::RGBColor(c[0], c[1], c[2])), 0.85)
        })
        .collect();
    let indices = s
        .triangles_over(rows.len())
        .into_iter()
        .flatten()
        .map(|i| i as u32)
        .collect();
    TriangleListPrimitive {
        pose: Some(pose(y_offset)),
        points,
        color: Some(color([0.5, 0.5, 0.5], 0.85)),
        colors,
        indices,
    }
}

/// The `/scene` messages, one per species (so that no one message holds every mesh): the
/// release line and the five highlighted paths, the end-time line and the swept surface, each
/// an entity that stays for the whole recording.
pub fn scene_updates(data: &PathsData) -> Vec<SceneUpdate> {
    data.species
        .iter()
        .enumerate()
        .map(|(si, sp)| {
            let off = y_offset(data.width, si);
            let name = sp.species.name();
            let entity = |id: String| SceneEntity {
                timestamp: Some(stamp(0)),
                frame_id: "cell".into(),
                id,
                lifetime: Some(Duration::new(0, 0)),
                frame_locked: false,
                metadata: vec![
                    KeyValuePair {
                        key: "species".into(),
                        value: name.into(),
                    },
                    KeyValuePair {
                        key: "y_offset".into(),
                        value: off.to_string(),
                    },
                ],
                ..SceneEntity::default()
            };
            let mut lines: Vec<LinePrimitive> = sp
                .highlight_paths
                .iter()
                .enumerate()
                .map(|(h, path)| {
                    strip(
                        path.iter().map(point).collect(),
                        unit_rgb(HIGHLIGHT[h]),
                        0.02,
                        off,
                    )
                })
                .collect();
            lines.push(strip(
                sp.starts.iter().map(|&y| point(&[0.0, y, 0.5])).collect(),
                unit_rgb(RELEASE),
                0.02,
                off,
            ));
            let end = strip(
                data.end_line(sp).iter().map(point).collect(),
                unit_rgb(END_LINE),
                0.02,
                off,
            );
            let entities = [
                SceneEntity {
                    lines,
                    ..entity(format!("paths/{name}"))
                },
                SceneEntity {
                    lines: vec![end],
                    ..entity(format!("paths/{name}/end-line"))
                },
                SceneEntity {
                    triangles: vec![surface_mesh(sp, data.width, off)],
                    ..entity(format!("paths/{name}/surface"))
                },
            ];
            SceneUpdate {
                deletions: Vec::new(),
                entities: entities.into(),
            }
        })
        .collect()
}

/// Key facts of the run, for the file's metadata record.
pub fn metadata(data: &PathsData, mix: &str) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    put("lambda", data.lambda.to_string());
    put("width", data.width.to_string());
    put("mix", mix.to_string());
    put("small_fraction", data.small_fraction.to_string());
    if let Some(w) = &data.wave {
        put("y_a", w.xi_a.to_string());
        put("y_b", w.xi_b.to_string());
        put("y_c", w.xi_c.to_string());
        put("y_d", w.xi_d.to_string());
        put("psi_a", w.psi_a.to_string());
        put("psi_c", w.psi_c.to_string());
        put("phi_eye", w.phi_eye.to_string());
    }
    put("dt", data.dt.to_string());
    put("t_end", data.t_end.to_string());
    put("method", data.settings.method.name().to_string());
    put("rtol", data.settings.rtol.to_string());
    put(
        "time_scale",
        "log_time_ns = t * 1e9 from the Unix epoch, with t in rotation units 1/Omega (t = 0 at 1970-01-01T00:00:00Z; one unit plays as one second)"
            .into(),
    );
    put(
        "x_units",
        "x in units u*/Omega, Lambda times the u* H/q of (7.3b)".into(),
    );
    put("frame", "x downslope, y cross-slope, z normal to the slope; species side by side in y (see each entity's y_offset)".into());
    m
}

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("writing MCAP: {}", innermost(.0))]
    Mcap(mcap::McapError),
    #[error("encoding a message: {0}")]
    Json(#[from] serde_json::Error),
    #[error("encoding a protobuf message: {0}")]
    Protobuf(String),
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("the recording was not begun before its samples")]
    NotBegun,
}

impl From<mcap::McapError> for RecordError {
    fn from(e: mcap::McapError) -> RecordError {
        RecordError::Mcap(e)
    }
}

/// The root cause of an error, as the person reading it needs it ("No space left on device").
fn innermost(e: &(dyn std::error::Error + 'static)) -> String {
    let mut e = e;
    while let Some(s) = e.source() {
        e = s;
    }
    e.to_string()
}

impl From<RecordError> for SinkError {
    fn from(e: RecordError) -> SinkError {
        SinkError(e.to_string())
    }
}

fn encode<T: Encode>(m: &T, size_hint: usize) -> Result<Vec<u8>, RecordError> {
    let mut buf = Vec::with_capacity(m.encoded_len().unwrap_or(size_hint));
    m.encode(&mut buf)
        .map_err(|e| RecordError::Protobuf(e.to_string()))?;
    Ok(buf)
}

fn add_schema<T: Encode, W: Write + Seek>(w: &mut mcap::Writer<W>) -> Result<u16, RecordError> {
    let s = T::get_schema().ok_or_else(|| RecordError::Protobuf("no schema".into()))?;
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
    species: Vec<Species>,
    width: f64,
    wave: Option<crate::wave::Wave>,
    trail_stride: usize,
}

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
        })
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
            self.worker = Some(std::thread::spawn(move || {
                for batch in rx {
                    for m in &batch {
                        put(&mut w, m)?;
                    }
                }
                Ok(w)
            }));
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
            let w = h
                .join()
                .map_err(|_| RecordError::Protobuf("the writer thread panicked".into()))??;
            self.w = Some(w);
        }
        Ok(())
    }

    fn start(&mut self, data: &PathsData) -> Result<(), RecordError> {
        let t0 = std::time::Instant::now();
        let no_meta = BTreeMap::new();
        let w = self.writer()?;
        let scene_schema = add_schema::<SceneUpdate, W>(w)?;
        let cloud_schema = add_schema::<PointCloud, W>(w)?;
        let tracer_schema = add_schema::<TracerSamples, W>(w)?;
        let scene = w.add_channel(scene_schema, "/scene", "protobuf", &no_meta)?;
        let mut tracers = Vec::new();
        let mut playback = Vec::new();
        for sp in &data.species {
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
        }
        let updates = scene_updates(data);
        for (i, update) in updates.iter().enumerate() {
            let bytes = encode(update, 1 << 20)?;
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
        self.messages += updates.len() as u64;
        self.channels = Some(Channels {
            tracers,
            playback,
            species: data.species.iter().map(|s| s.species).collect(),
            width: data.width,
            wave: data.wave,
            // A trail reaches back as far as the samples a block carries before its first.
            trail_stride: ((TRAIL_SPAN / TRAIL_POINTS as f64 / data.dt).round() as usize)
                .clamp(1, crate::paths::HISTORY_SAMPLES / TRAIL_POINTS),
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

/// The depth colours of [`phi_colour`] in 256 steps of `z̃`, for the point clouds.
fn depth_lut() -> &'static [[u8; 3]; 256] {
    static LUT: std::sync::OnceLock<[[u8; 3]; 256]> = std::sync::OnceLock::new();
    LUT.get_or_init(|| {
        std::array::from_fn(|i| {
            let c = phi_colour(i as f64 / 255.0);
            [c.0, c.1, c.2]
        })
    })
}

/// The point cloud of one species at sample `k`: every tracer's position, then its trail, as
/// `x, y, z` (f32) and `red, green, blue, alpha` (u8), 16 bytes a point, coloured by depth.
fn cloud(frames: &Frames, c: &Channels, s: usize, k: usize, ns: u64) -> PointCloud {
    let base = frames.k0 - frames.lead;
    let rows = &frames.rows[s];
    let lut = depth_lut();
    let mut points: Vec<(&[f64; 3], u8)> = Vec::with_capacity(rows.len() * (TRAIL_POINTS + 1));
    points.extend(
        rows.iter()
            .filter_map(|row| row.get(k - base).map(|p| (p, 255))),
    );
    for j in 1..=TRAIL_POINTS {
        let Some(back) = k.checked_sub(j * c.trail_stride).filter(|&b| b >= base) else {
            break;
        };
        // Fading from 200 to 60 along the trail.
        let alpha = (200 - 140 * (j - 1) / (TRAIL_POINTS - 1).max(1)) as u8;
        points.extend(
            rows.iter()
                .filter(|row| row.len() > k - base)
                .filter_map(|row| row.get(back - base).map(|p| (p, alpha))),
        );
    }
    let mut data = vec![0u8; points.len() * 16];
    for (chunk, (p, alpha)) in data.chunks_exact_mut(16).zip(&points) {
        chunk[0..4].copy_from_slice(&(p[0] as f32).to_le_bytes());
        chunk[4..8].copy_from_slice(&(p[1] as f32).to_le_bytes());
        chunk[8..12].copy_from_slice(&(p[2] as f32).to_le_bytes());
        let rgb = lut[(p[2].clamp(0.0, 1.0) * 255.0) as usize];
        chunk[12..16].copy_from_slice(&[rgb[0], rgb[1], rgb[2], *alpha]);
    }
    let field =
        |name: &str, offset: u32, t: packed_element_field::NumericType| PackedElementField {
            name: name.into(),
            offset,
            r#type: t as i32,
        };
    use packed_element_field::NumericType::{Float32, Uint8};
    PointCloud {
        timestamp: Some(stamp(ns)),
        frame_id: "cell".into(),
        pose: Some(pose(y_offset(c.width, s))),
        point_stride: 16,
        fields: vec![
            field("x", 0, Float32),
            field("y", 4, Float32),
            field("z", 8, Float32),
            field("red", 12, Uint8),
            field("green", 13, Uint8),
            field("blue", 14, Uint8),
            field("alpha", 15, Uint8),
        ],
        data: data.into(),
    }
}

/// The samples of one species at sample `k`.
pub fn samples_message(
    rows: &[Vec<[f64; 3]>],
    base: usize,
    k: usize,
    dt: f64,
    species: Species,
    wave: Option<&crate::wave::Wave>,
) -> TracerSamples {
    let tracers = rows
        .iter()
        .enumerate()
        .filter_map(|(id, row)| {
            row.get(k - base).map(|p| TracerSample {
                id: id as u32,
                x: p[0],
                y: p[1],
                z: p[2],
                phi: wave.map(|w| w.phi(p[1], p[2])),
            })
        })
        .collect();
    TracerSamples {
        t: k as f64 * dt,
        species: species.name().to_string(),
        tracers,
    }
}

fn put_varint(buf: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        buf.push((v as u8) | 0x80);
        v >>= 7;
    }
    buf.push(v as u8);
}

fn varint_len(v: u64) -> usize {
    (64 - (v | 1).leading_zeros() as usize).div_ceil(7)
}

fn put_double(buf: &mut Vec<u8>, field: u64, v: f64) {
    put_varint(buf, field << 3 | 1);
    buf.extend_from_slice(&v.to_le_bytes());
}

/// The protobuf bytes of [`samples_message`], written straight from the rows: the SDK's derived
/// encoder builds every tracer as a message of its own first, which took a fifth of a
/// recording's time. The schema stays the derived one; a test decodes both encodings with it
/// and compares.
pub fn encode_samples(
    rows: &[Vec<[f64; 3]>],
    base: usize,
    k: usize,
    dt: f64,
    species: Species,
    wave: Option<&crate::wave::Wave>,
) -> Vec<u8> {
    let name = species.name().as_bytes();
    let mut buf = Vec::with_capacity(16 + name.len() + rows.len() * 48);
    put_double(&mut buf, 1, k as f64 * dt);
    put_varint(&mut buf, 2 << 3 | 2);
    put_varint(&mut buf, name.len() as u64);
    buf.extend_from_slice(name);
    for (id, row) in rows.iter().enumerate() {
        let Some(p) = row.get(k - base) else {
            continue;
        };
        let phi = wave.map(|w| w.phi(p[1], p[2]));
        let len = 1 + varint_len(id as u64) + 27 + if phi.is_some() { 9 } else { 0 };
        put_varint(&mut buf, 3 << 3 | 2);
        put_varint(&mut buf, len as u64);
        put_varint(&mut buf, 1 << 3);
        put_varint(&mut buf, id as u64);
        put_double(&mut buf, 2, p[0]);
        put_double(&mut buf, 3, p[1]);
        put_double(&mut buf, 4, p[2]);
        if let Some(phi) = phi {
            put_double(&mut buf, 5, phi);
        }
    }
    buf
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
        let tracers: usize = frames.rows.iter().map(Vec::len).sum();
        let batch = (BATCH_BYTES / (BYTES_PER_TRACER_FRAME * tracers).max(1)).clamp(1, 32);
        for first in (frames.k0..frames.k0 + frames.len).step_by(batch) {
            let ks: Vec<usize> = (first..(first + batch).min(frames.k0 + frames.len)).collect();
            let encoded: Vec<Vec<(Vec<u8>, Vec<u8>)>> = ks
                .par_iter()
                .map(|&k| {
                    let ns = log_time(k as f64 * frames.dt);
                    (0..c.species.len())
                        .map(|s| {
                            let n = frames.rows[s].len();
                            Ok((
                                encode_samples(
                                    &frames.rows[s],
                                    frames.k0 - frames.lead,
                                    k,
                                    frames.dt,
                                    c.species[s],
                                    c.wave.as_ref(),
                                ),
                                encode(&cloud(frames, c, s, k, ns), 64 * n + 256)?,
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
                    batch.push(Encoded {
                        channel_id: c.playback[s],
                        sequence,
                        log_time,
                        bytes: cloud,
                    });
                    batch.push(Encoded {
                        channel_id: c.tracers[s],
                        sequence,
                        log_time,
                        bytes: samples,
                    });
                }
            }
            self.send(batch)?;
        }
        Ok(())
    }
}

/// `paths-summary.json` and a line on what was recorded.
pub fn summary(data: &PathsData, rec: &Recording) -> Result<Exported, serde_json::Error> {
    let failed = |sp: &SpeciesPaths| {
        sp.status
            .iter()
            .filter(|st| **st != crate::integrate::Status::Ok)
            .count()
    };
    let tracers: usize = data.species.iter().map(|s| s.starts.len()).sum();
    let all_failed: usize = data.species.iter().map(failed).sum();
    let per_species = data.species.first().map_or(0, |s| s.starts.len());
    let samples: u64 = data
        .species
        .iter()
        .flat_map(|s| s.reached.iter().map(|&r| r as u64))
        .sum();
    let wall = rec.wall_seconds.max(data.seconds);
    let rate = samples as f64 / wall.max(1e-9);
    let note = format!(
        "paths.mcap: {}, {} species × {per_species} tracers × {} samples ({tracers} tracers, {all_failed} failed); \
         {wall:.2} s from the first run to the file on disk ({:.2} s encoding and writing), {} samples/s",
        human_bytes(rec.bytes),
        data.species.len(),
        data.samples,
        rec.seconds,
        if rate >= 1e6 {
            format!("{:.1} M", rate / 1e6)
        } else {
            format!("{:.0} k", rate / 1e3)
        },
    );
    let summary = Artefact::json_pretty(
        "paths-summary.json",
        &json!({
            "recording": rec,
            "seconds": wall,
            "samples": samples,
            "samples_per_second": rate,
            "samples_per_tracer": data.samples,
            "dt": data.dt,
            "t_end": data.t_end,
            "species": data.species.iter().map(|s| json!({
                "species": s.species,
                "tracers": s.starts.len(),
                "surface_rows": s.surface.points.len(),
                "surface_columns": s.surface.times.len(),
                "end_line_points": s.end_line.len(),
                "gaps_left": s.gaps_left,
                "refine_failed": s.refine_failed,
                "stats": s.stats,
                "failed": failed(s),
            })).collect::<Vec<_>>(),
        }),
    )?;
    Ok(Exported {
        artefacts: vec![summary],
        notes: std::iter::once(note)
            .chain(data.species.iter().flat_map(|s| {
                let name = s.species.name();
                let (gap, mesh) = (crate::paths::END_LINE_GAP, crate::paths::MESH_GAP);
                let mut lines = Vec::new();
                if s.end_line_capped {
                    lines.push(format!(
                        "{name}: the refinement stopped at its cap of {} added tracers with {} gaps over {gap} W (end-time line) or {mesh} W (surface) left",
                        crate::paths::END_LINE_CAP,
                        s.gaps_left
                    ));
                } else if s.gaps_left > 0 {
                    lines.push(format!(
                        "{name}: {} gaps over {gap} W (end-time line) or {mesh} W (surface) left between release points a rounding apart: the flow map jumps there (next to a fan centre)",
                        s.gaps_left
                    ));
                }
                if s.refine_failed > 0 {
                    lines.push(format!(
                        "{name}: {} tracers added to refine the surface failed and are left out of it",
                        s.refine_failed
                    ));
                }
                lines
            }))
            .collect(),
    })
}
