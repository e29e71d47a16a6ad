//! Writing what a run produces. Every file is written under a temporary name in its final folder
//! and renamed into place, so a failed run never leaves a half-written file.

use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One output file: its name inside the scene's folder and its bytes.
#[derive(Debug, Clone)]
pub struct Artefact {
    pub name: String,
    pub bytes: Vec<u8>,
}

impl Artefact {
    /// Compact JSON, for the numbers behind figures.
    pub fn json<T: Serialize>(name: &str, value: &T) -> Result<Artefact, serde_json::Error> {
        let mut bytes = serde_json::to_vec(value)?;
        bytes.push(b'\n');
        Ok(Artefact {
            name: name.to_string(),
            bytes,
        })
    }

    /// Indented JSON, for files people read.
    pub fn json_pretty<T: Serialize>(name: &str, value: &T) -> Result<Artefact, serde_json::Error> {
        let mut bytes = serde_json::to_vec_pretty(value)?;
        bytes.push(b'\n');
        Ok(Artefact {
            name: name.to_string(),
            bytes,
        })
    }

    pub fn text(name: &str, text: String) -> Artefact {
        Artefact {
            name: name.to_string(),
            bytes: text.into_bytes(),
        }
    }

    /// CSV from a header and rows; numbers are written with full round-trip precision.
    pub fn csv(name: &str, header: &[&str], rows: &[Vec<f64>]) -> Artefact {
        let mut s = header.join(",");
        s.push('\n');
        for r in rows {
            let cells: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            s.push_str(&cells.join(","));
            s.push('\n');
        }
        Artefact::text(name, s)
    }
}

/// Writes `bytes` to `path` through a temporary sibling and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp: PathBuf = dir.join(format!(".{file_name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes every artefact into `dir`, returning the paths written.
pub fn write_all(dir: &Path, artefacts: &[Artefact]) -> std::io::Result<Vec<PathBuf>> {
    artefacts
        .iter()
        .map(|a| {
            let p = dir.join(&a.name);
            write_atomic(&p, &a.bytes).map(|_| p)
        })
        .collect()
}
