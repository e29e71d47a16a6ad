//! Runs one scene: each block present becomes its artefacts (figures and the numbers behind them).

use crate::field;
use crate::observe::Observer;
use crate::output::Artefact;
use crate::plot;
use crate::scenario::Scene;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] crate::scenario::SceneError),
    #[error(transparent)]
    Wave(#[from] crate::wave::WaveError),
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    #[error(transparent)]
    Loops(#[from] crate::loops::LoopsError),
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    #[error("serialising: {0}")]
    Json(#[from] serde_json::Error),
}

/// What a scene produced: files to write and a few lines for a person to read.
#[derive(Debug, Clone)]
pub struct SceneOutput {
    pub artefacts: Vec<Artefact>,
    pub summary: Vec<String>,
}

fn verdict(ok: bool) -> &'static str {
    if ok { "met" } else { "MISSED" }
}

/// The study's bars as sentences.
pub fn study_summary(b: &crate::study::Bars) -> Vec<String> {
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
        .map(|(s, r)| format!("{} {r:.2}", s.name()))
        .collect();
    let rok = b.eval_ratio_to_bulk_at_1e_12.iter().all(|(_, r)| *r <= 1.5);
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

/// Computes every block of `scene`; nothing is written here. `memory_available` bounds what a
/// `paths` block may hold.
pub fn run_scene(
    scene: &Scene,
    memory_available: u64,
    observer: &dyn Observer,
) -> Result<SceneOutput, RunError> {
    scene.validate()?;
    let (lambda, width, fraction) = scene.flow.resolve()?;
    let mut out = vec![Artefact::json_pretty("scene.json", scene)?];
    let mut summary = Vec::new();
    if let Some(spec) = &scene.field {
        observer.begin("field", 1);
        let data = field::compute(spec, lambda, width, fraction)?;
        out.push(Artefact::text("field.svg", plot::field_svg(&data)?));
        out.push(Artefact::json("field.json", &data)?);
        observer.advance(1);
        observer.end();
    }
    if let Some(spec) = &scene.loops {
        let data = crate::loops::run_block(spec, lambda, width, fraction, observer)?;
        let title = format!(
            "Loop periods, {} mix, {}, W̃ = {}",
            scene.flow.mix,
            field::lambda_label(Some(lambda)),
            width
        );
        out.push(Artefact::text(
            "loops.svg",
            plot::loops_svg(&data, &title, plot::LoopQuantity::Period)?,
        ));
        if spec.drift {
            let title = format!(
                "Mean downslope speed per loop, {} mix, {}",
                scene.flow.mix,
                field::lambda_label(Some(lambda))
            );
            out.push(Artefact::text(
                "drift.svg",
                plot::loops_svg(&data, &title, plot::LoopQuantity::Drift)?,
            ));
        }
        out.push(Artefact::text(
            "loops.csv",
            crate::loops::csv(&data.results),
        ));
        out.push(Artefact::json("loops.json", &data)?);
        for sp in crate::tracer::Species::ALL {
            let rs: Vec<_> = data.results.iter().filter(|r| r.species == sp).collect();
            if rs.is_empty() {
                continue;
            }
            let ok = rs.iter().filter(|r| r.period.is_some()).count();
            let evals = rs.iter().map(|r| r.rhs_evals).sum::<u64>() as f64 / rs.len() as f64;
            let closure = rs
                .iter()
                .filter_map(|r| r.closure_error)
                .fold(0.0, f64::max);
            summary.push(format!(
                "{}: {} loops, {ok} closed, mean {evals:.0} RHS evaluations, largest closure error {closure:.1e}",
                sp.name(),
                rs.len()
            ));
        }
    }
    if let Some(spec) = &scene.study {
        let data = crate::study::run(spec, lambda, width, fraction, observer)?;
        out.push(Artefact::text(
            "work-precision-evals.svg",
            plot::work_precision_svg(&data, false)?,
        ));
        out.push(Artefact::text(
            "work-precision-time.svg",
            plot::work_precision_svg(&data, true)?,
        ));
        out.push(Artefact::text("stability.svg", plot::stability_svg(&data)?));
        out.push(Artefact::text(
            "cost-along-y.svg",
            plot::cost_along_y_svg(&data, 1e-10)?,
        ));
        out.push(Artefact::text(
            "study.csv",
            crate::study::summary_csv(&data),
        ));
        out.push(Artefact::text(
            "study-points.csv",
            crate::study::points_csv(&data),
        ));
        if let Some(bars) = &data.bars {
            out.push(Artefact::json_pretty("bars.json", bars)?);
            summary.extend(study_summary(bars));
        }
    }
    if let Some(spec) = &scene.paths {
        let data =
            crate::paths::run_block(spec, lambda, width, fraction, memory_available, observer)?;
        let scene_json = serde_json::to_string_pretty(scene)?;
        let (bytes, rec) = crate::record::write_mcap(&data, &scene_json, &scene.flow.mix)?;
        let tracers: usize = data.species.iter().map(|s| s.samples.len()).sum();
        let failed: usize = data
            .species
            .iter()
            .map(|s| {
                s.status
                    .iter()
                    .filter(|st| **st != crate::integrate::Status::Ok)
                    .count()
            })
            .sum();
        summary.push(format!(
            "paths.mcap: {}, {} species × {} tracers × {} samples ({tracers} tracers, {failed} failed); \
             integration {:.2} s, recording {:.2} s ({}/s)",
            crate::paths::human_bytes(rec.bytes),
            data.species.len(),
            spec.tracers,
            data.samples,
            data.seconds,
            rec.seconds,
            crate::paths::human_bytes((rec.bytes as f64 / rec.seconds.max(1e-9)) as u64)
        ));
        if spec.figures {
            let what = format!(
                "{} mix, {}, t̃ = 0 to {}",
                scene.flow.mix,
                field::lambda_label(Some(lambda)),
                spec.t_end
            );
            out.push(Artefact::text(
                "paths-3d.svg",
                plot::paths_3d_svg(
                    &data,
                    &format!("Paths released along x̃ = 0, z̃ = 1/2 ({what})"),
                )?,
            ));
            out.push(Artefact::text(
                "paths-axis.svg",
                plot::paths_axis_svg(
                    &data,
                    &format!("Paths viewed down the vortex axis ({what})"),
                )?,
            ));
        }
        out.push(Artefact {
            name: "paths.mcap".into(),
            bytes,
        });
        out.push(Artefact::json_pretty(
            "paths-summary.json",
            &serde_json::json!({
                "recording": rec,
                "integration_seconds": data.seconds,
                "samples_per_tracer": data.samples,
                "dt": data.dt,
                "t_end": data.t_end,
                "species": data.species.iter().map(|s| serde_json::json!({
                    "species": s.species,
                    "tracers": s.samples.len(),
                    "stats": s.stats,
                    "failed": s.status.iter().filter(|st| **st != crate::integrate::Status::Ok).count(),
                })).collect::<Vec<_>>(),
            }),
        )?);
    }
    Ok(SceneOutput {
        artefacts: out,
        summary,
    })
}
