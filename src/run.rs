//! Runs one scene: each block present becomes its artefacts (figures and the numbers behind them).

use crate::field;
use crate::observe::Observer;
use crate::plot;
use crate::record::Artefact;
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
    #[error("serialising: {0}")]
    Json(#[from] serde_json::Error),
}

/// Computes every block of `scene`; nothing is written here.
pub fn run_scene(scene: &Scene, observer: &dyn Observer) -> Result<Vec<Artefact>, RunError> {
    scene.validate()?;
    let (lambda, width, fraction) = scene.flow.resolve()?;
    let mut out = vec![Artefact::json_pretty("scene.json", scene)?];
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
        out.push(Artefact::text("loops.svg", plot::loops_svg(&data, &title)?));
        out.push(Artefact::text(
            "loops.csv",
            crate::loops::csv(&data.results),
        ));
        out.push(Artefact::json("loops.json", &data)?);
    }
    Ok(out)
}
