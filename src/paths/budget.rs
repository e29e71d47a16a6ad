//! The memory a release holds while it runs, counted before any work so that a release too
//! large for the machine is refused with its need; the disk its recording needs is counted by
//! the recording (`export::mcap::limits`), which knows its own bytes: the sample stream before
//! any work, the surface once it is refined and before the stream starts.

use super::{END_LINE_CAP, MESH_COLUMNS, Release};

/// Bytes of memory a streamed tracer holds, with a margin: its pieces, two blocks of samples
/// with their trail, its surface rows and its share of the messages in flight. The samples a
/// release makes in one pass are counted on top ([`Release::one_pass_bytes`]). Measured peak
/// resident memory: 97-105 MiB for 1,000 small tracers × 2,001 samples (46 MiB of it the
/// samples of the pass; 51-68 MiB before it), 299 MiB for 10,000 (streamed).
const BYTES_PER_TRACER: u64 = 40_000;
/// Memory a release holds whatever its size: the wave, the writer's chunk and its compressor.
const BYTES_FIXED: u64 = 64 << 20;

impl Release {
    /// `None` when the count overflows.
    pub fn memory_needed(&self) -> Option<u64> {
        let species = self.species.len() as u64;
        let tracers = species.checked_mul(self.tracers as u64)?;
        // The refined surface at its cap: rows of (x, y, z) at every mesh time; and its mesh
        // message at most (2,000 rows, about 200 bytes a vertex while it is built).
        let rows = (self.tracers + self.refine_cap.min(END_LINE_CAP)) as u64;
        let surface = species.checked_mul(
            rows * (MESH_COLUMNS as u64 + 1) * 24 + 2000 * (MESH_COLUMNS as u64 + 1) * 200,
        )?;
        let one_pass = if self.one_pass() {
            self.one_pass_bytes()?
        } else {
            0
        };
        tracers
            .checked_mul(BYTES_PER_TRACER)?
            .checked_add(surface)?
            .checked_add(one_pass)?
            .checked_add(BYTES_FIXED)
    }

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
        "paths.dt = {dt}: {species} species × {tracers} tracers × {samples} samples would make a recording of {}{}; the output folder's disk has {} free",
        need.map_or("more than 16 EiB".into(), human_bytes),
        surface.map_or(" at least, before its surface".into(), |s| format!(" at most, {} of it the surface and paths", human_bytes(s))),
        human_bytes(*available)
    )]
    Disk {
        dt: f64,
        species: usize,
        tracers: usize,
        samples: usize,
        need: Option<u64>,
        /// The scene messages' bytes, once they are encoded; `None` before the run.
        surface: Option<u64>,
        available: u64,
    },
    #[error(
        "paths.formats: the table of {} rows (species × tracers × samples, paths.dt = {dt}) would take {} at most; the output folder's disk has {} free",
        rows.map_or("more than 1.8e19".into(), |r| r.to_string()),
        need.map_or("more than 16 EiB".into(), human_bytes),
        human_bytes(*available)
    )]
    Table {
        dt: f64,
        rows: Option<u64>,
        need: Option<u64>,
        available: u64,
    },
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
