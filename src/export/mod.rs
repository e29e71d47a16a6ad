//! Everything a run writes. Each output format is one exporter behind [`Exporter`], in its own
//! file; [`EXPORTERS`] lists them, and each decides which files it writes for a block.
//! [`folder`] replaces a scene's folder with them whole, or not at all.

pub mod csv;
pub mod folder;
pub mod json;
pub mod mcap;
pub mod notes;
pub mod palette;
pub mod svg;

use crate::field::FieldData;
use crate::flow::Flow;
use crate::loops::LoopsData;
use crate::mixing::MixingData;
use crate::paths::PathsData;
use crate::study::StudyData;
use serde::Serialize;

/// What one block of a scene produced.
#[derive(Debug, Clone)]
pub enum Block {
    Field(FieldData),
    Loops(LoopsData),
    Study(StudyData),
    /// Paths, and what their recording holds.
    Paths(PathsData, mcap::Recording),
    Mixing(MixingData),
}

/// What the exporters need of the scene a block belongs to: the flow and its mix for titles
/// and labels, and which figures were asked for.
pub struct Context<'a> {
    pub flow: Flow,
    /// The mix as the scene gives it, `"LARGE:SMALL"`.
    pub mix: &'a str,
    /// The loops' drift figure (`loops.drift`).
    pub drift: bool,
    /// The paths' figures (`paths.figures`).
    pub figures: bool,
}

/// One output file: its name inside the scene's folder and its bytes.
#[derive(Debug, Clone)]
pub struct Artefact {
    pub name: String,
    pub bytes: Vec<u8>,
}

/// What an exporter made of a block: files, and lines for a person to read.
#[derive(Debug, Clone, Default)]
pub struct Exported {
    pub artefacts: Vec<Artefact>,
    pub notes: Vec<String>,
}

impl From<Vec<Artefact>> for Exported {
    fn from(artefacts: Vec<Artefact>) -> Exported {
        Exported {
            artefacts,
            notes: Vec::new(),
        }
    }
}

/// Why an output could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error(transparent)]
    Plot(#[from] svg::PlotError),
    #[error(transparent)]
    Record(#[from] mcap::RecordError),
    #[error("serialising")]
    Json(#[from] serde_json::Error),
}

/// One output format.
pub trait Exporter: Sync {
    /// The files (and notes) this format makes of `block`; none where it has nothing to say.
    fn export(&self, block: &Block, ctx: &Context) -> Result<Exported, ExportError>;
}

/// Every format, in the order their files are written.
pub const EXPORTERS: &[&dyn Exporter] = &[&svg::Svg, &csv::Csv, &json::Json, &notes::Notes];

impl Artefact {
    /// Compact JSON, for the numbers behind figures.
    pub fn json<T: Serialize>(name: &str, value: &T) -> Result<Artefact, serde_json::Error> {
        Artefact::json_as(name, value, false)
    }

    /// Indented JSON, for files people read.
    pub fn json_pretty<T: Serialize>(name: &str, value: &T) -> Result<Artefact, serde_json::Error> {
        Artefact::json_as(name, value, true)
    }

    fn json_as<T: Serialize>(
        name: &str,
        value: &T,
        pretty: bool,
    ) -> Result<Artefact, serde_json::Error> {
        let mut bytes = if pretty {
            serde_json::to_vec_pretty(value)?
        } else {
            serde_json::to_vec(value)?
        };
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
}
