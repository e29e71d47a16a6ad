//! JSON: the numbers behind the figures (`field.json`, `loops.json`) and the study's targets
//! (`bars.json`), and what a recording holds (`paths-summary.json`).

use super::{Artefact, Block, Context, ExportError, Exported, Exporter};
use crate::paths::PathsData;
use serde_json::json;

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
            Block::Paths(data, rec) => vec![
                paths_summary(data, rec)?,
                Artefact::json_pretty(
                    "line.json",
                    &json!({
                        "lambda": data.lambda,
                        "width": data.width,
                        "small_fraction": data.small_fraction,
                        "dt": data.dt,
                        "t_end": data.t_end,
                        "resolution": data.resolution,
                        "species": data.line,
                    }),
                )?,
            ],
            Block::Mixing(d) => vec![Artefact::json("mixing.json", d)?],
        }
        .into())
    }
}

/// The tracers that did not end `ok`, by status: how many, and what the status means.
fn failures(status: &[crate::integrate::Status]) -> Vec<serde_json::Value> {
    let mut counts = std::collections::BTreeMap::new();
    for st in status.iter().filter(|st| st.reason().is_some()) {
        counts.entry(st.name()).or_insert((0usize, st.reason())).0 += 1;
    }
    counts
        .into_iter()
        .map(|(name, (count, reason))| json!({"status": name, "count": count, "reason": reason}))
        .collect()
}

/// `paths-summary.json`: the recording and the table (`null` when not asked for), the throughput, and each species' runs and surface.
fn paths_summary(data: &PathsData, rec: &super::Streamed) -> Result<Artefact, serde_json::Error> {
    let (samples, wall, rate) = rec.throughput(data);
    Artefact::json_pretty(
        "paths-summary.json",
        &json!({
            "recording": rec.mcap,
            "table": rec.parquet,
            "vtk": rec.vtk,
            "seconds": wall,
            "samples": samples,
            "samples_per_second": rate,
            "samples_per_tracer": data.samples,
            "dt": data.dt,
            "t_end": data.t_end,
            "refine_cap": data.refine_cap,
            "line_seconds": data.line_seconds,
            "species": data.species.iter().map(|s| json!({
                "species": s.species,
                "tracers": s.starts.len(),
                "surface_rows": s.surface.points.len(),
                "surface_columns": s.surface.times.len(),
                "end_line_points": s.end_line.len(),
                "end_line_capped": s.end_line_capped,
                "gaps_left": s.gaps_left,
                "refine_failed": s.refine_failed,
                "stats": s.stats,
                "failed": s.failed(),
                "failures": failures(&s.status),
            })).collect::<Vec<_>>(),
        }),
    )
}
