//! Runs one scene: each block present is computed into library data, and every exporter makes
//! its files of it.

use crate::export::{Artefact, Block, Context, EXPORTERS, ExportError};
use crate::observe::Observer;
use crate::scenario::{Scene, SceneError};

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Wave(#[from] crate::wave::WaveError),
    #[error(transparent)]
    Loops(#[from] crate::loops::SweepError),
    #[error(transparent)]
    Paths(#[from] crate::paths::ReleaseError),
    #[error(transparent)]
    Export(#[from] ExportError),
    #[error("serialising: {0}")]
    Json(#[from] serde_json::Error),
}

/// What a scene produced: files to write and a few lines for a person to read.
#[derive(Debug, Clone)]
pub struct SceneOutput {
    pub artefacts: Vec<Artefact>,
    pub summary: Vec<String>,
}

/// Computes every block of `scene`; nothing is written here. `memory_available` bounds what a
/// `paths` block may hold.
pub fn run_scene(
    scene: &Scene,
    memory_available: u64,
    observer: &dyn Observer,
) -> Result<SceneOutput, RunError> {
    scene.validate()?;
    let flow = scene.flow.resolve()?;
    let ctx = Context { scene, flow };
    let mut out = SceneOutput {
        artefacts: vec![Artefact::json_pretty("scene.json", scene)?],
        summary: Vec::new(),
    };
    let mut emit = |block: Block| -> Result<(), ExportError> {
        for exporter in EXPORTERS {
            let e = exporter.export(&block, &ctx)?;
            out.artefacts.extend(e.artefacts);
            out.summary.extend(e.notes);
        }
        Ok(())
    };
    if let Some(spec) = &scene.field {
        observer.begin("field", 1);
        let lambdas = spec.lambdas(flow.lambda);
        let columns = spec.columns(lambdas.len());
        emit(Block::Field(crate::field::compute(
            &lambdas,
            spec.grid(),
            columns,
            &flow,
        )?))?;
        observer.advance(1);
        observer.end();
    }
    if let Some(spec) = &scene.loops {
        emit(Block::Loops(spec.sweep().run(&flow, observer)?))?;
    }
    if let Some(spec) = &scene.study {
        emit(Block::Study(crate::study::run(
            &spec.plan(),
            &flow,
            observer,
        )?))?;
    }
    if let Some(spec) = &scene.paths {
        emit(Block::Paths(spec.release().run(
            &flow,
            memory_available,
            observer,
        )?))?;
    }
    Ok(out)
}
