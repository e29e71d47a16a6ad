//! Runs one scene: each block present is computed into library data, and every exporter makes
//! its files of it.

use crate::export::mcap::Recorder;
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
    Mixing(#[from] crate::mixing::MixingError),
    #[error(transparent)]
    Export(#[from] ExportError),
    #[error("serialising")]
    Json(#[from] serde_json::Error),
    #[error("{}", path.display())]
    Record {
        path: std::path::PathBuf,
        #[source]
        source: crate::paths::SinkError,
    },
    #[error("{}", path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        error: std::io::Error,
    },
}

/// What a scene produced: files to write and a few lines for a person to read.
#[derive(Debug, Clone)]
pub struct SceneOutput {
    pub artefacts: Vec<Artefact>,
    pub summary: Vec<String>,
}

/// Checks everything about `scene` that can fail before any work: every value, the existence of
/// each wave it asks for, every start against its domain, and the memory and (when known) the
/// disk a `paths` block needs.
pub fn preflight(
    scene: &Scene,
    memory_available: u64,
    disk_available: Option<u64>,
) -> Result<(), RunError> {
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
    if let Some(spec) = &scene.mixing {
        spec.plan().check(&flow)?;
    }
    if let Some(spec) = &scene.paths {
        let release = spec.release();
        release
            .check_memory(memory_available)
            .map_err(crate::paths::ReleaseError::from)?;
        if let Some(free) = disk_available
            && let Err(e) = release.check_disk(free)
        {
            return Err(crate::paths::ReleaseError::from(e).into());
        }
        crate::tracer::wave_for(&release.species, &flow)?;
    }
    Ok(())
}

/// Computes every block of `scene`. A `paths` block's recording is written into `stream_dir`
/// (the scene's staging folder) while it runs; every other file is returned, to be written
/// after. `memory_available` bounds what a `paths` block may hold, and `disk_available` (when
/// known) the recording it streams.
pub fn run_scene(
    scene: &Scene,
    memory_available: u64,
    disk_available: Option<u64>,
    observer: &dyn Observer,
    stream_dir: &std::path::Path,
) -> Result<SceneOutput, RunError> {
    scene.validate()?;
    let flow = scene.flow.resolve()?;
    let ctx = Context {
        flow,
        mix: &scene.flow.mix,
        drift: scene.loops.as_ref().is_some_and(|l| l.drift),
        figures: scene.paths.as_ref().is_some_and(|p| p.figures),
    };
    let mut out = SceneOutput {
        artefacts: vec![Artefact::json_pretty("scene.json", &scene.as_run())?],
        summary: Vec::new(),
    };
    // Each block's files: every exporter's.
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
    if let Some(spec) = &scene.mixing {
        emit(Block::Mixing(spec.plan().run(&flow, observer)?))?;
    }
    if let Some(spec) = &scene.paths {
        let (data, rec) = record_paths(
            scene,
            &flow,
            spec,
            (memory_available, disk_available),
            observer,
            stream_dir,
        )?;
        emit(Block::Paths(data, rec))?;
    }
    Ok(out)
}

/// Runs a `paths` block and streams its recording to `DIR/paths.mcap`, synced to disk.
fn record_paths(
    scene: &Scene,
    flow: &crate::flow::Flow,
    spec: &crate::scenario::blocks::PathsSpec,
    (memory_available, disk_available): (u64, Option<u64>),
    observer: &dyn Observer,
    dir: &std::path::Path,
) -> Result<(crate::paths::PathsData, crate::export::mcap::Recording), RunError> {
    let start = std::time::Instant::now();
    let path = dir.join("paths.mcap");
    let io = |error: std::io::Error| RunError::Io {
        path: path.clone(),
        error,
    };
    let out = crate::export::folder::SyncedStream::create(&path).map_err(io)?;
    let mut recorder = Recorder::new(out, spec.compression)
        .map_err(ExportError::from)?
        .with_disk_free(disk_available);
    let record = |source: crate::paths::SinkError| RunError::Record {
        path: path.clone(),
        source,
    };
    let data = spec
        .release()
        .run(flow, memory_available, observer, &mut recorder)
        .map_err(|e| match e {
            crate::paths::ReleaseError::Sink(s) => record(s),
            e => e.into(),
        })?;
    let scene_json = serde_json::to_string_pretty(&scene.as_run())?;
    let (out, mut rec) = recorder
        .finish(&data, &scene_json, &scene.flow.mix)
        .map_err(|e| record(e.into()))?;
    out.close().map_err(io)?;
    rec.wall_seconds = start.elapsed().as_secs_f64();
    Ok((data, rec))
}
