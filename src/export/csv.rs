//! CSV: every loop of a sweep, and the study by configuration and by start. Numbers are written
//! with full round-trip precision (`{:e}`); an absent value is an empty cell.

use super::{Artefact, Block, Context, ExportError, Exported, Exporter};
use crate::loops::LoopResult;
use crate::study::StudyData;

/// A CSV table from a header and rows of cells.
fn table(header: &[&str], rows: impl Iterator<Item = Vec<String>>) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&r.join(","));
        s.push('\n');
    }
    s
}

fn e(x: f64) -> String {
    format!("{x:e}")
}

fn opt(v: Option<f64>) -> String {
    v.map(e).unwrap_or_default()
}

/// One row per loop.
pub fn loops(results: &[LoopResult]) -> String {
    table(
        &[
            "species",
            "y0",
            "period",
            "drift",
            "closure_error",
            "rhs_evals",
            "steps",
            "rejected",
            "events",
            "status",
        ],
        results.iter().map(|r| {
            vec![
                r.species.name().into(),
                e(r.y0),
                opt(r.period),
                opt(r.drift),
                opt(r.closure_error),
                r.rhs_evals.to_string(),
                r.steps.to_string(),
                r.rejected.to_string(),
                r.events.to_string(),
                r.status.name().into(),
            ]
        }),
    )
}

/// One row per configuration and species.
pub fn study_summary(data: &StudyData) -> String {
    table(
        &[
            "species",
            "method",
            "tolerance",
            "starts",
            "ok",
            "failures",
            "median_rel_error",
            "max_rel_error",
            "max_rel_error_regular",
            "mean_rhs_evals",
            "mean_micros",
        ],
        data.rows.iter().map(|r| {
            vec![
                r.species.name().into(),
                r.method.name().into(),
                e(r.tolerance),
                r.starts.to_string(),
                r.ok.to_string(),
                r.failures.to_string(),
                opt(r.median_rel_error),
                opt(r.max_rel_error),
                opt(r.max_rel_error_regular),
                format!("{:.1}", r.mean_rhs_evals),
                format!("{:.3}", r.mean_micros),
            ]
        }),
    )
}

/// Every start of every configuration.
pub fn study_points(data: &StudyData) -> String {
    table(
        &[
            "species",
            "method",
            "tolerance",
            "y0",
            "reference",
            "period",
            "rel_error",
            "status",
            "rhs_evals",
            "micros",
            "failed",
            "near_singular",
        ],
        data.rows.iter().flat_map(|r| {
            r.points.iter().map(move |p| {
                vec![
                    r.species.name().into(),
                    r.method.name().into(),
                    e(r.tolerance),
                    e(p.y0),
                    e(p.reference),
                    opt(p.period),
                    opt(p.rel_error),
                    p.status.name().into(),
                    p.rhs_evals.to_string(),
                    format!("{:.3}", p.micros),
                    p.failed.to_string(),
                    p.near_singular.to_string(),
                ]
            })
        }),
    )
}

/// Every configuration at every approach start.
pub fn approach(data: &StudyData) -> String {
    table(
        &[
            "species",
            "method",
            "tolerance",
            "point",
            "side",
            "distance",
            "y0",
            "reference",
            "period",
            "rel_error",
            "status",
            "allowed",
            "silently_wrong",
        ],
        data.approach.iter().map(|p| {
            vec![
                p.species.name().into(),
                p.method.name().into(),
                e(p.tolerance),
                p.start.point.into(),
                e(p.start.side),
                e(p.start.distance),
                e(p.start.y0),
                e(p.reference),
                opt(p.period),
                opt(p.rel_error),
                p.status.name().into(),
                e(p.allowed),
                p.silently_wrong.to_string(),
            ]
        }),
    )
}

/// `loops.csv`, `study.csv`, `study-points.csv` and `approach.csv`.
pub struct Csv;

impl Exporter for Csv {
    fn export(&self, block: &Block, _: &Context) -> Result<Exported, ExportError> {
        Ok(match block {
            Block::Loops(d) => vec![Artefact::text("loops.csv", loops(&d.results))],
            Block::Study(d) => {
                let mut v = vec![
                    Artefact::text("study.csv", study_summary(d)),
                    Artefact::text("study-points.csv", study_points(d)),
                ];
                if !d.approach.is_empty() {
                    v.push(Artefact::text("approach.csv", approach(d)));
                }
                v
            }
            Block::Field(_) | Block::Paths(..) => vec![],
        }
        .into())
    }
}
