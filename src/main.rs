//! `stripes`: parse, convert to library types, run, export.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Duration;
use stripes::export::folder::{OutputRoot, Synced};
use stripes::integrate::{Settings, settings};
use stripes::loops::{LoopMethod, Measure, Starts, Sweep, SweepError, sweep_checked};
use stripes::observe::Observer;
use stripes::scenario::{FlowSpec, IntegrationSpec, LoopsSpec, Scene, SceneError};
use stripes::tracer::Species;
use stripes::wave::Wave;

#[derive(Parser)]
#[command(
    name = "stripes",
    version,
    about = "Particle paths and loop periods through the exact breaking size-segregation wave of a granular avalanche with secondary vortices",
    override_usage = "stripes [run] [SCENE.json ...] [--out DIR]\n       stripes <wave|period|mixing> [OPTIONS]",
    // `stripes s.json --out o` is `stripes run s.json --out o`: the run's arguments stand
    // at the top level too, unless a subcommand is named.
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = THREADS_HELP
)]
struct Cli {
    #[command(flatten)]
    run: RunArgs,
    #[command(subcommand)]
    command: Option<Command>,
}

/// What `run` (and a bare `stripes`) takes.
#[derive(clap::Args)]
struct RunArgs {
    /// Scene files (JSON, see the README's Scenes); none means every *.json in scenarios/ of
    /// the current folder.
    #[arg(value_name = "SCENE.json")]
    scenes: Vec<PathBuf>,
    /// Output folder: each scene is written to DIR/<name>/.
    #[arg(long, value_name = "DIR", default_value = "output")]
    out: PathBuf,
}

/// Shown under every command's help: the thread count is the one setting outside the flags.
const THREADS_HELP: &str = "Threads: loops, studies and paths run on rayon's pool, one thread per core by default; \
set RAYON_NUM_THREADS=N to use N. Results are identical for every thread count.";

#[derive(Subcommand)]
enum Command {
    /// Run scenes (default: every *.json in scenarios/), writing OUT/<name>/. `run` may be left
    /// out: `stripes s.json --out o` is the same.
    #[command(after_help = THREADS_HELP)]
    Run(RunArgs),
    /// Print the exact steady wave (§6.4) as one JSON object.
    Wave {
        #[command(flatten)]
        flow: FlowArgs,
    },
    /// Measure projected loop periods (figure 15), one result per start: a JSON array of
    /// objects, or CSV rows with `--format csv`.
    #[command(
        group(clap::ArgGroup::new("starts_from").required(true).args(["y0", "starts", "y0_file"])),
        after_help = THREADS_HELP
    )]
    Period {
        /// Which grains: `bulk` (the flow itself), `small` or `large`.
        #[arg(long, value_name = "bulk|small|large")]
        species: Species,
        /// Starts on the midline z̃ = 1/2, as ỹ (in units of the depth H), comma-separated; each
        /// inside the species' domain: bulk (0, W), small (0, ỹ_C), large (ỹ_A, W).
        #[arg(
            long,
            value_name = "Y[,Y...]",
            value_delimiter = ',',
            allow_hyphen_values = true
        )]
        y0: Vec<f64>,
        #[arg(long, value_name = "N", help = starts_help())]
        starts: Option<usize>,
        #[arg(long, value_name = "PATH|-", help = y0_file_help())]
        y0_file: Option<PathBuf>,
        /// Output format: `json` (an array, one object per start) or `csv` (the columns of
        /// loops.csv, one row per start).
        #[arg(long, value_enum, default_value = "json")]
        format: Format,
        #[command(flatten)]
        flow: FlowArgs,
        #[arg(long, value_name = "M", default_value = "dop853-regions", hide_default_value = true,
              help = method_help())]
        method: LoopMethod,
        #[arg(long, value_name = "R", default_value_t = Settings::default().rtol, hide_default_value = true,
              allow_hyphen_values = true, help = rtol_help(Some(Settings::default().rtol)))]
        rtol: f64,
        #[arg(long, value_name = "A", default_value_t = Settings::default().atol, hide_default_value = true,
              allow_hyphen_values = true, help = atol_help())]
        atol: f64,
        #[arg(long, value_name = "H", default_value_t = Settings::default().step, hide_default_value = true,
              allow_hyphen_values = true, help = step_help())]
        step: f64,
        #[arg(long, value_name = "T", default_value_t = Settings::default().t_max, hide_default_value = true,
              allow_hyphen_values = true, help = t_max_help())]
        t_max: f64,
    },
    /// Measure how the vortex mixes (recirculation, residence by region, downslope separation,
    /// segregation of the field), each from the field and from the loops, and print one JSON
    /// object (or CSV rows, one per species).
    #[command(after_help = THREADS_HELP)]
    Mixing {
        #[command(flatten)]
        flow: FlowArgs,
        /// Species to follow, comma-separated: any of `bulk`, `small`, `large` [default: all
        /// three].
        #[arg(long, value_name = "S[,S...]", value_delimiter = ',')]
        species: Vec<Species>,
        /// How each loop is measured: `exact` (closed form, with residence by region) or an
        /// integrator (rk4, dopri5, dop853, dopri5-regions, dop853-regions).
        #[arg(long, value_name = "M", default_value = "exact")]
        method: LoopMethod,
        #[arg(long, value_name = "R", allow_hyphen_values = true, help = rtol_help(None))]
        rtol: Option<f64>,
        #[arg(long, value_name = "E", default_value_t = stripes::mixing::Params::default().tolerance,
              hide_default_value = true, allow_hyphen_values = true, help = tolerance_help())]
        tolerance: f64,
        /// Output format: `json` (one object) or `csv` (one row per species).
        #[arg(long, value_enum, default_value = "json")]
        format: Format,
    },
}

/// `number` as a person writes it, the shorter of the plain and the exponent forms: `1e-10`,
/// `1e9`, `500`, `1.85`.
fn human(number: f64) -> String {
    let (plain, exp) = (format!("{number}"), format!("{number:e}"));
    if exp.len() < plain.len() { exp } else { plain }
}

fn starts_help() -> String {
    format!(
        "N evenly spaced starts across the species' domain, as scenes take them: the centres of N \
         equal parts of the domain (so none sits on its ends); a start that would sit on the vortex \
         centre, where the grain is at rest (bulk, and small grains of the core), is moved a quarter \
         of the spacing right. 1 to {MAX_PERIOD_STARTS}"
    )
}

fn y0_file_help() -> String {
    format!(
        "Starts from a file (or `-` for standard input): one number a line (blank lines, `#` \
         comments and a trailing `# note` skipped), or a JSON array; at most {MAX_PERIOD_STARTS} \
         starts, lines at most {MAX_START_LINE} characters"
    )
}

fn method_help() -> String {
    format!(
        "Integrator: rk4 (fixed step), dopri5, dop853 (step blindly across the jumps), dopri5-regions, \
         dop853-regions (stop at every boundary of the field); or exact (the closed-form paths of \
         appendices A-B, no integration) [default: {}]",
        LoopMethod::default_name()
    )
}

fn rtol_help(default: Option<f64>) -> String {
    let d = match default {
        Some(r) => human(r),
        None => format!(
            "{} with an integrator; unused by exact",
            human(Settings::default().rtol)
        ),
    };
    format!(
        "Relative tolerance of the adaptive methods (dimensionless): {} [default: {d}]",
        settings::RTOL_ALLOWED
    )
}

fn atol_help() -> String {
    format!(
        "Absolute tolerance of the adaptive methods, in units of the depth H: {} [default: {}]",
        settings::ATOL_ALLOWED,
        human(Settings::default().atol)
    )
}

fn step_help() -> String {
    format!(
        "Fixed step of rk4, in rotation units 1/Ω: {} [default: {}]",
        settings::STEP_ALLOWED,
        human(Settings::default().step)
    )
}

fn t_max_help() -> String {
    format!(
        "Give up on a loop not closed by this time (no-return), in rotation units 1/Ω; holds for \
         exact too: {} [default: {}]",
        settings::T_MAX_ALLOWED,
        human(Settings::default().t_max)
    )
}

fn tolerance_help() -> String {
    let (lo, hi) = stripes::mixing::TOLERANCE_RANGE;
    format!(
        "Relative error bar asked of the integrals over the starts (dimensionless): in [{}, {}] [default: {}]",
        human(lo),
        human(hi),
        human(stripes::mixing::Params::default().tolerance)
    )
}

fn lambda_help() -> String {
    let (lo, hi) = stripes::scenario::LAMBDA_RANGE;
    format!(
        "Λ = q/(HΩ) (4.15), segregation against rotation (dimensionless): in [{}, {}] [required]",
        human(lo),
        human(hi)
    )
}

fn width_help() -> String {
    let (lo, hi) = stripes::scenario::WIDTH_RANGE;
    format!(
        "Cell width W̃ (5.1), in units of the depth H: in [{}, {}] [default: {} (the paper's)]",
        human(lo),
        human(hi),
        human(DEFAULT_WIDTH)
    )
}

fn mix_help() -> String {
    format!(
        "LARGE:SMALL by volume, e.g. 30:70 (30 % large, small fraction 0.7): both parts finite \
         and > 0, within {} of each other [required]",
        human(stripes::scenario::MAX_MIX_RATIO)
    )
}

/// The paper's cell width (figure 12).
const DEFAULT_WIDTH: f64 = 1.85;

#[derive(Clone, Copy, clap::ValueEnum)]
enum Format {
    Json,
    Csv,
}

/// The most starts `stripes period` takes, by count or from a file: a million loops take about
/// 25 s on two cores and print about 400 MB of JSON.
const MAX_PERIOD_STARTS: usize = 1_000_000;

/// The longest line of a starts file: a number in full is under 30 characters.
const MAX_START_LINE: usize = 200;

/// Starts read from a file or standard input as a stream: a JSON array, or one number a line
/// (blank lines and `#` comments skipped). Nothing is read past [`MAX_PERIOD_STARTS`] starts or
/// past a line longer than [`MAX_START_LINE`] (`/dev/zero` is refused at its first line), and
/// errors name the source and the line.
fn read_starts(path: &Path) -> Result<Vec<f64>> {
    use std::io::{BufRead, Read};
    let (name, source): (String, Box<dyn Read>) = if path == Path::new("-") {
        ("standard input".to_string(), Box::new(std::io::stdin()))
    } else {
        let f = std::fs::File::open(path)
            .with_context(|| format!("reading starts from {}", path.display()))?;
        (path.display().to_string(), Box::new(f))
    };
    let mut reader = std::io::BufReader::new(source);
    let read_err = |e: std::io::Error| anyhow::anyhow!("--y0-file {name}: {e}");
    // Skip leading white space to see which form the file takes.
    let first = loop {
        let buf = reader.fill_buf().map_err(read_err)?;
        match buf.iter().position(|b| !b.is_ascii_whitespace()) {
            Some(i) => {
                let b = buf[i];
                reader.consume(i);
                break Some(b);
            }
            None if buf.is_empty() => break None,
            None => {
                let n = buf.len();
                reader.consume(n);
            }
        }
    };
    let too_many = || {
        anyhow::anyhow!(
            "--y0-file {name}: more than {MAX_PERIOD_STARTS} starts (the most a period run takes)"
        )
    };
    if first == Some(b'[') {
        // Each start takes at least two bytes ("0,"), so a longer array holds too many.
        let cap = 40 * MAX_PERIOD_STARTS as u64;
        let mut bytes = Vec::new();
        reader
            .take(cap + 1)
            .read_to_end(&mut bytes)
            .map_err(read_err)?;
        if bytes.len() as u64 > cap {
            return Err(too_many());
        }
        let v: Vec<f64> = serde_json::from_slice(&bytes)
            .with_context(|| format!("--y0-file {name}: not a JSON array of numbers"))?;
        if v.len() > MAX_PERIOD_STARTS {
            return Err(too_many());
        }
        return Ok(v);
    }
    let mut out = Vec::new();
    let mut buf = Vec::new();
    for line_no in 1.. {
        buf.clear();
        let n = (&mut reader)
            .take(MAX_START_LINE as u64 + 1)
            .read_until(b'\n', &mut buf)
            .map_err(read_err)?;
        if n == 0 {
            break;
        }
        if buf.len() > MAX_START_LINE && buf.last() != Some(&b'\n') {
            bail!(
                "--y0-file {name}, line {line_no}: longer than {MAX_START_LINE} characters, not a start"
            );
        }
        let text = std::str::from_utf8(&buf)
            .map_err(|_| anyhow::anyhow!("--y0-file {name}, line {line_no}: not text (UTF-8)"))?;
        // A `#` starts a comment, on a line of its own or after the start (`0.3 # note`).
        let t = text.split('#').next().unwrap_or_default().trim();
        if t.is_empty() {
            continue;
        }
        let shown: String = t.chars().take(40).collect();
        let v: f64 = t.parse().map_err(|_| {
            anyhow::anyhow!("--y0-file {name}, line {line_no}: {shown:?} is not a number")
        })?;
        out.push(v);
        if out.len() > MAX_PERIOD_STARTS {
            return Err(too_many());
        }
    }
    if out.is_empty() {
        bail!("--y0-file {name}: no starts");
    }
    Ok(out)
}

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

/// The flow: `Λ`, the cell width and the mix.
#[derive(clap::Args)]
struct FlowArgs {
    #[arg(long, value_name = "L", allow_hyphen_values = true, help = lambda_help())]
    lambda: f64,
    #[arg(long, value_name = "W", default_value_t = DEFAULT_WIDTH, hide_default_value = true,
          allow_hyphen_values = true, help = width_help())]
    width: f64,
    #[arg(long, value_name = "LARGE:SMALL", allow_hyphen_values = true, help = mix_help())]
    mix: String,
}

impl FlowArgs {
    /// The flow as a scene gives it.
    fn spec(self) -> FlowSpec {
        FlowSpec {
            lambda: self.lambda,
            width: self.width,
            mix: self.mix,
        }
    }
}

/// A scene value's error under the flag that set it: `loops.t_max` is `--t-max`.
fn flag(e: SceneError) -> anyhow::Error {
    let name = e
        .path
        .rsplit('.')
        .next()
        .unwrap_or(&e.path)
        .replace('_', "-");
    anyhow::Error::new(SceneError {
        path: format!("--{name}"),
        ..e
    })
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
            seconds(estimate.seconds(rayon::current_num_threads()))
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
            announce("period", &loops.cost());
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
    if cost.samples > 0 {
        parts.push(format!(
            "{:.3e} samples, a recording of at least {}",
            cost.samples as f64,
            stripes::paths::human_bytes(cost.bytes)
        ));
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
        seconds(wall)
    );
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
