//! JSON: the numbers behind the figures (`field.json`, `loops.json`) and the study's targets
//! (`bars.json`). The recording's summary is written beside the recording (`mcap`).

use super::{Artefact, Block, Context, ExportError, Exported, Exporter};

pub struct Json;

impl Exporter for Json {
    fn export(&self, block: &Block, _: &Context) -> Result<Exported, ExportError> {
        Ok(match block {
            Block::Field(d) => vec![Artefact::json("field.json", d)?],
            Block::Loops(d) => vec![Artefact::json("loops.json", d)?],
            Block::Study(d) => match &d.bars {
                Some(bars) => vec![Artefact::json_pretty("bars.json", bars)?],
                None => vec![],
            },
            Block::Paths(_) => vec![],
        }
        .into())
    }
}
