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
    Ok(out)
}
