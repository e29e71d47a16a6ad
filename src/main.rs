//! `stripes`: parse, convert to library types, run, export.

mod cli;

use anyhow::{Context, Result, bail};
use clap::Parser;
use cli::starts::{MAX_PERIOD_STARTS, read_starts};
use cli::{Cli, Command, Format, RunArgs, flag};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Duration;
use stripes::export::folder::{OutputRoot, Synced};
use stripes::loops::{Measure, Starts, Sweep, SweepError, sweep_checked};
use stripes::observe::Observer;
use stripes::scenario::{IntegrationSpec, LoopsSpec, Scene};
use stripes::tracer::Species;
use stripes::wave::Wave;

/// Writes a line for a person to standard error. A closed or full stderr is no reason to stop
/// (nor to panic, as `eprintln!` would): the line is dropped.
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// Writes `text` and a newline to standard output, as a Unix tool does: a reader that has gone
/// (a closed pipe, `| head`) ends the command quietly; any other failure (a full device) is an
/// error that says so, never a panic as `println!` would.
fn print_out(text: &str) -> Result<()> {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    match o
        .write_all(text.as_bytes())
        .and_then(|()| o.write_all(b"\n"))
        .and_then(|()| o.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(e).context("writing to standard output"),
    }
}

/// Progress on stderr, shown only for stages that last over a second.
struct ProgressBars {
    bar: std::sync::Mutex<Option<ProgressBar>>,
}

impl Observer for ProgressBars {
    fn begin(&self, stage: &str, total: u64) {
        let bar = ProgressBar::new(total);
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed}<{eta}")
                .expect("static template")
                .progress_chars("=> "),
        );
        bar.set_message(stage.to_string());
        *self.bar.lock().expect("progress lock") = Some(bar);
    }
    fn advance(&self, n: u64) {
        if let Some(bar) = self.bar.lock().expect("progress lock").as_ref() {
            bar.inc(n);
            if bar.is_hidden() && bar.elapsed() > Duration::from_secs(1) {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
        }
    }
    fn end(&self) {
        if let Some(bar) = self.bar.lock().expect("progress lock").take() {
            bar.finish_and_clear();
        }
    }
}

fn scene_files(scenes: Vec<PathBuf>) -> Result<Vec<PathBuf>> {
    if !scenes.is_empty() {
        return Ok(scenes);
    }
    let dir = Path::new("scenarios");
    let here = std::env::current_dir()
        .map(|d| d.display().to_string())
        .unwrap_or_else(|_| "the current folder".into());
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| {
            format!(
                "no scene files given, so listing the default scenes in {}/{}: run from the \
                 stripes checkout, or name scene files (stripes run SCENE.json ... --out DIR)",
                here,
                dir.display()
            )
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    if files.is_empty() {
        bail!(
            "no scenes (*.json) in {here}/{}: name scene files (stripes run SCENE.json ...)",
            dir.display()
        );
    }
    Ok(files)
}

fn run(scenes: Vec<PathBuf>, out: &Path) -> Result<()> {
    // Every scene is read and checked in full (values, waves, start domains, memory) before
    // anything runs, so a bad file stops the run before any output changes.
    let memory = proc_bytes("/proc/meminfo", "MemTotal:").unwrap_or(24 << 30);
    let disk = disk_free(out);
    let loaded = scene_files(scenes)?
        .iter()
        .map(|p| {
            let s = Scene::load(p)?;
            stripes::run::preflight(&s, memory, disk)
                .with_context(|| format!("checking scene {}", p.display()))?;
            Ok((p.clone(), s))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut names = std::collections::HashSet::new();
    for (p, s) in &loaded {
        if !names.insert(s.name.clone()) {
            bail!(
                "scene {}: name {:?} is used by another scene",
                p.display(),
                s.name
            );
        }
    }
    let (root, cleared) = OutputRoot::open(out)?;
    for line in cleared {
        note!("{line}");
    }
    for (path, s) in &loaded {
        root.check_target(&s.name)
            .with_context(|| format!("checking scene {}", path.display()))?;
    }
    // SIGINT or SIGTERM: nothing new is left behind, the old outputs stay as they were.
    let dir = root.dir().to_path_buf();
    ctrlc::set_handler(move || {
        stripes::export::folder::remove_own_staging(&dir);
        note!("interrupted: outputs left as they were");
        std::process::exit(130);
    })
    .context("installing the interrupt handler")?;
    let bars = ProgressBars {
        bar: std::sync::Mutex::new(None),
    };
    for (path, scene) in &loaded {
        let estimate = scene.cost();
        announce(&scene.name, &estimate);
        let start = std::time::Instant::now();
        // The scene's files, the streamed recording too, go to a staging folder that replaces
        // the old one whole once everything is written; on any error it is removed.
        let staging = root
            .stage(&scene.name)
            .with_context(|| format!("writing scene {}", scene.name))?;
        // The disk as it is now, after the scenes before this one.
        let output = stripes::run::run_scene(
            scene,
            memory,
            disk_free(staging.dir()),
            &bars,
            staging.dir(),
        )
        .with_context(|| format!("running scene {}", path.display()))?;
        let written = staging
            .write(&output.artefacts, &mut Synced)
            .and_then(|w| staging.commit().map(|()| w))
            .with_context(|| format!("writing scene {}", scene.name))?;
        note!(
            "{:<28} {:>7.2} s  {} files in {}  (estimated {})",
            scene.name,
            start.elapsed().as_secs_f64(),
            // the recording, streamed, besides the files written after
            written.len() + usize::from(scene.paths.is_some()),
            root.dir().join(&scene.name).display(),
            estimated(&estimate)
        );
        for line in &output.summary {
            note!("    {line}");
        }
        if scene.paths.is_some()
            && let Some(peak) = proc_bytes("/proc/self/status", "VmHWM:")
        {
            note!(
                "    peak memory so far {}",
                stripes::paths::human_bytes(peak)
            );
        }
    }
    Ok(())
}

fn main() -> std::process::ExitCode {
    match real_main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            note!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command.unwrap_or(Command::Run(cli.run)) {
        Command::Run(RunArgs { scenes, out }) => run(scenes, &out),
        Command::Wave { flow } => {
            let flow = flow.spec().resolve().map_err(flag)?;
            let wave = Wave::solve(flow.lambda, flow.width, flow.small_fraction)?;
            print_out(&serde_json::to_string_pretty(&wave_json(&wave)?)?)?;
            Ok(())
        }
        Command::Period {
            species,
            y0,
            starts,
            y0_file,
            format,
            flow,
            method,
            rtol,
            atol,
            step,
            t_max,
        } => {
            // The specs of a scene's `flow` and `loops` blocks, checked by their rules; a
            // period run prints and draws nothing, so it takes more evenly spaced starts.
            let flow = flow.spec().resolve().map_err(flag)?;
            let starts = match (starts, y0_file) {
                (Some(n), _) => {
                    if !(1..=MAX_PERIOD_STARTS).contains(&n) {
                        bail!("--starts = {n}: must be 1 to {MAX_PERIOD_STARTS}");
                    }
                    Starts::Even(n)
                }
                (None, Some(path)) => Starts::Given(read_starts(&path)?),
                (None, None) => Starts::Given(y0),
            };
            let spec = LoopsSpec {
                species: vec![species],
                starts: None,
                y0: match &starts {
                    Starts::Given(y) => Some(y.clone()),
                    Starts::Even(_) => None,
                },
                integration: IntegrationSpec {
                    method: Some(method),
                    rtol: Some(rtol),
                    atol: Some(atol),
                    step: Some(step),
                },
                t_max: Some(t_max),
                period_axis_max: None,
                drift: false,
            };
            spec.validate().map_err(flag)?;
            let loops = Sweep {
                starts,
                ..spec.sweep()
            };
            let (_, jobs) = loops.prepare(&flow).map_err(|e| match e {
                SweepError::Start { start, .. } => anyhow::anyhow!("--{start}"),
                e => e.into(),
            })?;
            announce("period", &loops.cost_with(&jobs));
            let (tracer, y0) = &jobs[0];
            let results = sweep_checked(
                tracer,
                y0,
                &loops.solver,
                Measure::Period,
                &stripes::observe::Silent,
            );
            let text = match format {
                Format::Json => serde_json::to_string_pretty(&results)?,
                Format::Csv => stripes::export::csv::loops(&results),
            };
            print_out(text.trim_end())?;
            Ok(())
        }
        Command::Mixing {
            flow,
            species,
            method,
            rtol,
            tolerance,
            format,
        } => {
            // The same spec and checks as a scene's `mixing` block.
            let spec = stripes::scenario::MixingSpec {
                species: if species.is_empty() {
                    Species::all()
                } else {
                    species
                },
                integration: IntegrationSpec {
                    method: Some(method),
                    rtol,
                    ..Default::default()
                },
                tolerance,
                residence_starts: stripes::scenario::mixing::DEFAULT_RESIDENCE_STARTS,
                rtd_samples: stripes::mixing::Params::default().rtd_samples,
                rtd_bins: stripes::mixing::Params::default().rtd_bins,
                lambdas: None,
                mixes: None,
            };
            let flow = flow.spec().resolve().map_err(flag)?;
            spec.validate().map_err(flag)?;
            announce("mixing", &spec.plan().cost());
            let m = stripes::mixing::analyse(&flow, Some(flow.lambda), &spec.plan().params, false)?;
            let text = match format {
                Format::Json => serde_json::to_string_pretty(&m)?,
                Format::Csv => {
                    let rows = stripes::export::csv::mixing_rows("flow", &m);
                    let mut t = stripes::export::csv::mixing_header().join(",");
                    for r in rows {
                        t.push('\n');
                        t.push_str(&r.join(","));
                    }
                    t
                }
            };
            print_out(text.trim_end())?;
            Ok(())
        }
    }
}

/// A size in kB from a Linux `/proc` file (`VmHWM:` of `/proc/self/status`, the peak resident
/// memory; `MemTotal:` of `/proc/meminfo`), in bytes.
fn proc_bytes(file: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Free bytes on the disk that holds `dir` (or its nearest existing parent), when known.
fn disk_free(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let abs = std::path::absolute(dir).ok()?;
    let existing = abs.ancestors().find(|p| p.exists())?;
    let c = std::ffi::CString::new(existing.as_os_str().as_bytes()).ok()?;
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a valid NUL-terminated path and `st` a writable statvfs for the call.
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return None;
    }
    Some((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
}

/// The wave under the same names as in every JSON file (`xi_a` ...), with its mass recomputed.
fn wave_json(w: &Wave) -> Result<serde_json::Value> {
    let mut v = serde_json::to_value(w)?;
    v["mass"] = w.mass().into();
    Ok(v)
}

/// Runs estimated to take longer than this, seconds, are announced before they start.
const ANNOUNCE_SECONDS: f64 = 5.0;

/// Prints the work `what` will do before it starts, when it will take more than a few seconds.
fn announce(what: &str, cost: &stripes::cost::Cost) {
    let threads = rayon::current_num_threads();
    let wall = cost.seconds(threads);
    if wall < ANNOUNCE_SECONDS {
        return;
    }
    let mut parts = Vec::new();
    if cost.loops > 0 {
        parts.push(format!("{} loops", cost.loops));
    }
    if cost.samples > 0 && cost.bytes > 0 {
        parts.push(format!(
            "{:.3e} samples, a recording of at least {}",
            cost.samples as f64,
            stripes::paths::human_bytes(cost.bytes)
        ));
    } else if cost.samples > 0 {
        parts.push(format!("{:.3e} samples", cost.samples as f64));
    }
    if cost.tracer_time > 0.0 {
        parts.push(format!("{:.3e} units of tracer time", cost.tracer_time));
    }
    let counts = if parts.is_empty() {
        String::new()
    } else {
        format!(": {}", parts.join(", "))
    };
    note!(
        "{what}: estimated {} on {threads} threads{counts}",
        estimated(cost)
    );
}

/// An estimate's time on rayon's threads, "up to" where a pilot loop ran out its step cap
/// and was counted at the work's own `max_steps`, "roughly" where one was counted at the work
/// it did (which wins: the sum is then no bound).
fn estimated(cost: &stripes::cost::Cost) -> String {
    let up_to = if cost.rough {
        "roughly "
    } else if cost.at_most {
        "up to "
    } else {
        ""
    };
    format!(
        "{up_to}{}",
        seconds(cost.seconds(rayon::current_num_threads()))
    )
}

/// A duration for a person: `0.4 s`, `12 s`, `3.2 min`, `1.5 h`.
fn seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{s:.1} s")
    } else if s < 100.0 {
        format!("{s:.0} s")
    } else if s < 6000.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}
