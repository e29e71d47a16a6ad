//! Recording 3-D paths to MCAP for Foxglove and the `mcap` readers, written as a stream while
//! the samples are made ([`Recorder`], a [`crate::paths::SampleSink`]).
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
//! - `/line/<species>`: a `linemeasures.LineMeasures` message at every mesh time of the
//!   surface (at most 101): the released line's spread, length, layers and resolution
//!   ([`crate::line`]), for Foxglove's Plot panel (`/line/large.length_2d` against time).
//!
//! Every channel is protobuf with its descriptor set as the schema: the Foxglove messages are
//! the SDK's own types (`foxglove::messages`), and the samples' schema is derived from
//! [`TracerSamples`] by the SDK's `Encode` derive. Foxglove and the official protobuf decoders
//! read them from the file alone; protobuf also keeps the samples at 40 bytes where JSON took
//! 100, which is what lets the recording keep up with the integration.
//!
//! Time base: log time is `t̃ × 10⁹` nanoseconds, `t̃ = 0` at the Unix epoch (1970-01-01
//! 00:00:00 UTC): one unit of `t̃` (the rotation time `1/Ω`) plays as one second. Messages are
//! written in time order, in 4 MiB chunks (uncompressed by default, zstd or lz4 when asked)
//! with the crate's indexes, summary and CRCs.
//!
//! The pieces: [`limits`] (the time base and the bytes a recording takes), [`scene`] (the
//! Foxglove scene at `t̃ = 0`), [`playback`] (the point clouds), [`line`](mod@line) (the line's measures),
//! [`samples`] (the samples' schema and their hand-written encoder), [`metadata`](mod@metadata) (the file's
//! metadata record) and [`recorder`] (the [`SampleSink`](crate::paths::SampleSink) with its
//! writer thread). What was recorded is summed up by the JSON and notes exporters.

pub mod limits;
pub mod line;
pub mod metadata;
pub mod playback;
pub mod recorder;
pub mod samples;
pub mod scene;

pub use limits::{MAX_T_END, MIN_DT, NANOS_PER_TIME_UNIT, log_time};
pub use line::{LineMeasures, line_message};
pub use metadata::metadata;
pub use recorder::{Compression, Recorder, Recording};
pub use samples::{TracerSample, TracerSamples, encode_samples, samples_message};
pub use scene::{MESH_ROWS, scene_updates, surface_mesh, y_offset};

use crate::paths::SinkError;

/// Why a recording could not be written; the causes are kept as its sources, for whoever
/// prints the chain.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("writing MCAP")]
    Mcap(#[from] mcap::McapError),
    /// The SDK's encoders differ in their error types (prost's, foxglove's).
    #[error("encoding a protobuf message")]
    Protobuf(#[source] Box<dyn std::error::Error + Send + Sync>),
    #[error("no schema for {0}")]
    NoSchema(&'static str),
    #[error("writing the recording")]
    Io(#[from] std::io::Error),
    #[error("the recording's writer thread panicked")]
    WriterPanicked,
    #[error("the recording was not begun before its samples")]
    NotBegun,
    #[error(transparent)]
    Room(#[from] crate::paths::RoomError),
}

impl From<RecordError> for SinkError {
    fn from(e: RecordError) -> SinkError {
        SinkError(Box::new(e))
    }
}
