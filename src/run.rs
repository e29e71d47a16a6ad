//! Runs one scene: each block present is computed into library data, and every exporter makes
//! its files of it.

use crate::export::mcap::Recorder;
use crate::export::{Artefact, Block, Context, EXPORTERS, ExportError, Format, Streamed};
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

/// A `paths` block's release, held to its budget of tracer time at its own flow by a pilot of
/// its tracers ([`crate::scenario::PathsSpec::check_work`]), with the refinement's cap within
/// what the budget leaves.
fn budgeted(
    spec: &crate::scenario::PathsSpec,
    flow: &crate::flow::Flow,
) -> Result<crate::paths::Release, RunError> {
    let mut release = spec.release();
    let pilot = release.pilot(flow)?;
    release.refine_cap = spec.check_work(&release, &pilot)?;
    Ok(release)
}

/// Checks everything about `scene` that can fail before any work: every value, the existence of
/// each wave it asks for, every start against its domain, and the memory, (when known) the
/// disk and the budget of tracer time at its flow that a `paths` block needs.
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
        let release = budgeted(spec, &flow)?;
        release
            .check_memory(memory_available)
            .map_err(crate::paths::ReleaseError::from)?;
        if let Some(free) = disk_available {
            // The table's bound is set aside first; the recording must fit in what is left.
            let table = table_needed(spec);
            let left = match table {
                Some(t) if t <= free => free - t,
                _ => {
                    return Err(
                        crate::paths::ReleaseError::from(crate::paths::RoomError::Table {
                            dt: release.dt,
                            rows: release.total_samples(),
                            need: table,
                            available: free,
                        })
                        .into(),
                    );
                }
            };
            if spec.formats.contains(&Format::Mcap)
                && let Err(e) = release.check_disk(left)
            {
                return Err(crate::paths::ReleaseError::from(e).into());
            }
        }
        crate::tracer::wave_for(&release.species, &flow)?;
    }
    Ok(())
}

/// The bytes `tracers.parquet` and the VTK series take at most, before the surface (0 when not
/// asked for), `None` on overflow.
fn table_needed(spec: &crate::scenario::PathsSpec) -> Option<u64> {
    let release = spec.release();
    let (species, tracers, samples) = (
        release.species.len() as u64,
        release.tracers as u64,
        release.samples() as u64,
    );
    let mut need = 0u64;
    if spec.formats.contains(&Format::Parquet) {
        need = need.checked_add(crate::export::table::bytes_needed(
            species, tracers, samples,
        )?)?;
    }
    if spec.formats.contains(&Format::Vtk) {
        need = need.checked_add(crate::export::vtk::bytes_needed(
            species,
            tracers,
            samples,
            spec.vtk_every as u64,
        )?)?;
    }
    Some(need)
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
    // The release's budget holds at its own flow, checked before any block runs.
    let release = match &scene.paths {
        Some(spec) => Some(budgeted(spec, &flow)?),
        None => None,
    };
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
    if let (Some(spec), Some(release)) = (&scene.paths, release) {
        let (data, rec) = record_paths(
            scene,
            &flow,
            (spec, release),
            (memory_available, disk_available),
            observer,
            stream_dir,
        )?;
        emit(Block::Paths(data, rec))?;
    }
    Ok(out)
}

/// Runs a `paths` block and streams each file of `paths.formats` into `DIR` (the recording to
/// `paths.mcap`, the table to `tracers.parquet`) while it runs, each synced to disk.
fn record_paths(
    scene: &Scene,
    flow: &crate::flow::Flow,
    (spec, release): (&crate::scenario::PathsSpec, crate::paths::Release),
    (memory_available, disk_available): (u64, Option<u64>),
    observer: &dyn Observer,
    dir: &std::path::Path,
) -> Result<(crate::paths::PathsData, Streamed), RunError> {
    use crate::export::folder::SyncedStream;
    let start = std::time::Instant::now();
    let io = |path: &std::path::Path| {
        let path = path.to_path_buf();
        move |error: std::io::Error| RunError::Io { path, error }
    };
    let record = |path: &std::path::Path| {
        let path = path.to_path_buf();
        move |source: crate::paths::SinkError| RunError::Record { path, source }
    };
    let mcap_path = dir.join(Format::Mcap.file());
    let table_path = dir.join(Format::Parquet.file());
    let vtk_path = dir.join(Format::Vtk.file());
    let mut recorder = None;
    let mut table = None;
    let mut series = None;
    if spec.formats.contains(&Format::Vtk) {
        series = Some(
            crate::export::vtk::Series::new(dir, spec.vtk_every)
                .map_err(|e| record(&vtk_path)(e.into()))?,
        );
    }
    // The disk left for the recording's own check once its surface is known: what the table
    // may take is set aside first.
    let free = disk_available.map(|f| f.saturating_sub(table_needed(spec).unwrap_or(u64::MAX)));
    if spec.formats.contains(&Format::Parquet) {
        let out = SyncedStream::create(&table_path).map_err(io(&table_path))?;
        table =
            Some(crate::export::table::Table::new(out).map_err(|e| record(&table_path)(e.into()))?);
    }
    if spec.formats.contains(&Format::Mcap) {
        let out = SyncedStream::create(&mcap_path).map_err(io(&mcap_path))?;
        recorder = Some(
            Recorder::new(out, spec.compression)
                .map_err(ExportError::from)?
                .with_disk_free(free),
        );
    }
    let data = {
        let mut sinks: Vec<&mut (dyn crate::paths::SampleSink + Send)> = Vec::new();
        if let Some(r) = recorder.as_mut() {
            sinks.push(r);
        }
        if let Some(t) = table.as_mut() {
            sinks.push(t);
        }
        if let Some(v) = series.as_mut() {
            sinks.push(v);
        }
        let mut tee = crate::paths::Tee(sinks);
        release
            .run(flow, memory_available, observer, &mut tee)
            .map_err(|e| match e {
                // Which file failed is said by the sink's error; the recording is named when
                // there is one, as before.
                crate::paths::ReleaseError::Sink(s) => {
                    let failed = if s.0.is::<crate::export::table::TableError>() {
                        &table_path
                    } else if s.0.is::<crate::export::vtk::VtkError>() {
                        &vtk_path
                    } else {
                        &mcap_path
                    };
                    record(failed)(s)
                }
                e => e.into(),
            })?
    };
    let mut streamed = Streamed::default();
    if let Some(recorder) = recorder {
        let scene_json = serde_json::to_string_pretty(&scene.as_run())?;
        let (out, rec) = recorder
            .finish(&data, &scene_json, &scene.flow.mix)
            .map_err(|e| record(&mcap_path)(e.into()))?;
        out.close().map_err(io(&mcap_path))?;
        streamed.mcap = Some(rec);
    }
    if let Some(table) = table {
        let (out, written) = table.finish().map_err(|e| record(&table_path)(e.into()))?;
        out.close().map_err(io(&table_path))?;
        streamed.parquet = Some(written);
    }
    if let Some(series) = series {
        streamed.vtk = Some(series.finish().map_err(|e| record(&vtk_path)(e.into()))?);
    }
    streamed.wall_seconds = start.elapsed().as_secs_f64();
    if let Some(m) = streamed.mcap.as_mut() {
        m.wall_seconds = streamed.wall_seconds;
    }
    Ok((data, streamed))
}
