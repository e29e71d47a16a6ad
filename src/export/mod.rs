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
pub mod table;
pub mod vtk;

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
    /// Paths, and what the files streamed while they ran hold.
    Paths(PathsData, Streamed),
    Mixing(MixingData),
}

/// A file a `paths` block streams while it runs (`paths.formats`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// `paths.mcap`, for Foxglove.
    Mcap,
    /// `tracers.parquet`, a row per tracer and sample, for data frames.
    Parquet,
    /// `paths.pvd` and `vtk/*.vtp`, a VTK time series for ParaView.
    Vtk,
}

impl Format {
    pub const ALL: [Format; 3] = [Format::Mcap, Format::Parquet, Format::Vtk];

    pub fn name(self) -> &'static str {
        match self {
            Format::Mcap => "mcap",
            Format::Parquet => "parquet",
            Format::Vtk => "vtk",
        }
    }

    /// The file's name in the scene's folder.
    pub fn file(self) -> &'static str {
        match self {
            Format::Mcap => "paths.mcap",
            Format::Parquet => table::FILE,
            Format::Vtk => vtk::FILE,
        }
    }
}

/// What the files a `paths` block streamed hold: each format asked for, and the wall time of
/// the whole block, from the first run to every file synced on disk.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Streamed {
    pub mcap: Option<mcap::Recording>,
    pub parquet: Option<table::Written>,
    pub vtk: Option<vtk::Written>,
    pub wall_seconds: f64,
}

impl Streamed {
    /// The samples streamed, the wall time from the first run to the files on disk, seconds,
    /// and samples a second over it.
    pub fn throughput(&self, data: &PathsData) -> (u64, f64, f64) {
        let samples: u64 = data
            .species
            .iter()
            .flat_map(|s| s.reached.iter().map(|&r| r as u64))
            .sum();
        let wall = self.wall_seconds.max(data.seconds);
        (samples, wall, samples as f64 / wall.max(1e-9))
    }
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
