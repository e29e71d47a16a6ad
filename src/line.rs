//! The released line over time (figures 13, 14, 16 and 17): how a line of grains released at
//! `x = 0, z = 1/2` spreads downslope, stretches and winds into the layers of the "filo pastry",
//! per species, and the loop quantities that explain it: each start's winding rate `ν = 1/T`
//! and twist `dν/dỹ0`, and the ballistic limit of the downslope spread.
//!
//! Next to a fan centre where the loop periods go to zero (figure 15: `ỹ_C` for large grains,
//! `ỹ_A` for small grains at 50:50) neighbouring starts wind at ever more different rates, so
//! the line's length there has no finite limit as the resolution goes to zero: it grows as the
//! logarithm of the resolution (measured: +2.3 to 2.8 per halving at `t = 5` within
//! `0.01·W` of `ỹ_C`, nothing outside). The length is therefore reported in two parts: outside
//! the cores, the starts within [`CORE`]`·W` of A and C, where it converges and carries an
//! error bar, and inside them, a lower bound at the stated resolution.
//!
//! Everything is measured at the refined surface's mesh times (`t = 0` and every
//! `stride·dt`, at most 101 times, the end time included): there every row of the surface,
//! released or added by the refinement, is known. The moments count the released tracers
//! once each; the refinement's tracers serve the length and the layers alone.

use crate::integrate::{Settings, Status};
use crate::loops::{Measure, Solver, sweep};
use crate::observe::Silent;
use crate::paths::SpeciesPaths;
use crate::tracer::{Species, Tracer};
use rayon::prelude::*;
use serde::Serialize;

/// Half-width of the cores about the fan centres A and C, as a share of W: the release starts
/// within it are left out of the converged length (see the module's notes).
pub const CORE: f64 = 0.01;

/// The line at one mesh time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LineTime {
    /// Sample index of the time, `t = k·dt`.
    pub k: usize,
    pub t: f64,
    /// Mean and standard deviation over the released tracers (each once) of `x̃` (units
    /// `u*/Ω`), `ỹ` and `z̃`.
    pub x_mean: f64,
    pub x_std: f64,
    pub y_mean: f64,
    pub y_std: f64,
    pub z_mean: f64,
    pub z_std: f64,
    /// Length of the line in the cross-section `(ỹ, z̃)` and in 3-D `(x̃, ỹ, z̃)`, outside the
    /// cores: the polyline through every row in release order, cut where the release point
    /// enters a core (the cut interpolated linearly between the rows about it).
    pub length_2d: f64,
    pub length_3d: f64,
    /// Their uncertainty: twice the change from the polyline through every other row. Where
    /// the line is smooth a chord polyline's error falls as the square of its spacing and the
    /// change is three times the error; but the line has corners where it crosses the wave's
    /// shocks (the small and large velocities (7.2) jump there with `φ^s`), and at a
    /// corner the error falls only as the spacing, so that the change is the error itself
    /// (seen against a dense line: 1.0 times the change at `t = 1` for large grains). Where
    /// the line is not resolved at all, the `unresolved` gaps say so.
    pub length_2d_error: f64,
    pub length_3d_error: f64,
    /// The length inside the cores at this resolution: a lower bound, without a limit.
    pub length_2d_core: f64,
    pub length_3d_core: f64,
    /// Crossings of the probe, the vertical `ỹ = probe_y`: the layers a vertical cut through
    /// the deposit shows there (1 at `t = 0`).
    pub layers: usize,
    /// The widest gap between neighbouring rows in `(ỹ, z̃)`: the line is resolved to this.
    pub resolution: f64,
    /// Neighbouring rows farther apart than the refinement's target at this time: parts of
    /// the line the length and the layers do not see.
    pub unresolved: usize,
}

impl LineTime {
    /// The line's length is converged to its error bar: no gap is left unresolved.
    pub fn converged(&self) -> bool {
        self.unresolved == 0
    }
}

/// One released start's loop: its period and mean downslope speed, its winding rate and twist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StartTurns {
    pub y0: f64,
    pub status: Status,
    pub period: Option<f64>,
    /// Mean downslope speed `U(ỹ0) = Δx/T` (units `u*/Ω` per unit `t̃`).
    pub speed: Option<f64>,
    /// Winding rate `ν = 1/T`, turns per unit `t̃`.
    pub nu: Option<f64>,
    /// `dν/dỹ0` by central differences over the neighbouring starts (one-sided at the ends).
    pub twist: Option<f64>,
}

/// A highlighted tracer's turns by the end time, `t_end·ν`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HighlightTurns {
    /// Index among the released tracers.
    pub index: usize,
    pub y0: f64,
    pub turns: Option<f64>,
}

/// The measures of one species' released line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeciesLine {
    pub species: Species,
    /// Released tracers in the moments (those whose run reached the end time).
    pub tracers: usize,
    /// The probe's `ỹ`: the middle of the species' release line.
    pub probe_y: f64,
    /// The cores left out of the converged length: release intervals `[lo, hi]` about A and C.
    pub cores: Vec<[f64; 2]>,
    pub times: Vec<LineTime>,
    /// `lim σ_x(t)/t` as `t → ∞`: the standard deviation of `U(ỹ0)` over the released tracers
    /// whose loop was measured (each once). Without diffusion the spread is ballistic.
    pub ballistic_limit: Option<f64>,
    /// Released tracers whose loop was measured `ok` (the others are left out of the limit).
    pub loops_measured: usize,
    /// `d ln L / d ln t` fitted over the second half of the times, outside the cores and
    /// inside them: 1 where the twist is bounded (each start winds at its own steady rate),
    /// more next to a zero-period point.
    pub growth_exponent: Option<f64>,
    pub growth_exponent_core: Option<f64>,
    pub starts: Vec<StartTurns>,
    /// The five highlighted tracers, in the paper's colour order.
    pub highlighted: Vec<HighlightTurns>,
    /// Turns of the end-line spiral between the first and the last highlighted tracers (the
    /// paper's magenta and green), `t_end·|ν1 − ν5|`.
    pub turns_between: Option<f64>,
}

/// `(mean, standard deviation)` of `v` (the population's), `(NaN, NaN)` for none.
fn moments(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.clone().count() as f64;
    let mean = v.clone().sum::<f64>() / n;
    let var = v.map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (a[1] - b[1]).hypot(a[2] - b[2])
}

fn dist3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Lengths of the line through `rows` (release point, position), every `step`-th row and the
/// last, outside and inside `cores`: each segment is cut where its release points cross a
/// core's edge, at the linearly interpolated point, and each piece counts on its side.
fn lengths(
    rows: &[(f64, &[f64; 3])],
    cores: &[[f64; 2]],
    d: fn(&[f64; 3], &[f64; 3]) -> f64,
    step: usize,
) -> (f64, f64) {
    let n = rows.len();
    if n < 2 {
        return (0.0, 0.0);
    }
    let mut idx: Vec<usize> = (0..n).step_by(step).collect();
    if idx.last() != Some(&(n - 1)) {
        idx.push(n - 1);
    }
    let inside = |y: f64| cores.iter().any(|c| y > c[0] && y < c[1]);
    let (mut out, mut core) = (0.0, 0.0);
    for w in idx.windows(2) {
        let ((ya, pa), (yb, pb)) = (rows[w[0]], rows[w[1]]);
        let at = |y: f64| -> [f64; 3] {
            let f = if yb > ya { (y - ya) / (yb - ya) } else { 0.0 };
            [0, 1, 2].map(|k| pa[k] + f * (pb[k] - pa[k]))
        };
        let cut = |c: &f64| *c > ya && *c < yb;
        // Almost no segment crosses a core's edge: those that do not build no cut list (one
        // allocation per segment, per time, four times over).
        if !cores.iter().flatten().any(cut) {
            let l = d(pa, pb);
            if inside(0.5 * (ya + yb)) {
                core += l;
            } else {
                out += l;
            }
            continue;
        }
        let mut cuts: Vec<f64> = cores.iter().flatten().copied().filter(cut).collect();
        cuts.sort_by(f64::total_cmp);
        let mut from = (ya, *pa);
        for y in cuts.into_iter().chain(std::iter::once(yb)) {
            let to = if y == yb { (yb, *pb) } else { (y, at(y)) };
            let l = d(&from.1, &to.1);
            if inside(0.5 * (from.0 + to.0)) {
                core += l;
            } else {
                out += l;
            }
            from = to;
        }
    }
    (out, core)
}

/// The line of one species: `paths` from a release of `t_end` sampled every `dt`, whose
/// surface was refined to `gap` (share of W) before the end time and `end_gap` at it, and the
/// loops of its released starts measured by `settings` (or the defaults, see `turns`).
pub fn measure(
    paths: &SpeciesPaths,
    tracer: &Tracer,
    settings: &Settings,
    dt: f64,
    (gap, end_gap): (f64, f64),
) -> SpeciesLine {
    let width = tracer.cell().width;
    let (lo, hi) = tracer.domain();
    let probe_y = 0.5 * (lo + hi);
    let cores: Vec<[f64; 2]> = match (tracer.species(), tracer.wave()) {
        (Species::Bulk, _) | (_, None) => Vec::new(),
        (_, Some(w)) => [w.xi_a, w.xi_c]
            .into_iter()
            // A centre at an end of the domain (C for small grains, A for large) counts too:
            // the line's end winds there.
            .filter(|c| *c >= lo && *c <= hi)
            .map(|c| [c - CORE * width, c + CORE * width])
            .collect(),
    };
    let s = &paths.surface;
    let released: std::collections::HashSet<u64> =
        paths.starts.iter().map(|y| y.to_bits()).collect();
    let is_released: Vec<bool> = s
        .starts
        .iter()
        .map(|y| released.contains(&y.to_bits()))
        .collect();
    let last = s.times.len().saturating_sub(1);
    // With no released tracer at the end time there is nothing to take moments of.
    let columns = if is_released.contains(&true) {
        s.times.len()
    } else {
        0
    };
    // Each mesh time on its own, in parallel: one core took them all while the other idled.
    let times = (0..columns)
        .into_par_iter()
        .map(|c| {
            let col: Vec<&[f64; 3]> = s.points.iter().map(|row| &row[c]).collect();
            let rows: Vec<(f64, &[f64; 3])> =
                s.starts.iter().copied().zip(col.iter().copied()).collect();
            let (length_2d, length_2d_core) = lengths(&rows, &cores, dist2, 1);
            let (length_3d, length_3d_core) = lengths(&rows, &cores, dist3, 1);
            let mine = col
                .iter()
                .zip(&is_released)
                .filter(|(_, r)| **r)
                .map(|(p, _)| **p);
            let (x_mean, x_std) = moments(mine.clone().map(|p| p[0]));
            let (y_mean, y_std) = moments(mine.clone().map(|p| p[1]));
            let (z_mean, z_std) = moments(mine.map(|p| p[2]));
            let target = if c == last { end_gap } else { gap } * width;
            let gaps: Vec<f64> = col.windows(2).map(|w| dist2(w[0], w[1])).collect();
            // A row exactly on the probe counts on its right, so touching is not crossing.
            let side: Vec<bool> = col.iter().map(|p| p[1] >= probe_y).collect();
            LineTime {
                k: (s.times[c] / dt).round() as usize,
                t: s.times[c],
                x_mean,
                x_std,
                y_mean,
                y_std,
                z_mean,
                z_std,
                length_2d,
                length_3d,
                length_2d_error: 2.0 * (length_2d - lengths(&rows, &cores, dist2, 2).0).abs(),
                length_3d_error: 2.0 * (length_3d - lengths(&rows, &cores, dist3, 2).0).abs(),
                length_2d_core,
                length_3d_core,
                layers: side.windows(2).filter(|w| w[0] != w[1]).count(),
                resolution: gaps.iter().copied().fold(0.0, f64::max),
                unresolved: gaps.iter().filter(|&&g| g > target).count(),
            }
        })
        .collect::<Vec<_>>();
    let starts = turns(tracer, &paths.starts, settings);
    let speeds: Vec<f64> = starts.iter().filter_map(|s| s.speed).collect();
    let t_end = s.times.last().copied().unwrap_or(0.0);
    let highlighted: Vec<HighlightTurns> = paths
        .highlighted
        .iter()
        .map(|&i| HighlightTurns {
            index: i,
            y0: paths.starts[i],
            turns: starts[i].nu.map(|nu| t_end * nu),
        })
        .collect();
    let turns_between = match (
        highlighted.first().and_then(|h| h.turns),
        highlighted.last().and_then(|h| h.turns),
    ) {
        (Some(a), Some(b)) => Some((a - b).abs()),
        _ => None,
    };
    SpeciesLine {
        species: paths.species,
        tracers: is_released.iter().filter(|r| **r).count(),
        probe_y,
        cores,
        growth_exponent: growth(&times, |t| t.length_2d),
        growth_exponent_core: growth(&times, |t| t.length_2d_core),
        times,
        ballistic_limit: (!speeds.is_empty()).then(|| moments(speeds.iter().copied()).1),
        loops_measured: speeds.len(),
        starts,
        highlighted,
        turns_between,
    }
}

/// Every released start's loop (7.1)-(7.4), its rate and twist: by the release's method and
/// tolerances where they are at least the defaults' (an adaptive method at `rtol` 1e-10 or
/// tighter), else by the defaults, since the rates and the ballistic limit are the flow's, not
/// the release's integrator's (an rk4 release at step 1 gave a limit 20 times too small); a
/// loop may take as long as a loop sweep allows, whatever the release's end time.
fn turns(tracer: &Tracer, starts: &[f64], settings: &Settings) -> Vec<StartTurns> {
    let d = Settings::default();
    let accurate = settings.method.info().adaptive() && settings.rtol <= d.rtol;
    let settings = Settings {
        t_max: settings.t_max.max(d.t_max),
        ..if accurate { *settings } else { d }
    };
    let loops = sweep(
        tracer,
        starts,
        &Solver::Integrate(settings),
        Measure::PeriodAndDrift,
        &Silent,
    );
    let nu: Vec<Option<f64>> = loops.iter().map(|r| r.period.map(|t| 1.0 / t)).collect();
    (0..loops.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(loops.len() - 1));
            let twist = match (nu[a], nu[b]) {
                (Some(na), Some(nb)) if b > a => Some((nb - na) / (starts[b] - starts[a])),
                _ => None,
            };
            StartTurns {
                y0: starts[i],
                status: loops[i].status,
                period: loops[i].period,
                speed: loops[i].drift,
                nu: nu[i],
                twist,
            }
        })
        .collect()
}

/// The slope of `ln L` against `ln t` over the second half of the times, least squares.
fn growth(times: &[LineTime], length: fn(&LineTime) -> f64) -> Option<f64> {
    let t_end = times.last()?.t;
    let pts: Vec<(f64, f64)> = times
        .iter()
        .filter(|l| l.t >= 0.5 * t_end && l.t > 0.0 && length(l) > 0.0)
        .map(|l| (l.t.ln(), length(l).ln()))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}
