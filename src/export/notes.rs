//! Lines for a person: what each sweep and study found and what each recording holds, printed
//! by the command line.

use super::Streamed;
use super::{Block, Context, ExportError, Exported, Exporter};
use crate::paths::{END_LINE_CAP, END_LINE_GAP, MESH_GAP, PathsData, human_bytes};
use crate::study::Targets;
use crate::tracer::Species;

fn verdict(ok: bool) -> &'static str {
    if ok { "met" } else { "MISSED" }
}

/// The study's targets as sentences.
pub fn study_summary(b: &Targets) -> Vec<String> {
    let fmt = |v: Option<f64>| {
        v.map(|x| format!("{x:.2e}"))
            .unwrap_or_else(|| "none".into())
    };
    let errs: Vec<String> = b
        .dop853_regions_max_error_at_1e_12
        .iter()
        .map(|(s, e)| format!("{} {}", s.name(), fmt(*e)))
        .collect();
    let ok = b
        .dop853_regions_max_error_at_1e_12
        .iter()
        .all(|(_, e)| e.is_some_and(|e| e <= 1e-10));
    let ratios: Vec<String> = b
        .eval_ratio_to_bulk_at_1e_12
        .iter()
        .map(|(s, r)| {
            format!(
                "{} {}",
                s.name(),
                r.map_or("none".into(), |r| format!("{r:.2}"))
            )
        })
        .collect();
    let rok = b
        .eval_ratio_to_bulk_at_1e_12
        .iter()
        .all(|(_, r)| r.is_some_and(|r| r <= 1.5));
    let mut out = vec![
        format!(
            "dop853-regions at rtol 1e-12, max relative error away from singular points: {} (bar 1e-10: {})",
            errs.join(", "),
            verdict(ok)
        ),
        format!(
            "dop853-regions RHS evaluations per loop over bulk's at rtol 1e-12: {} (bar 1.5: {})",
            ratios.join(", "),
            verdict(rok)
        ),
    ];
    for p in &b.plain_vs_regions_at_1e_12 {
        out.push(format!(
            "{}: plain dop853 {:.0} evals per loop, max error {}; dop853-regions {:.0}, max error {}",
            p.species.name(),
            p.plain_evals,
            fmt(p.plain_max_error),
            p.regions_evals,
            fmt(p.regions_max_error)
        ));
    }
    out.push(format!(
        "study wall time {:.1} s (bar 60 s: {})",
        b.wall_seconds,
        verdict(b.wall_seconds < 60.0)
    ));
    out
}

/// The released line at the end time, per species: its length (outside the cores, with its
/// error bar; inside them), its layers, its spread against the ballistic limit, the turns of
/// the first and last highlighted tracers; and what the measures cost.
fn line_notes(data: &PathsData) -> Vec<String> {
    let mut out: Vec<String> = data
        .line
        .iter()
        .filter_map(|l| {
            let t = l.times.last()?;
            let turns = |h: Option<&crate::line::HighlightTurns>| {
                h.and_then(|h| h.turns)
                    .map_or("-".to_string(), |v| format!("{v:.2}"))
            };
            Some(format!(
                "line {} at t = {}: L = {:.4} ± {:.1e} outside the cores ({:.3} inside), {} layers, σ_x/t = {:.4e} (ballistic limit {}), turns {} to {}{}",
                l.species.name(),
                t.t,
                t.length_2d,
                t.length_2d_error,
                t.length_2d_core,
                t.layers,
                t.x_std / t.t,
                l.ballistic_limit.map_or("-".to_string(), |v| format!("{v:.4e}")),
                turns(l.highlighted.first()),
                turns(l.highlighted.last()),
                if t.unresolved > 0 {
                    format!(", {} gaps unresolved", t.unresolved)
                } else {
                    String::new()
                }
            ))
        })
        .collect();
    out.push(format!(
        "line measures took {:.3} s of the release's {:.2} s",
        data.line_seconds, data.seconds
    ));
    out
}

/// What was recorded, and the gaps the refinement left or could not fill.
fn paths_summary(data: &PathsData, rec: &Streamed) -> Vec<String> {
    let tracers: usize = data.species.iter().map(|s| s.starts.len()).sum();
    let all_failed: usize = data.species.iter().map(|s| s.failed()).sum();
    let per_species = data.species.first().map_or(0, |s| s.starts.len());
    let (_, wall, rate) = rec.throughput(data);
    let mut files = Vec::new();
    let mut writing = 0.0;
    if let Some(m) = &rec.mcap {
        files.push(format!("paths.mcap {}", human_bytes(m.bytes)));
        writing += m.seconds;
    }
    if let Some(t) = &rec.parquet {
        files.push(format!(
            "{} {} ({} rows)",
            super::table::FILE,
            human_bytes(t.bytes),
            t.rows
        ));
        writing += t.seconds;
    }
    if let Some(v) = &rec.vtk {
        files.push(format!(
            "{} and {} files in {}/ {} ({} sample times)",
            super::vtk::FILE,
            v.files - 1,
            super::vtk::DIR,
            human_bytes(v.bytes),
            v.times
        ));
        writing += v.seconds;
    }
    let files = if files.is_empty() {
        "no files streamed (paths.formats = [])".to_string()
    } else {
        files.join(", ")
    };
    let note = format!(
        "{files}: {} species × {per_species} tracers × {} samples ({tracers} tracers, {all_failed} failed); \
         {wall:.2} s from the first run to the files on disk ({writing:.2} s encoding and writing), {} samples/s",
        data.species.len(),
        data.samples,
        if rate >= 1e6 {
            format!("{:.1} M", rate / 1e6)
        } else {
            format!("{:.0} k", rate / 1e3)
        },
    );
    std::iter::once(note)
        .chain(data.species.iter().flat_map(|s| {
            let name = s.species.name();
            // The targets the refinement worked to: the end-time line a quarter of the mesh's.
            let (gap, mesh) = (
                crate::number::shown(data.resolution * (END_LINE_GAP / MESH_GAP)),
                crate::number::shown(data.resolution),
            );
            let mut lines = Vec::new();
            if s.end_line_capped {
                lines.push(format!(
                    "{name}: the refinement stopped at its cap of {} added tracers with {} gaps over {gap} W (end-time line) or {mesh} W (surface) left{}",
                    data.refine_cap,
                    s.gaps_left,
                    if data.refine_cap < END_LINE_CAP {
                        " (the cap is what paths.max_tracer_time leaves after the tracers asked for; raise it to refine further)"
                    } else {
                        ""
                    }
                ));
            } else if s.gaps_left > 0 {
                lines.push(format!(
                    "{name}: {} gaps over {gap} W (end-time line) or {mesh} W (surface) left between release points a rounding apart: the flow map jumps there (next to a fan centre, or where the method's steps are too coarse)",
                    s.gaps_left
                ));
            }
            if s.refine_failed > 0 {
                lines.push(format!(
                    "{name}: {} tracers added to refine the surface failed and are left out of it",
                    s.refine_failed
                ));
            }
            lines
        }))
        .collect()
}

/// A line per species and one for the field: the recirculation time, its Kac check, the speed.
pub fn mixing_notes(m: &crate::mixing::FlowMixing) -> Vec<String> {
    let mut out: Vec<String> = m
        .species
        .iter()
        .map(|s| {
            format!(
                "{}: mean recirculation time {:.6} (flux-weighted mean period {}), mean downslope speed {:.8}, Kac difference {:.1e}, {} ({} loops, unresolved flux {:.1e})",
                s.species.name(),
                s.mean_recirculation_time,
                s.flux_weighted_mean_period
                    .map_or("none: no loop computed".into(), |t| format!("{t:.6}")),
                s.mean_downslope_speed,
                s.kac_difference,
                if s.converged { "converged" } else { "NOT converged" },
                s.lagrangian.loops,
                s.lagrangian.unresolved_flux
            )
        })
        .collect();
    out.push(format!(
        "field: intensity of segregation {:.6}, small grains cover {:.4} of the surface and {:.4} of the base; longitudinal segregation rate u_l - u_s = {:.3e}",
        m.field.intensity_of_segregation,
        m.field.surface_small_fraction,
        m.field.base_small_fraction,
        m.longitudinal_segregation_rate
    ));
    out
}

pub struct Notes;

impl Exporter for Notes {
    fn export(&self, block: &Block, _: &Context) -> Result<Exported, ExportError> {
        let mut notes = Vec::new();
        match block {
            Block::Loops(data) => {
                for sp in Species::ALL {
                    let rs: Vec<_> = data.results.iter().filter(|r| r.species == sp).collect();
                    if rs.is_empty() {
                        continue;
                    }
                    let ok = rs.iter().filter(|r| r.period.is_some()).count();
                    let evals =
                        rs.iter().map(|r| r.rhs_evals).sum::<u64>() as f64 / rs.len() as f64;
                    let closure = rs
                        .iter()
                        .filter_map(|r| r.closure_error)
                        .fold(0.0, f64::max);
                    notes.push(format!(
                        "{}: {} loops, {ok} closed, mean {evals:.0} RHS evaluations, largest closure error {closure:.1e}",
                        sp.name(),
                        rs.len()
                    ));
                }
            }
            Block::Study(data) => {
                if let Some(t) = &data.bars {
                    notes.extend(study_summary(t));
                }
                let all: Vec<String> = data
                    .rows
                    .iter()
                    .filter(|r| {
                        r.method == crate::integrate::Method::Dop853Regions
                            && (r.tolerance - 1e-12).abs() < 1e-20
                    })
                    .map(|r| {
                        format!(
                            "{} {}",
                            r.species.name(),
                            r.max_rel_error
                                .map_or("none".into(), |e| format!("{e:.2e}"))
                        )
                    })
                    .collect();
                if !all.is_empty() {
                    notes.push(format!(
                        "dop853-regions at rtol 1e-12, max relative error over all starts: {}",
                        all.join(", ")
                    ));
                }
                if !data.approach.is_empty() {
                    let shares: Vec<String> = crate::study::approach_shares(&data.approach)
                        .iter()
                        .map(|(m, silent, flagged, n)| {
                            format!(
                                "{} {:.1} % silently wrong, {:.1} % flagged (of {n})",
                                m.name(),
                                100.0 * silent,
                                100.0 * flagged
                            )
                        })
                        .collect();
                    notes.push(format!("approach study: {}", shares.join("; ")));
                }
                if !data.error_bars.is_empty() {
                    let shares: Vec<String> = crate::study::bar_shares(&data.error_bars)
                        .iter()
                        .map(|(m, ok, outside, ratio)| {
                            format!(
                                "{} {outside} of {ok} ok outside their bar, median bar/error {}",
                                m.name(),
                                ratio.map_or("-".into(), |r| format!("{r:.1}"))
                            )
                        })
                        .collect();
                    notes.push(format!(
                        "error bars at rtol {:e}, approach starts and sweep: {}",
                        crate::study::BAR_RTOL,
                        shares.join("; ")
                    ));
                }
            }
            Block::Paths(data, rec) => {
                notes.extend(paths_summary(data, rec));
                notes.extend(line_notes(data));
            }
            Block::Mixing(d) => notes.extend(mixing_notes(&d.flow)),
            Block::Field(_) => {}
        }
        Ok(Exported {
            artefacts: Vec::new(),
            notes,
        })
    }
}
