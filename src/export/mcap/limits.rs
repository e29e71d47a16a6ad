//! The recording's time base and size: log time is `t̃ × 10⁹` ns from the Unix epoch, which
//! bounds the end time and the sample interval a scene may ask for, and the bytes each record
//! takes, which say whether a release's recording fits on its disk.
//!
//! The size is counted from the encoders' own layouts rather than from a measured average, so
//! that it is an upper bound that stays close: a recording without compression comes within a
//! few per cent of it (tested), and compression only takes bytes away (zstd a third at most
//! on these binary floats, so the bound stays within 1.6× of what is written).

use super::playback::{TRAIL_POINTS, cloud_header};
use crate::paths::{PathsData, Release, RoomError};
use foxglove::Encode;

/// Nanoseconds of log time per unit of `t̃`.
pub const NANOS_PER_TIME_UNIT: f64 = 1e9;

/// The largest end time: log times are `t̃ × 1e9` ns, and Foxglove's timestamps hold seconds
/// in 32 bits (4.29e9).
pub const MAX_T_END: f64 = 4e9;

/// The smallest sample interval: samples closer than the recording's 1 ns would share a time.
pub const MIN_DT: f64 = 1e-9;

/// MCAP's bytes around every message: its record (opcode 1, length 8, channel 2, sequence 4,
/// log and publish times 16) and its entry in its chunk's message index (16).
const RECORD_BYTES: u64 = 31 + 16;
/// Bytes of a point in the playback cloud (`x, y, z` f32, RGBA u8).
const CLOUD_POINT_BYTES: u64 = 16;
/// Per chunk besides its messages: the chunk record's fields (about 60) and its index in the
/// summary (about 90), then per channel a message index record (15) and its offset entry (10).
const CHUNK_OVERHEAD: u64 = 150;
const CHUNK_CHANNEL_BYTES: u64 = 25;
/// Whatever a recording holds once besides its schemas (which the summary repeats): magic,
/// header, the channels, the metadata, the scene file, the statistics and footer (about 3 KiB
/// measured on a small scene).
const FIXED_BYTES: u64 = 16 << 10;

/// The bytes of the four schemas' descriptor sets, written twice (records and summary).
fn schema_bytes() -> u64 {
    use foxglove::messages::{PointCloud, SceneUpdate};
    let len = |s: Option<foxglove::Schema>| s.map_or(0, |s| s.name.len() + s.data.len() + 64);
    let one = len(SceneUpdate::get_schema())
        + len(PointCloud::get_schema())
        + len(super::TracerSamples::get_schema())
        + len(super::LineMeasures::get_schema());
    2 * one as u64
}

/// Bytes of a `/line` message at most: the time and species (16), 17 doubles (153), two
/// counts (12), with its record and index entry; one per species and mesh time.
const LINE_BYTES: u64 = 16 + 153 + 12 + RECORD_BYTES;

/// Bytes of the `/line` channels of `species` species over `samples` sample times (a message at
/// each of the surface's mesh times, at most `MESH_COLUMNS + 1`).
fn line_bytes(species: u64, samples: u64) -> u64 {
    species * samples.min(crate::paths::MESH_COLUMNS as u64 + 1) * LINE_BYTES
}

/// Channels of a recording of `species` species: `/scene`, and per species `/playback`,
/// `/tracers` and `/line`.
fn channels(species: u64) -> u64 {
    1 + 3 * species
}

/// Log time of `t̃`, nanoseconds from the Unix epoch.
pub fn log_time(t: f64) -> u64 {
    (t * NANOS_PER_TIME_UNIT).round() as u64
}

/// `Σ varint_len(id)` over the ids `0..n`.
fn id_bytes(n: u64) -> u64 {
    let mut sum = 0;
    let mut lo = 0u64;
    for width in 1..=10u64 {
        let hi = 1u64
            .checked_shl(7 * width as u32)
            .unwrap_or(u64::MAX)
            .min(n);
        if hi > lo {
            sum += width * (hi - lo);
            lo = hi;
        }
    }
    sum
}

/// Bytes of the samples message of `n` tracers of species `name` (the layout of
/// [`super::encode_samples`]): the time and the name, then per tracer its tag and length (2),
/// id's tag (1) and varint, three doubles (27) and `φ^s` (9) where there is a wave.
fn samples_message_bytes(n: u64, name: &str, phi: bool) -> u64 {
    9 + 2 + name.len() as u64 + n * (2 + 1 + 27 + if phi { 9 } else { 0 }) + id_bytes(n)
}

/// Bytes of a protobuf varint holding `v`.
fn varint_len(v: u64) -> u64 {
    super::samples::varint_len(v) as u64
}

/// Bytes of the playback cloud of species `s` with `points` points, at most: its header as
/// encoded with the longest timestamp up to `t_end` (varints grow with it), then the points.
fn cloud_bytes(s: usize, points: u64, t_end: f64) -> Option<u64> {
    let longest = (t_end.ceil() as u64)
        .checked_mul(1_000_000_000)?
        .checked_add(999_999_999)?;
    let mut header = Vec::new();
    // Encoding into a Vec cannot fail.
    cloud_header(longest, s, 1.0).encode(&mut header).ok()?;
    let data = points.checked_mul(CLOUD_POINT_BYTES)?;
    (header.len() as u64 + 1 + varint_len(data)).checked_add(data)
}

/// What the sample stream of a recording takes, records and indexes included: per species, a
/// samples message at every sample time and a playback cloud at every frame
/// ([`super::playback::frame_count`]).
fn stream_bytes(
    species: &[crate::tracer::Species],
    (tracers, samples, dt, t_end): (u64, u64, f64, f64),
    phi: bool,
) -> Option<u64> {
    let points = tracers.checked_mul(1 + TRAIL_POINTS as u64)?;
    let frames = super::playback::frame_count(samples, super::playback::frame_stride(dt));
    let mut per_time = 0u64;
    let mut per_frame = 0u64;
    for (s, sp) in species.iter().enumerate() {
        per_time = per_time
            .checked_add(samples_message_bytes(tracers, sp.name(), phi))?
            .checked_add(RECORD_BYTES)?;
        per_frame = per_frame
            .checked_add(cloud_bytes(s, points, t_end)?)?
            .checked_add(RECORD_BYTES)?;
    }
    samples
        .checked_mul(per_time)?
        .checked_add(frames.checked_mul(per_frame)?)
}

/// The recording's size at most, given its scene messages' bytes (`scene`, `scene_messages`).
fn file_bound(stream: u64, channels: u64, scene: u64, scene_messages: u64) -> Option<u64> {
    let messages = stream
        .checked_add(scene)?
        .checked_add(scene_messages * RECORD_BYTES)?;
    // A chunk closes once it passes its target, so the scene messages may each end one.
    let chunks = messages / super::recorder::CHUNK_BYTES + 2 + scene_messages;
    let per_chunk = CHUNK_OVERHEAD + channels * CHUNK_CHANNEL_BYTES;
    messages
        .checked_add(chunks.checked_mul(per_chunk)?)?
        .checked_add(FIXED_BYTES + schema_bytes())
}

impl Release {
    /// The bytes of the recording's sample stream and its fixed parts, at most (with `φ^s` in
    /// every sample, as when the flow has a wave), or `None` when it overflows. The scene
    /// messages (the refined surface above all) come on top; they are known only once the
    /// surface is refined, when [`PathsData::file_needed`] counts them.
    pub fn file_needed(&self) -> Option<u64> {
        let stream = stream_bytes(
            &self.species,
            (
                self.tracers as u64,
                self.samples() as u64,
                self.dt,
                self.t_end,
            ),
            true,
        )?;
        file_bound(
            stream + line_bytes(self.species.len() as u64, self.samples() as u64),
            channels(self.species.len() as u64),
            0,
            0,
        )
    }

    /// Refuses a release whose sample stream alone would not fit in `available` bytes of disk.
    pub fn check_disk(&self, available: u64) -> Result<(), RoomError> {
        let need = self.file_needed();
        if need.is_none_or(|n| n > available) {
            return Err(RoomError::Disk {
                dt: self.dt,
                species: self.species.len(),
                tracers: self.tracers,
                samples: self.samples(),
                need,
                surface: None,
                available,
            });
        }
        Ok(())
    }
}

impl PathsData {
    /// Tracers released per species (the most of any, as the bound counts them).
    fn tracers_per_species(&self) -> usize {
        self.species
            .iter()
            .map(|s| s.starts.len())
            .max()
            .unwrap_or(0)
    }

    /// The recording's size at most, with its scene messages (`scene` bytes in
    /// `scene_messages` messages, as encoded), or `None` when it overflows.
    pub fn file_needed(&self, scene: u64, scene_messages: u64) -> Option<u64> {
        let species: Vec<_> = self.species.iter().map(|s| s.species).collect();
        let tracers = self.tracers_per_species();
        let stream = stream_bytes(
            &species,
            (tracers as u64, self.samples as u64, self.dt, self.t_end),
            self.wave.is_some(),
        )?;
        file_bound(
            stream + line_bytes(species.len() as u64, self.samples as u64),
            channels(species.len() as u64),
            scene,
            scene_messages,
        )
    }

    /// Refuses a recording that would not fit in `available` bytes of disk, now that its scene
    /// messages are encoded.
    pub fn check_disk(
        &self,
        scene: u64,
        scene_messages: u64,
        available: u64,
    ) -> Result<(), RoomError> {
        let need = self.file_needed(scene, scene_messages);
        if need.is_none_or(|n| n > available) {
            return Err(RoomError::Disk {
                dt: self.dt,
                species: self.species.len(),
                tracers: self.tracers_per_species(),
                samples: self.samples,
                need,
                surface: Some(scene),
                available,
            });
        }
        Ok(())
    }
}
