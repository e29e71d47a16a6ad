//! The recording's time base and size: log time is `t̃ × 10⁹` ns from the Unix epoch, which
//! bounds the end time and the sample interval a scene may ask for, and the bytes a sample and
//! a sample time take, which say whether a release's recording fits on its disk.

use crate::paths::{Release, RoomError};

/// Nanoseconds of log time per unit of `t̃`.
pub const NANOS_PER_TIME_UNIT: f64 = 1e9;

/// The largest end time: log times are `t̃ × 1e9` ns, and Foxglove's timestamps hold seconds
/// in 32 bits (4.29e9).
pub const MAX_T_END: f64 = 4e9;

/// The smallest sample interval: samples closer than the recording's 1 ns would share a time.
pub const MIN_DT: f64 = 1e-9;

/// Bytes a sample takes in the recording (compressed; measured 60-70 on 1,000 × 2,001), with a
/// margin.
pub const FILE_BYTES_PER_SAMPLE: u64 = 100;
/// Bytes each species' messages at one sample time take besides their samples (headers, the
/// point cloud's fields and pose; measured 330), with a margin.
pub const FILE_BYTES_PER_FRAME: u64 = 500;

/// Log time of `t̃`, nanoseconds from the Unix epoch.
pub fn log_time(t: f64) -> u64 {
    (t * NANOS_PER_TIME_UNIT).round() as u64
}

impl Release {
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
