//! CSV: every loop of a sweep, and the study by configuration and by start. Numbers are written
//! with full round-trip precision (`{:e}`); an absent value is an empty cell.

use super::{Artefact, Block, Context, ExportError, Exported, Exporter};
use crate::loops::LoopResult;
use crate::mixing::{FlowMixing, MixingData, RegionKey};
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

/// A text cell, quoted as RFC 4180 asks where it holds a comma, a quote or a line break.
fn text_cell(t: Option<&str>) -> String {
    match t {
        Some(t) if t.contains([',', '"', '\n', '\r']) => format!("\"{}\"", t.replace('"', "\"\"")),
        Some(t) => t.to_string(),
        None => String::new(),
    }
}

/// One row per loop, with the time it spends in each region and half where measured.
pub fn loops(results: &[LoopResult]) -> String {
    let mut header: Vec<String> = [
        "species",
        "y0",
        "period",
        "period_error",
        "drift",
        "drift_error",
        "closure_error",
        "rhs_evals",
        "steps",
        "rejected",
        "events",
        "check_rhs_evals",
        "status",
        "reason",
    ]
    .map(String::from)
    .to_vec();
    header.extend(RegionKey::ALL.map(|k| format!("t_{}", k.name())));
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    table(
        &header,
        results.iter().map(|r| {
            let mut row = vec![
                r.species.name().into(),
                e(r.y0),
                opt(r.period),
                opt(r.period_error),
                opt(r.drift),
                opt(r.drift_error),
                opt(r.closure_error),
                r.rhs_evals.to_string(),
                r.steps.to_string(),
                r.rejected.to_string(),
                r.events.to_string(),
                r.check_rhs_evals.to_string(),
                r.status.name().into(),
                text_cell(r.reason.as_deref()),
            ];
            row.extend(RegionKey::ALL.map(|k| opt(r.time_in.get(k))));
            row
        }),
    )
}

/// The header of [`mixing_rows`].
pub fn mixing_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "family",
        "lambda",
        "width",
        "small_fraction",
        "species",
        "area",
        "flux",
        "mean_recirculation_time",
        "flux_weighted_mean_period",
        "mean_downslope_speed",
        "flux_weighted_mean_speed",
        "longitudinal_segregation_rate",
        "intensity_of_segregation",
        "surface_small_fraction",
        "base_small_fraction",
    ]
    .map(String::from)
    .to_vec();
    for k in RegionKey::ALL {
        h.push(format!("mass_{}", k.name()));
    }
    for k in RegionKey::ALL {
        h.push(format!("loop_mass_{}", k.name()));
    }
    h.extend(
        [
            "unresolved_flux",
            "mass_error",
            "kac_difference",
            "loops",
            "converged",
        ]
        .map(String::from),
    );
    h
}

/// One row per species of a flow (one row with no species for `Λ = ∞`), tagged `family`.
pub fn mixing_rows(family: &str, m: &FlowMixing) -> Vec<Vec<String>> {
    let lead = |species: &str| {
        vec![
            family.to_string(),
            if m.flow.lambda.is_finite() {
                e(m.flow.lambda)
            } else {
                "inf".into()
            },
            e(m.flow.width),
            e(m.flow.small_fraction),
            species.to_string(),
        ]
    };
    let field = [
        e(m.longitudinal_segregation_rate),
        e(m.field.intensity_of_segregation),
        e(m.field.surface_small_fraction),
        e(m.field.base_small_fraction),
    ];
    if m.species.is_empty() {
        let mut r = lead("");
        r.extend(std::iter::repeat_n(String::new(), 6));
        r.extend(field);
        r.extend(std::iter::repeat_n(String::new(), 2 * RegionKey::COUNT + 5));
        return vec![r];
    }
    m.species
        .iter()
        .map(|s| {
            let mut r = lead(s.species.name());
            r.extend([
                e(s.area),
                e(s.flux),
                e(s.mean_recirculation_time),
                opt(s.flux_weighted_mean_period),
                e(s.mean_downslope_speed),
                opt(s.flux_weighted_mean_speed),
            ]);
            r.extend(field.iter().cloned());
            r.extend(RegionKey::ALL.map(|k| e(s.region_mass.get(k))));
            r.extend(RegionKey::ALL.map(|k| opt(s.loop_region_mass.map(|l| l.get(k)))));
            r.extend([
                e(s.lagrangian.unresolved_flux),
                e(s.lagrangian.mass_error),
                e(s.kac_difference),
                s.lagrangian.loops.to_string(),
                s.converged.to_string(),
            ]);
            r
        })
        .collect()
}

/// `mixing.csv`: the flow, then each member of the families.
pub fn mixing(d: &MixingData) -> String {
    let header = mixing_header();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut rows = mixing_rows("flow", &d.flow);
    for m in &d.lambda_family {
        rows.extend(mixing_rows("lambda", m));
    }
    for m in &d.mix_family {
        rows.extend(mixing_rows("mix", &m.mixing));
    }
    table(&header, rows.into_iter())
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
            "reason",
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
                    text_cell(p.reason.as_deref()),
                    p.rhs_evals.to_string(),
                    format!("{:.3}", p.micros),
                    p.failed.to_string(),
                    p.near_singular.to_string(),
                ]
            })
        }),
    )
}

/// Every method's error bar against its true error (see `study::BarPoint`).
pub fn error_bars(data: &StudyData) -> String {
    table(
        &[
            "species",
            "method",
            "starts",
            "y0",
            "reference",
            "period",
            "error",
            "period_error",
            "status",
            "outside",
        ],
        data.error_bars.iter().map(|p| {
            vec![
                p.species.name().into(),
                p.method.name().into(),
                p.starts.into(),
                e(p.y0),
                e(p.reference),
                opt(p.period),
                opt(p.error),
                opt(p.period_error),
                p.status.name().into(),
                p.outside().to_string(),
            ]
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
            "reason",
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
                text_cell(p.reason.as_deref()),
                e(p.allowed),
                p.silently_wrong.to_string(),
            ]
        }),
    )
}

/// The released line: one row per species and mesh time.
pub fn line(lines: &[crate::line::SpeciesLine]) -> String {
    table(
        &[
            "t",
            "species",
            "x_mean",
            "x_std",
            "y_mean",
            "y_std",
            "z_mean",
            "z_std",
            "length_2d",
            "length_3d",
            "layers",
            "resolution",
            "unresolved",
            "length_2d_error",
            "length_3d_error",
            "length_2d_core",
            "length_3d_core",
        ],
        lines.iter().flat_map(|l| {
            l.times.iter().map(|t| {
                vec![
                    e(t.t),
                    l.species.name().to_string(),
                    e(t.x_mean),
                    e(t.x_std),
                    e(t.y_mean),
                    e(t.y_std),
                    e(t.z_mean),
                    e(t.z_std),
                    e(t.length_2d),
                    e(t.length_3d),
                    t.layers.to_string(),
                    e(t.resolution),
                    t.unresolved.to_string(),
                    e(t.length_2d_error),
                    e(t.length_3d_error),
                    e(t.length_2d_core),
                    e(t.length_3d_core),
                ]
            })
        }),
    )
}

/// `loops.csv`, `study.csv`, `study-points.csv`, `approach.csv`, `mixing.csv` and `line.csv`.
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
                if !d.error_bars.is_empty() {
                    v.push(Artefact::text("error-bars.csv", error_bars(d)));
                }
                if !d.approach.is_empty() {
                    v.push(Artefact::text("approach.csv", approach(d)));
                }
                v
            }
            Block::Mixing(d) => vec![Artefact::text("mixing.csv", mixing(d))],
            Block::Paths(d, _) => vec![Artefact::text("line.csv", line(&d.line))],
            Block::Field(_) => vec![],
        }
        .into())
    }
}
