//! The Lagrangian side of the mixing measures: loops from starts along the midline, weighted by
//! the species flux through it. In a steady flow whose species paths all close, Kac's lemma
//! (Little's law) ties them to the field: with each loop crossing the midline twice,
//! `½ ∫ T(y0) c|w_c| dy0 = ∫ c dA`, the same with the time `t_R` a loop spends in region `R`
//! and `∫_R c dA`, and with the loop's advance `∫ u dt` and `∫ c u dA`.
//!
//! The integrands are singular: periods diverge like `ln(1/d)` at the walls and behave like
//! `√d` next to fan centres and grazing starts, and the weight changes formula at A and C and
//! sign where `w_c` does. So the midline is cut at all of those points and each stretch is
//! integrated by tanh-sinh, which expects singular ends; one loop is computed per node and
//! shared by every integrand.

use super::residence::{LoopResidence, StartBar, loop_residence};
use super::{RegionKey, Regional};
use crate::loops::{Measure, Solver};
use crate::mixing::field::{midline_cuts, midline_state};
use crate::tracer::{Species, Tracer};
use crate::wave::Wave;
use serde::Serialize;
use std::cell::RefCell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The largest quadrature error estimate of a single loop's time accepted at a node, relative
/// to its period; what it leaves is carried in the error bar.
const NODE_QUADRATURE_SHARE: f64 = 1e-3;

/// The flux-weighted integrals over the starts of one species.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lagrangian {
    /// `½ ∫ c|w_c| dy0` by the same quadrature (the closed form is the Eulerian `flux`).
    pub flux: f64,
    /// `½ ∫ T c|w_c| dy0`: the species area by Kac's lemma.
    pub mass: f64,
    /// `½ ∫ T c|w_c| dy0 / Q_c`: the flux-weighted mean loop period (absent when no loop
    /// could be computed).
    pub flux_weighted_mean_period: Option<f64>,
    /// `½ ∫ (∫ u dt) c|w_c| dy0`: the species' downslope flux `∫ c u dA` by Kac's lemma.
    pub downslope_flux: f64,
    /// The flux-weighted mean advance over the flux-weighted mean period (absent as above).
    pub flux_weighted_mean_speed: Option<f64>,
    /// `½ ∫ t_R c|w_c| dy0` for every region and both halves (only from the closed form).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub region_mass: Option<Regional<f64>>,
    /// The flux through starts whose loop could not be computed (left out of every integral).
    pub unresolved_flux: f64,
    /// An estimate of the absolute error of `mass`: the quadrature's over the starts plus the
    /// loops' own (`Σ weight × time error`).
    pub mass_error: f64,
    /// Loops computed.
    pub loops: usize,
    /// `mass_error / mass` and `unresolved_flux / flux` both within the tolerance asked: the
    /// quadrature's own verdict, before the check against the field
    /// ([`super::SpeciesMixing::converged`]).
    pub converged: bool,
    /// Whether the halving of stretches stopped at [`MAX_LOOPS`] loops.
    pub budget_reached: bool,
}

/// The integrands, in order: weight, period, advance, the region times, unresolved, error.
const N_INTEGRANDS: usize = 3 + RegionKey::COUNT + 2;

fn integrands(weight: f64, r: &Option<LoopResidence>) -> [f64; N_INTEGRANDS] {
    let mut v = [0.0; N_INTEGRANDS];
    v[0] = weight;
    match r {
        Some(r) => {
            v[1] = weight * r.period;
            v[2] = weight * r.advance;
            for key in RegionKey::ALL {
                v[3 + key as usize] = weight * r.time.get(key);
            }
            v[N_INTEGRANDS - 1] = weight * r.time_error;
        }
        None => v[N_INTEGRANDS - 2] = weight,
    }
    v
}

/// The points where a species' loops change character (besides the flux cuts): the vortex
/// centre, and the starts whose loop grazes A or C (the core's edge `W - ξ_A` for small grains,
/// `W - ξ_C` for large) or, for bulk, passes through them.
fn loop_cuts(species: Species, wave: Option<&Wave>, width: f64) -> Vec<f64> {
    let mut cuts = vec![0.5 * width];
    if let Some(w) = wave {
        match species {
            Species::Small => cuts.push(width - w.xi_a),
            Species::Large => cuts.push(width - w.xi_c),
            Species::Bulk => cuts.extend([w.xi_a, width - w.xi_a, w.xi_c, width - w.xi_c]),
        }
    }
    cuts
}

/// The ends of the stretches of the midline that the integrals over starts take one by one:
/// the species' domain cut at every point of [`midline_cuts`] and `loop_cuts`.
pub fn stretches_cuts(tracer: &Tracer, wave: Option<&Wave>) -> Vec<f64> {
    let species = tracer.species();
    let cell = tracer.cell();
    let (lo, hi) = tracer.domain();
    let mut cuts = midline_cuts(species, wave, &cell);
    cuts.extend(loop_cuts(species, wave, cell.width));
    cuts.retain(|&x| x >= lo && x <= hi);
    cuts.extend([lo, hi]);
    cuts.sort_by(f64::total_cmp);
    // Points that coincide to rounding (for 50:50, `W - ξ_A` is `ξ_C`) are one cut.
    cuts.dedup_by(|b, a| *b - *a <= 1e-12 * cell.width);
    cuts
}

/// One loop for the integrals: by the closed form, with its residence by region and its own
/// quadrature error, or by an integrator, with its period and advance alone and its tolerance
/// as the error (unchecked: an integrator gives no error bar of its own).
fn node(tracer: &Tracer, wave: Option<&Wave>, solver: &Solver, y0: f64) -> Option<LoopResidence> {
    match solver {
        Solver::Exact { .. } => {
            loop_residence(tracer, wave, y0, NODE_QUADRATURE_SHARE, StartBar::OrPeriod).ok()
        }
        Solver::Integrate(settings) => {
            let r = crate::loops::measure_with(tracer, y0, solver, Measure::PeriodAndDrift);
            let (period, drift) = (r.period?, r.drift?);
            Some(LoopResidence {
                period,
                advance: drift * period,
                time: Regional::default(),
                time_error: settings.rtol * period,
            })
        }
    }
}

/// How often a stretch may be halved where its integrals have not converged.
const MAX_HALVINGS: u32 = 12;

/// The most loops one species' integrals may compute: the paper's flows take about 300, the
/// hardest converging ones (narrow cells, thin waves) about 6,000; past this the stretches are
/// halved no more and the result says it did not converge, rather than run for minutes
/// (Λ = 1e8, mixes of 1:1e6, integrators whose loops by the walls fail).
pub const MAX_LOOPS: usize = 12_000;

/// The same for loops integrated rather than closed-form: each costs milliseconds where it
/// fails by a wall (up to `max_steps`), and their flux is left out anyway.
pub const MAX_INTEGRATED_LOOPS: usize = 1_500;

/// Every integrand over `[a, b]` by tanh-sinh to the absolute `target`, and their error
/// estimates. Where the estimate of any integrand but the bookkeeping ones (unresolved flux,
/// loop error) stays above the target (a kink inside
/// the stretch that no cut foresaw: a change in the loop's crossings), the stretch is halved,
/// each half with half the target, up to `halvings` times, so that the kink ends up in a
/// stretch short enough for its error not to matter.
fn bisected(
    eval: &dyn Fn(f64) -> [f64; N_INTEGRANDS],
    (a, b): (f64, f64),
    target: f64,
    halvings: u32,
    width: f64,
    (loops, budget): (&AtomicUsize, usize),
) -> ([f64; N_INTEGRANDS], [f64; N_INTEGRANDS]) {
    let mut sums = [0.0; N_INTEGRANDS];
    let mut errors = [0.0; N_INTEGRANDS];
    for k in 0..N_INTEGRANDS {
        let o = quadrature::double_exponential::integrate(|y| eval(y)[k], a, b, target);
        sums[k] = o.integral;
        errors[k] = o.error_estimate;
    }
    let converged = errors.iter().take(N_INTEGRANDS - 2).all(|e| *e <= target);
    let spent = loops.load(Ordering::Relaxed) >= budget;
    if converged || spent || halvings == 0 || b - a <= 1e-9 * width {
        return (sums, errors);
    }
    let m = 0.5 * (a + b);
    let (l, le) = bisected(
        eval,
        (a, m),
        0.5 * target,
        halvings - 1,
        width,
        (loops, budget),
    );
    let (r, re) = bisected(
        eval,
        (m, b),
        0.5 * target,
        halvings - 1,
        width,
        (loops, budget),
    );
    for k in 0..N_INTEGRANDS {
        sums[k] = l[k] + r[k];
        errors[k] = le[k] + re[k];
    }
    (sums, errors)
}

/// Kac's integrals for `tracer`'s species, each stretch to about `tol` of the species' area,
/// with each loop measured by `solver`.
pub fn lagrangian(
    tracer: &Tracer,
    wave: Option<&Wave>,
    solver: &Solver,
    tol: f64,
    area: f64,
) -> Lagrangian {
    use rayon::prelude::*;
    let species = tracer.species();
    let cell = tracer.cell();
    let cuts = stretches_cuts(tracer, wave);
    let computed = AtomicUsize::new(0);
    let budget = match solver {
        Solver::Exact { .. } => MAX_LOOPS,
        Solver::Integrate(_) => MAX_INTEGRATED_LOOPS,
    };
    let stretches: Vec<(f64, f64)> = cuts.windows(2).map(|p| (p[0], p[1])).collect();
    let target = tol * area.max(f64::MIN_POSITIVE);
    let parts: Vec<([f64; N_INTEGRANDS], [f64; N_INTEGRANDS])> = stretches
        .par_iter()
        .map(|&(a, b)| {
            let memo: RefCell<HashMap<u64, [f64; N_INTEGRANDS]>> = RefCell::new(HashMap::new());
            let eval = |y: f64| -> [f64; N_INTEGRANDS] {
                if let Some(v) = memo.borrow().get(&y.to_bits()) {
                    return *v;
                }
                let (c, w) = midline_state(species, wave, &cell, y);
                let weight = 0.5 * c * w.abs();
                let r = if weight > 0.0 {
                    node(tracer, wave, solver, y)
                        .filter(|r| r.period.is_finite() && r.advance.is_finite())
                } else {
                    Some(LoopResidence::default())
                };
                let v = integrands(weight, &r);
                computed.fetch_add(1, Ordering::Relaxed);
                memo.borrow_mut().insert(y.to_bits(), v);
                v
            };
            let (sums, errors) = bisected(
                &eval,
                (a, b),
                target,
                MAX_HALVINGS,
                cell.width,
                (&computed, budget),
            );
            (sums, errors)
        })
        .collect();
    let mut sums = [0.0; N_INTEGRANDS];
    let mut errors = [0.0; N_INTEGRANDS];
    for (s, e) in &parts {
        for k in 0..N_INTEGRANDS {
            sums[k] += s[k];
            errors[k] += e[k];
        }
    }
    let loops = computed.load(Ordering::Relaxed);
    let flux = sums[0];
    let mass = sums[1];
    let mass_error = errors[1] + sums[N_INTEGRANDS - 1].abs();
    let unresolved_flux = sums[N_INTEGRANDS - 2];
    Lagrangian {
        flux,
        mass,
        flux_weighted_mean_period: (mass > 0.0 && mass.is_finite()).then(|| mass / flux),
        downslope_flux: sums[2],
        flux_weighted_mean_speed: (mass > 0.0 && sums[2].is_finite()).then(|| sums[2] / mass),
        region_mass: matches!(solver, Solver::Exact { .. })
            .then(|| Regional::from_fn(|k| sums[3 + k as usize])),
        unresolved_flux,
        mass_error,
        loops,
        converged: mass_error <= tol * mass.abs() && unresolved_flux <= tol * flux,
        budget_reached: computed.load(Ordering::Relaxed) >= budget,
    }
}
