//! Replacing a scene's output folder whole or not at all.
//!
//! Every file of a scene is written and synced into a staging folder beside the target
//! (`.NAME.staging-PID`), and the staging folder is then swapped with the old folder in one
//! atomic `renameat2(RENAME_EXCHANGE)` (a plain rename when there is none), so that at every
//! moment `NAME/` holds either the old run or the new one, whole. What a killed run leaves behind
//! (a staging folder, or the old folder of an interrupted swap) is removed or restored by the
//! next run, which says so. The output folder is locked (an advisory `flock`) for as long as a
//! run holds it, so a second run on the same output is refused at once.

use super::Artefact;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why outputs could not be written; every variant names the path.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error(
        "output folder {} is in use by another stripes run; wait for it to finish or choose another --out",
        .0.display()
    )]
    Busy(PathBuf),
    #[error(
        "{}: exists and is not a folder; a scene's outputs replace a folder of that name, so move it away or choose another --out",
        .0.display()
    )]
    NotAFolder(PathBuf),
}

/// Removes what is at `path`, a folder with everything in it or a file (or link), whichever
/// a crash or a user left there.
fn remove_any(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => std::fs::remove_dir_all(path),
        Ok(_) => std::fs::remove_file(path),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |error| WriteError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// How one file is written; tests swap in writers that fail.
pub trait FileWriter {
    fn write(&mut self, path: &Path, bytes: &[u8]) -> std::io::Result<()>;
}

/// Creates the file, writes it and syncs it to disk.
pub struct Synced;

impl FileWriter for Synced {
    fn write(&mut self, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
        let mut f = File::create(path)?;
        f.write_all(bytes)?;
        f.sync_all()
    }
}

/// A file written as a stream and sent to disk as it goes: every [`SyncedStream::EVERY`] bytes
/// the data so far is flushed and its write-back started without waiting for it (Linux
/// `sync_file_range`), so that dirty pages do not pile up and closing it, which syncs it whole,
/// waits for the last stretch only.
pub struct SyncedStream {
    buf: std::io::BufWriter<File>,
    unsynced: u64,
}

impl SyncedStream {
    /// Bytes written between syncs.
    pub const EVERY: u64 = 32 << 20;

    pub fn create(path: &Path) -> std::io::Result<SyncedStream> {
        Ok(SyncedStream {
            buf: std::io::BufWriter::with_capacity(1 << 20, File::create(path)?),
            unsynced: 0,
        })
    }

    /// Flushes and syncs what is left; the file is whole on disk when this returns.
    pub fn close(mut self) -> std::io::Result<()> {
        self.buf.flush()?;
        self.buf.get_ref().sync_all()
    }
}

impl Write for SyncedStream {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        let n = self.buf.write(b)?;
        self.unsynced += n as u64;
        if self.unsynced >= Self::EVERY {
            self.buf.flush()?;
            start_writeback(self.buf.get_ref())?;
            self.unsynced = 0;
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.buf.flush()
    }
}

impl std::io::Seek for SyncedStream {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.buf.seek(pos)
    }
}

/// Starts writing `f`'s dirty pages to disk, without waiting.
#[cfg(target_os = "linux")]
fn start_writeback(f: &File) -> std::io::Result<()> {
    use std::os::unix::io::AsRawFd;
    // SAFETY: a valid open file descriptor; offset 0 and length 0 mean the whole file.
    let r = unsafe { libc::sync_file_range(f.as_raw_fd(), 0, 0, libc::SYNC_FILE_RANGE_WRITE) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn start_writeback(f: &File) -> std::io::Result<()> {
    f.sync_data()
}

/// The output folder of a run, locked while this value lives.
pub struct OutputRoot {
    dir: PathBuf,
    _lock: File,
}

fn staging_name(name: &str, pid: u32) -> String {
    format!(".{name}.staging-{pid}")
}

fn sync_dir(dir: &Path) -> Result<(), WriteError> {
    File::open(dir).and_then(|d| d.sync_all()).map_err(io(dir))
}

impl OutputRoot {
    /// Creates and locks `dir`, and clears what killed runs left in it. Returns lines saying
    /// what was cleared.
    pub fn open(dir: &Path) -> Result<(OutputRoot, Vec<String>), WriteError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let lock = File::open(dir).map_err(io(dir))?;
        if lock.try_lock().is_err() {
            return Err(WriteError::Busy(dir.to_path_buf()));
        }
        let mut notes = Vec::new();
        let entries = std::fs::read_dir(dir).map_err(io(dir))?;
        let mut olds = Vec::new();
        for e in entries.flatten() {
            let file = e.file_name().to_string_lossy().into_owned();
            let path = e.path();
            if file.starts_with('.') && file.contains(".staging-") {
                remove_any(&path).map_err(io(&path))?;
                notes.push(format!(
                    "removed {}, left by a run that did not finish",
                    path.display()
                ));
            } else if let Some(rest) = file.strip_prefix('.')
                && let Some((name, _)) = rest.rsplit_once(".old-")
            {
                olds.push((name.to_string(), path));
            }
        }
        for (name, path) in olds {
            let target = dir.join(&name);
            if target.exists() {
                remove_any(&path).map_err(io(&path))?;
                notes.push(format!(
                    "removed {}, left by an interrupted swap",
                    path.display()
                ));
            } else {
                std::fs::rename(&path, &target).map_err(io(&target))?;
                notes.push(format!(
                    "restored {} from an interrupted swap",
                    target.display()
                ));
            }
        }
        Ok((
            OutputRoot {
                dir: dir.to_path_buf(),
                _lock: lock,
            },
            notes,
        ))
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Refuses a scene whose `DIR/name` is something other than a folder (a file, a link to
    /// one): its outputs would replace it, and the user's file with them.
    pub fn check_target(&self, name: &str) -> Result<(), WriteError> {
        let target = self.dir.join(name);
        match std::fs::metadata(&target) {
            Ok(m) if !m.is_dir() => Err(WriteError::NotAFolder(target)),
            _ => Ok(()),
        }
    }

    /// Replaces `DIR/name/` by exactly `artefacts`, whole, or leaves the old folder as it was.
    /// Returns the paths written.
    pub fn replace(
        &self,
        name: &str,
        artefacts: &[Artefact],
        writer: &mut dyn FileWriter,
    ) -> Result<Vec<PathBuf>, WriteError> {
        let staging = self.stage(name)?;
        let written = staging.write(artefacts, writer)?;
        staging.commit()?;
        Ok(written)
    }

    /// A new staging folder for `DIR/name/`: files are written into it (also while a run
    /// streams them), and [`Staging::commit`] swaps it in. Dropped uncommitted, it is removed
    /// and the old folder stays as it was.
    pub fn stage(&self, name: &str) -> Result<Staging<'_>, WriteError> {
        self.check_target(name)?;
        let dir = self.dir.join(staging_name(name, std::process::id()));
        remove_any(&dir).map_err(io(&dir))?;
        std::fs::create_dir(&dir).map_err(io(&dir))?;
        Ok(Staging {
            root: self,
            name: name.to_string(),
            dir,
        })
    }
}

/// A scene's folder being written, beside the one it will replace.
pub struct Staging<'a> {
    root: &'a OutputRoot,
    name: String,
    dir: PathBuf,
}

impl Staging<'_> {
    /// Where the new files go.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes `artefacts` into the staging folder; returns where they will be once committed.
    pub fn write(
        &self,
        artefacts: &[Artefact],
        writer: &mut dyn FileWriter,
    ) -> Result<Vec<PathBuf>, WriteError> {
        for a in artefacts {
            let p = self.dir.join(&a.name);
            writer.write(&p, &a.bytes).map_err(io(&p))?;
        }
        let target = self.root.dir.join(&self.name);
        Ok(artefacts.iter().map(|a| target.join(&a.name)).collect())
    }

    /// Swaps the staging folder in for the old one, in one step.
    pub fn commit(self) -> Result<(), WriteError> {
        let target = self.root.dir.join(&self.name);
        sync_dir(&self.dir)?;
        swap_in(&self.dir, &target, &self.root.dir)?;
        sync_dir(&self.root.dir)
        // Drop removes what is left at the staging name: after the swap, the old folder.
    }
}

impl Drop for Staging<'_> {
    fn drop(&mut self) {
        let _ = remove_any(&self.dir);
    }
}

/// Puts `staging` at `target` in one step: an exchange when `target` exists (the old folder is
/// then at `staging`), a rename otherwise.
fn swap_in(staging: &Path, target: &Path, dir: &Path) -> Result<(), WriteError> {
    if !target.exists() {
        return std::fs::rename(staging, target).map_err(io(target));
    }
    exchange(staging, target).or_else(|_| {
        // Without an atomic exchange: move the old folder aside under a name the next run
        // restores from, then move the new one in.
        let old = dir.join(format!(
            ".{}.old-{}",
            target.file_name().unwrap_or_default().to_string_lossy(),
            std::process::id()
        ));
        std::fs::rename(target, &old).map_err(io(&old))?;
        std::fs::rename(staging, target).map_err(io(target))?;
        std::fs::rename(&old, staging).map_err(io(staging))
    })
}

#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| {
        std::ffi::CString::new(p.as_os_str().as_bytes())
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))
    };
    let (ca, cb) = (c(a)?, c(b)?);
    // SAFETY: both paths are valid NUL-terminated strings for the duration of the call.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "no atomic exchange",
    ))
}

/// Removes this process's staging folders in `dir` (for a signal handler: a run stopped by
/// SIGINT or SIGTERM leaves nothing new behind).
pub fn remove_own_staging(dir: &Path) {
    let suffix = format!(".staging-{}", std::process::id());
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().ends_with(&suffix) {
                let _ = remove_any(&e.path());
            }
        }
    }
}
