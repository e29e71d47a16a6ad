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

/// Checks everything about `scene` that can fail before any work: every value, the existence of
/// each wave it asks for, every start against its domain, and the memory a `paths` block needs.
pub fn preflight(scene: &Scene, memory_available: u64) -> Result<(), RunError> {
    scene.validate()?;
    let flow = scene.flow.resolve()?;
    if let Some(spec) = &scene.field {
        for l in spec.lambdas(flow.lambda).into_iter().flatten() {
            crate::wave::Wave::solve(l, flow.width, flow.small_fraction)?;
        }
    }
    if let Some(spec) = &scene.loops {
        spec.sweep().prepare(&flow)?;
    }
    if scene.study.is_some() {
        crate::wave::Wave::solve(flow.lambda, flow.width, flow.small_fraction)?;
    }
    if let Some(spec) = &scene.paths {
        let release = spec.release();
        release
            .check_memory(memory_available)
            .map_err(crate::paths::ReleaseError::from)?;
        if release
            .species
            .iter()
            .any(|s| *s != crate::tracer::Species::Bulk)
        {
            crate::wave::Wave::solve(flow.lambda, flow.width, flow.small_fraction)?;
        }
    }
    Ok(())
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
