//! The command line: its commands and flags, their help texts (units, ranges and defaults
//! from the library's own constants), and what a flag's value becomes in a scene.

pub mod starts;

use clap::{Parser, Subcommand};
use starts::{MAX_PERIOD_STARTS, MAX_START_LINE};
use std::path::PathBuf;
use stripes::integrate::{Settings, settings};
use stripes::loops::LoopMethod;
use stripes::scenario::{FlowSpec, SceneError};
use stripes::tracer::Species;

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
pub struct Cli {
    #[command(flatten)]
    pub run: RunArgs,
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// What `run` (and a bare `stripes`) takes.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scene files (JSON, see the README's Scenes); none means every *.json in scenarios/ of
    /// the current folder.
    #[arg(value_name = "SCENE.json")]
    pub scenes: Vec<PathBuf>,
    /// Output folder: each scene is written to DIR/<name>/.
    #[arg(long, value_name = "DIR", default_value = "output")]
    pub out: PathBuf,
}

/// Shown under every command's help: the thread count is the one setting outside the flags.
pub const THREADS_HELP: &str = "Threads: loops, studies and paths run on rayon's pool, one thread per core by default; \
set RAYON_NUM_THREADS=N to use N. Results are identical for every thread count.";

#[derive(Subcommand)]
pub enum Command {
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
pub fn human(number: f64) -> String {
    let (plain, exp) = (format!("{number}"), format!("{number:e}"));
    if exp.len() < plain.len() { exp } else { plain }
}

pub fn starts_help() -> String {
    format!(
        "N evenly spaced starts across the species' domain, as scenes take them: the centres of N \
         equal parts of the domain (so none sits on its ends); a start that would sit on the vortex \
         centre, where the grain is at rest (bulk, and small grains of the core), is moved a quarter \
         of the spacing right. 1 to {MAX_PERIOD_STARTS}"
    )
}

pub fn y0_file_help() -> String {
    format!(
        "Starts from a file (or `-` for standard input): one number a line (blank lines, `#` \
         comments and a trailing `# note` skipped), or a JSON array; at most {MAX_PERIOD_STARTS} \
         starts, lines at most {MAX_START_LINE} characters"
    )
}

pub fn method_help() -> String {
    format!(
        "Integrator: rk4 (fixed step), dopri5, dop853 (step blindly across the jumps), dopri5-regions, \
         dop853-regions (stop at every boundary of the field); or exact (the closed-form paths of \
         appendices A-B, no integration) [default: {}]",
        LoopMethod::default_name()
    )
}

pub fn rtol_help(default: Option<f64>) -> String {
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

pub fn atol_help() -> String {
    format!(
        "Absolute tolerance of the adaptive methods, in units of the depth H: {} [default: {}]",
        settings::ATOL_ALLOWED,
        human(Settings::default().atol)
    )
}

pub fn step_help() -> String {
    format!(
        "Fixed step of rk4, in rotation units 1/Ω: {} [default: {}]",
        settings::STEP_ALLOWED,
        human(Settings::default().step)
    )
}

pub fn t_max_help() -> String {
    format!(
        "Give up on a loop not closed by this time (no-return), in rotation units 1/Ω; holds for \
         exact too: {} [default: {}]",
        settings::T_MAX_ALLOWED,
        human(Settings::default().t_max)
    )
}

pub fn tolerance_help() -> String {
    let (lo, hi) = stripes::mixing::TOLERANCE_RANGE;
    format!(
        "Relative error bar asked of the integrals over the starts (dimensionless): in [{}, {}] [default: {}]",
        human(lo),
        human(hi),
        human(stripes::mixing::Params::default().tolerance)
    )
}

pub fn lambda_help() -> String {
    let (lo, hi) = stripes::scenario::LAMBDA_RANGE;
    format!(
        "Λ = q/(HΩ) (4.15), segregation against rotation (dimensionless): in [{}, {}] [required]",
        human(lo),
        human(hi)
    )
}

pub fn width_help() -> String {
    let (lo, hi) = stripes::scenario::WIDTH_RANGE;
    format!(
        "Cell width W̃ (5.1), in units of the depth H: in [{}, {}] [default: {} (the paper's)]",
        human(lo),
        human(hi),
        human(DEFAULT_WIDTH)
    )
}

pub fn mix_help() -> String {
    format!(
        "LARGE:SMALL by volume, e.g. 30:70 (30 % large, small fraction 0.7): both parts finite \
         and > 0, within {} of each other [required]",
        human(stripes::scenario::MAX_MIX_RATIO)
    )
}

/// The paper's cell width (figure 12).
pub const DEFAULT_WIDTH: f64 = 1.85;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Format {
    Json,
    Csv,
}

/// The flow: `Λ`, the cell width and the mix.
#[derive(clap::Args)]
pub struct FlowArgs {
    #[arg(long, value_name = "L", allow_hyphen_values = true, help = lambda_help())]
    pub lambda: f64,
    #[arg(long, value_name = "W", default_value_t = DEFAULT_WIDTH, hide_default_value = true,
          allow_hyphen_values = true, help = width_help())]
    pub width: f64,
    #[arg(long, value_name = "LARGE:SMALL", allow_hyphen_values = true, help = mix_help())]
    pub mix: String,
}

impl FlowArgs {
    /// The flow as a scene gives it.
    pub fn spec(self) -> FlowSpec {
        FlowSpec {
            lambda: self.lambda,
            width: self.width,
            mix: self.mix,
        }
    }
}

/// A scene value's error under the flag that set it: `loops.t_max` is `--t-max`.
pub fn flag(e: SceneError) -> anyhow::Error {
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
