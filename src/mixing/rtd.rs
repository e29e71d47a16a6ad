//! The recirculation-time distribution (RTD) of a species: the share of its flux through the
//! midline carried by loops of period at most `T`, and its density in `log10 T`.
//!
//! Starts are sampled on each stretch between the midline cuts of [`super::kac`] at
//! Chebyshev points (clustered towards both ends, where the periods diverge or vanish), and
//! between neighbouring samples the period is taken as linear in `y0` and the flux weight as
//! trapezoidal, so that the cumulative curve is continuous and the density is its difference
//! over each bin. The flux in the outermost half-cells of each stretch, next to the walls and
//! the fan centres where the periods run off to infinity or zero, is given the period of its
//! nearest sample: that share is reported as `tail_flux`.

use super::field::midline_state;
use crate::tracer::Tracer;
use crate::wave::Wave;
use serde::Serialize;

/// The distribution of one species.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rtd {
    /// Bin edges in period, evenly spaced in `log10 T`.
    pub edges: Vec<f64>,
    /// `dF/d log10 T` in each bin.
    pub density: Vec<f64>,
    /// `F(T)` at each edge.
    pub cumulative: Vec<f64>,
    /// Starts sampled, and how many of them gave no loop (their flux is left out).
    pub samples: usize,
    pub failed: usize,
    /// The flux the sampled starts stand for (normalising the curves), against the exact one.
    pub sampled_flux: f64,
    /// The flux given the period of the nearest sample at the ends of each stretch.
    pub tail_flux: f64,
    /// The flux of failed samples.
    pub unresolved_flux: f64,
}

/// One sample: start, flux weight `½ c|w_c|`, period (None when no loop).
struct Sample {
    y: f64,
    weight: f64,
    period: Option<f64>,
}

/// The RTD of `tracer`'s species from `per_stretch` samples on each stretch of `cuts`,
/// with `bins` bins.
pub fn rtd(
    tracer: &Tracer,
    wave: Option<&Wave>,
    cuts: &[f64],
    per_stretch: usize,
    bins: usize,
) -> Rtd {
    use rayon::prelude::*;
    let species = tracer.species();
    let cell = tracer.cell();
    let m = per_stretch.max(2);
    let stretches: Vec<Vec<Sample>> = cuts
        .windows(2)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|p| {
            let (a, b) = (p[0], p[1]);
            (0..m)
                .map(|j| {
                    let theta = (j as f64 + 0.5) / m as f64;
                    let y = a + (b - a) * 0.5 * (1.0 - (std::f64::consts::PI * theta).cos());
                    let (c, w) = midline_state(species, wave, &cell, y);
                    let weight = 0.5 * c * w.abs();
                    let period = crate::reference::exact_loop_within(tracer, y, 1e-6)
                        .ok()
                        .map(|e| e.period)
                        .filter(|t| t.is_finite() && *t > 0.0);
                    Sample { y, weight, period }
                })
                .collect()
        })
        .collect();
    // Segments of linear period between samples, each with its flux; the ends of a stretch
    // give their flux to the nearest sample as a point of that period.
    let mut segments: Vec<(f64, f64, f64)> = Vec::new();
    let (mut tail, mut unresolved, mut failed, mut samples) = (0.0, 0.0, 0, 0);
    for (p, s) in cuts.windows(2).zip(&stretches) {
        samples += s.len();
        let first = &s[0];
        let last = &s[s.len() - 1];
        for (end, sample) in [(p[0], first), (p[1], last)] {
            let flux = sample.weight * (sample.y - end).abs();
            match sample.period {
                Some(t) => {
                    segments.push((t, t, flux));
                    tail += flux;
                }
                None => unresolved += flux,
            }
        }
        for pair in s.windows(2) {
            let flux = 0.5 * (pair[0].weight + pair[1].weight) * (pair[1].y - pair[0].y);
            match (pair[0].period, pair[1].period) {
                (Some(t0), Some(t1)) => segments.push((t0.min(t1), t0.max(t1), flux)),
                _ => unresolved += flux,
            }
        }
        failed += s.iter().filter(|x| x.period.is_none()).count();
    }
    let sampled: f64 = segments.iter().map(|s| s.2).sum();
    let lo = segments.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
    let hi = segments.iter().map(|s| s.1).fold(0.0, f64::max);
    let bins = bins.max(1);
    let edges: Vec<f64> = if lo.is_finite() && hi > lo {
        let (l0, l1) = (lo.log10(), hi.log10());
        (0..=bins)
            .map(|k| 10f64.powf(l0 + (l1 - l0) * k as f64 / bins as f64))
            .collect()
    } else {
        Vec::new()
    };
    let below = |tau: f64| -> f64 {
        segments
            .iter()
            .map(|&(t0, t1, flux)| {
                if tau >= t1 {
                    flux
                } else if tau <= t0 {
                    0.0
                } else {
                    flux * (tau - t0) / (t1 - t0)
                }
            })
            .sum::<f64>()
            / sampled
    };
    let mut cumulative: Vec<f64> = edges.iter().map(|&e| below(e)).collect();
    if let Some(last) = cumulative.last_mut() {
        // The top edge is the largest sampled period: everything lies below it.
        *last = 1.0;
    }
    let density = edges
        .windows(2)
        .zip(cumulative.windows(2))
        .map(|(e, c)| (c[1] - c[0]) / (e[1].log10() - e[0].log10()))
        .collect();
    Rtd {
        edges,
        density,
        cumulative,
        samples,
        failed,
        sampled_flux: sampled + unresolved,
        tail_flux: tail,
        unresolved_flux: unresolved,
    }
}
