//! Events: the boundaries a tracer crosses, their event functions, and locating a crossing
//! exactly with the Hénon trick (Hénon 1982): from the last state before it (or back from the
//! first after it), the event function becomes the independent variable and the same method at
//! the same tolerance integrates to its zero.

use super::frame::Frame;
use super::outcome::{Stats, Status};
use super::settings::Settings;
use super::stepper::{Span, drive};
use crate::flow::Sheet;
use crate::tracer::{Place, Tracer};
use crate::wave::{Boundary, Region};
use ode_solvers::SVector;
use ode_solvers::dop_shared::System;
use serde::Serialize;

/// A boundary a tracer crosses where its velocity changes formula (or the loop ends).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Crossing {
    Midline,
    Wave(Boundary),
}

/// Which event function locates a crossing; see [`event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventForm {
    Height,
    Stream,
}

/// Which end of a step a crossing is located from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    Before,
    After,
}

/// The boundary between two places, when they are neighbours across exactly one curve.
pub fn crossing(from: Place, to: Place) -> Option<Crossing> {
    use Region::*;
    if from.sheet != to.sheet {
        return from.same_formula(to).then_some(Crossing::Midline);
    }
    let pair = |a: Region, b: Region| {
        (from.region == a && to.region == b) || (from.region == b && to.region == a)
    };
    let b = match from.sheet {
        Sheet::Upper if pair(PureSmall, UpperFan) => Boundary::LeadAb,
        Sheet::Upper if pair(UpperFan, PureLarge) => Boundary::ShockBc,
        Sheet::Upper if pair(UpperFan, UpperEye) => Boundary::EyeUpper,
        Sheet::Lower if pair(LowerFan, PureLarge) => Boundary::LeadCd,
        Sheet::Lower if pair(LowerFan, PureSmall) => Boundary::ShockDa,
        Sheet::Lower if pair(LowerFan, LowerEye) => Boundary::EyeLower,
        _ => return None,
    };
    Some(Crossing::Wave(b))
}

/// The event function of a crossing at `(y, z)` and its gradient. The midline is `z - 1/2`. A
/// wave boundary `b` has two forms, both zero exactly on it:
/// - [`EventForm::Height`], `z - z_b(y)` with the height from §6.4 through (6.6): a good
///   independent variable, since paths cross the curves at a finite angle, but real only where
///   the curve's formula stays on its sheet;
/// - [`EventForm::Stream`], `ψ - ψ_b(y)`: defined everywhere, but its rate along a path is
///   proportional to `v`, which vanishes at the midline.
#[inline]
pub fn event(tracer: &Tracer, c: Crossing, form: EventForm, y: f64, z: f64) -> (f64, (f64, f64)) {
    match c {
        Crossing::Midline => (z - 0.5, (0.0, 1.0)),
        Crossing::Wave(b) => {
            let wave = tracer.wave().expect("wave boundaries need a wave");
            match form {
                EventForm::Height => {
                    let (zb, dzb) = wave.boundary_height(b, y);
                    (z - zb, (-dzb, 1.0))
                }
                EventForm::Stream => {
                    let cell = tracer.cell();
                    let (py, pz) = cell.grad_psi(y, z);
                    (
                        cell.psi(y, z) - wave.boundary_psi(b, y),
                        (py - wave.boundary_slope(b, y), pz),
                    )
                }
            }
        }
    }
}

/// [`event`] at state `(a, b)` of `frame`, with its gradient in the cell's units; the midline
/// is exactly `ζ`.
#[inline]
fn event_in(
    tracer: &Tracer,
    c: Crossing,
    form: EventForm,
    frame: &Frame,
    (a, b): (f64, f64),
) -> (f64, (f64, f64)) {
    match c {
        Crossing::Midline => (frame.zeta(b), (0.0, 1.0)),
        _ => {
            let width = tracer.cell().width;
            event(tracer, c, form, frame.field_y(width, a), frame.cell_z(b))
        }
    }
}

/// How to locate crossing `c` on a step from `y_before` to `y_after`: from which end, and with
/// which form of the event function. The height form is preferred wherever the curve's formula
/// is real (`1 + 4ψ_b/S > 0`) at the starting end; it always is at the crossing itself. Starting
/// before the crossing is preferred to starting after it. Only when neither end will do is the
/// streamfunction form used. (A path that starts on the midline left of A has `v = 0` and AB's
/// continued formula below the midline there: it is located backwards from the state after the
/// crossing.)
pub fn locate_plan(tracer: &Tracer, c: Crossing, y_before: f64, y_after: f64) -> (End, EventForm) {
    match (c, tracer.wave()) {
        (Crossing::Wave(b), Some(wave)) => {
            let real = |y: f64| {
                let s = tracer.cell().s(y);
                s > 0.0 && s + 4.0 * wave.boundary_psi(b, y) > 0.0
            };
            if real(y_before) {
                (End::Before, EventForm::Height)
            } else if real(y_after) {
                (End::After, EventForm::Height)
            } else {
                (End::Before, EventForm::Stream)
            }
        }
        _ => (End::Before, EventForm::Height),
    }
}

/// The Hénon system: `d(t, a, b[, x])/dg = (1, ȧ, ḃ[, ẋ]) / ġ` for an event function `g`, in
/// the units of the run's frame.
pub(super) struct Henon<'a, const M: usize> {
    pub tracer: &'a Tracer,
    pub frozen: Option<Region>,
    /// Where the state is measured from.
    pub frame: Frame,
    pub crossing: Crossing,
    pub form: EventForm,
}

impl<const M: usize> System<f64, SVector<f64, M>> for Henon<'_, M> {
    fn system(&self, _g: f64, s: &SVector<f64, M>, d: &mut SVector<f64, M>) {
        let p = self.frame.point(&self.tracer.cell(), s[1], s[2]);
        let (vy, vz) = self.tracer.velocity_at(self.frozen, &p);
        let (_, (gy, gz)) = event_in(
            self.tracer,
            self.crossing,
            self.form,
            &self.frame,
            (s[1], s[2]),
        );
        let gdot = gy * vy + gz * vz;
        let (uy, uz) = self.frame.units();
        d[0] = 1.0 / gdot;
        d[1] = vy / uy / gdot;
        d[2] = vz / uz / gdot;
        if M == 4 {
            // (7.4)
            d[3] = self.frame.u(s[2]) / gdot;
        }
    }
}

/// A located crossing: the time and the centred state there.
pub(super) struct Located<const N: usize> {
    pub t: f64,
    pub state: SVector<f64, N>,
}

/// A step that carried a run across a boundary: the formula it was taken in, where its state is
/// measured from, what it crossed, and its two ends `(t, state)`.
pub(super) struct Step<'a, const N: usize> {
    pub tracer: &'a Tracer,
    pub frozen: Option<Region>,
    pub frame: Frame,
    pub crossing: Crossing,
    pub before: (f64, &'a SVector<f64, N>),
    pub after: (f64, &'a SVector<f64, N>),
}

/// Integrates from the last state before the crossing, or back from the first after it (see
/// [`locate_plan`]), to the zero of the crossing's event function, with `g` as the independent
/// variable, by the same method at the same tolerance: one step of the remaining distance at
/// most (a fixed-step method takes exactly that one step).
pub(super) fn locate<const N: usize, const M: usize>(
    step: &Step<N>,
    settings: &Settings,
    stats: &mut Stats,
) -> Result<Located<N>, Status> {
    debug_assert_eq!(M, N + 1);
    let &Step {
        tracer,
        frozen,
        frame,
        crossing,
        before,
        after,
    } = step;
    let width = tracer.cell().width;
    let (end, form) = locate_plan(
        tracer,
        crossing,
        frame.cell_y(width, before.1[0]),
        frame.cell_y(width, after.1[0]),
    );
    let (t0, s0) = match end {
        End::Before => before,
        End::After => after,
    };
    let (g0, _) = event_in(tracer, crossing, form, &frame, (s0[0], s0[1]));
    let mut ext = SVector::<f64, M>::zeros();
    ext[0] = t0;
    for i in 0..N {
        ext[i + 1] = s0[i];
    }
    let sys = Henon::<M> {
        tracer,
        frozen,
        frame,
        crossing,
        form,
    };
    let end = if g0 == 0.0 {
        Some((0.0, ext))
    } else {
        let span = Span {
            from: g0,
            to: 0.0,
            first: -g0,
            max: g0.abs(),
        };
        let d = drive(
            settings.method.info().scheme,
            sys,
            span,
            ext,
            settings,
            10_000,
            false,
        );
        // A crossing that cannot be located is the event's failure, not the run's: its
        // integration in `g` stopping on its own step cap was reported as `max-steps` of a
        // run far below its `max_steps`, and its work went uncounted.
        match d.result {
            Ok(s) => {
                *stats += s;
                d.last.filter(|(_, e)| e.iter().all(|v| v.is_finite()))
            }
            Err(_) => {
                stats.rhs_evals += d.evals;
                None
            }
        }
    };
    let Some((_, e)) = end else {
        return bisect(step, settings, stats).ok_or(Status::EventFailed);
    };
    let mut state = SVector::<f64, N>::zeros();
    for i in 0..N {
        state[i] = e[i + 1];
    }
    Ok(Located { t: e[0], state })
}

/// A crossing whose integration in `g` failed, found instead by bisecting the step in time:
/// the frozen formula integrated from the state before it, by the same method at the same
/// tolerance, over part of the step, and the side of the boundary read at its end. Each trial
/// is shorter than the accepted step, so it is as accurate as that step. This is the crossing
/// of the run's own path, which is what a region method stops at; the Hénon integration fails
/// only where `ġ` vanishes with `g`, at a grazing crossing, where any point of the path within
/// its tolerance of the boundary is as good:
/// - a large grain by the right wall runs along the shock DA, which bounds its domain (its
///   concentration is 0 beyond it, so is its flux across it), within `1e-13` of it at
///   `1e-11 W` (Λ = 1.5, 30:70), and a step's error of `rtol` carried it across: the pure
///   region's formula carries it straight back;
/// - a small grain by the left wall at Λ = 100 (1:99) grazes the eye's tip next to C within
///   `4e-8` of the midline, where the stream form's rate `∝ v` vanishes.
///
/// Both stopped on `event-failed` (the second now fails later, passing C within `1e-13`).
/// `None` where the step's ends lie on one side (a step through a sliver of the wave and out)
/// or a trial fails: a crossing that cannot be found stays a failure.
fn bisect<const N: usize>(
    step: &Step<N>,
    settings: &Settings,
    stats: &mut Stats,
) -> Option<Located<N>> {
    let (tracer, frame, crossing, before, after) = (
        step.tracer,
        step.frame,
        step.crossing,
        step.before,
        step.after,
    );
    // Which side of the boundary a state lies on, by the same test that placed the step's end
    // ([`crate::wave::Wave::eye_side`]: on a boundary is on the side nearer the eye). A
    // grazing path can lie within the rounding of `ψ` of a boundary (`1e-17` from the eye's
    // tip, above), where an event function evaluated otherwise disagrees with it.
    let cell = tracer.cell();
    let side = |s: &SVector<f64, N>| -> Option<bool> {
        let p = frame.point(&cell, s[0], s[1]);
        match crossing {
            Crossing::Midline => Some(p.zeta >= 0.0),
            Crossing::Wave(b) => {
                let w = tracer.wave()?;
                let g = p.flow.psi - w.boundary_psi(b, p.y);
                g.is_finite().then(|| w.eye_side(b, p.y, p.flow.psi))
            }
        }
    };
    let (t0, s0) = (before.0, *before.1);
    let start = side(&s0)?;
    if side(after.1)? == start {
        // Out of the eye through its tip, both ends in it by `ψ` and past the exit by the eye's
        // closed form ([`eye_exit`]), where the path runs within the rounding of `ψ` along the
        // chord (Λ = 100, above). The eye's boundary is a contact (`φ = φ_eye` on both sides),
        // so the formula may change at the step's end as well as anywhere on it.
        let Crossing::Wave(b @ (Boundary::EyeUpper | Boundary::EyeLower)) = crossing else {
            return None;
        };
        // Only a path within its tolerance of the chord: a step that left the eye and came
        // back into it farther in would run in the fan's formula continued into it.
        let s1 = after.1;
        let p = frame.point(&cell, s1[0], s1[1]);
        let chord = tracer.wave()?.boundary_psi(b, p.y);
        let (_, (gy, gz)) = event_in(tracer, crossing, EventForm::Stream, &frame, (s1[0], s1[1]));
        let (uy, uz) = frame.units();
        let tol = |v: f64, unit: f64| (settings.atol + settings.rtol * v.abs()) * unit;
        let reach = 16.0 * f64::EPSILON * chord.abs()
            + gy.abs() * tol(s1[0], uy)
            + gz.abs() * tol(s1[1], uz);
        return ((p.flow.psi - chord).abs() <= reach).then_some(Located {
            t: after.0,
            state: *s1,
        });
    }
    let rhs = super::rhs::Rhs {
        tracer,
        frozen: step.frozen,
        frame,
    };
    let scheme = settings.method.info().scheme;
    let mut trial = |tau: f64| -> Option<SVector<f64, N>> {
        let span = Span {
            from: t0,
            to: t0 + tau,
            first: tau,
            max: tau,
        };
        let d = drive(scheme, rhs, span, s0, settings, 100, false);
        stats.rhs_evals += d.evals;
        d.result.ok()?;
        d.last
            .map(|(_, s)| s)
            .filter(|s| s.iter().all(|v| v.is_finite()))
    };
    let (mut lo, mut hi) = (0.0, after.0 - t0);
    let mut end = (hi, *after.1);
    // Until the two ends are a few ulps of the time apart.
    while hi - lo > 4.0 * f64::EPSILON * (t0.abs() + hi) {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let s = trial(mid)?;
        if side(&s)? == start {
            lo = mid;
        } else {
            hi = mid;
            end = (mid, s);
        }
    }
    Some(Located {
        t: t0 + end.0,
        state: end.1,
    })
}

/// Where a tracer in its own pure region (small grains in pure small, large in pure large)
/// leaves it. There it moves with the bulk (7.2) with `φ = 1` or `0`, so its path is the
/// streamline `ψ = ψ0`, and it leaves across the lead characteristic of its fan: AB (6.22) at
/// `ξ_1 = ξ_A + (ψ0 - ψ_A)/Λ` (A5) for small grains, CD (6.28) at `ξ_C - (ψ0 - ψ_C)/Λ` (B1)
/// for large ones, whenever `ψ0` lies above the fan centre's value. The point is known in
/// closed form, so a step that carries the tracer past it is caught even when both its ends
/// lie in the pure region (a loop that only grazes the wave).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Exit {
    /// [`crate::flow::Cell::turn_angle`] of the exit point.
    pub angle: f64,
    pub crossing: Crossing,
    /// The place just past it.
    pub to: Place,
}

pub(super) fn pure_exit(tracer: &Tracer, region: Region, psi0: f64) -> Option<Exit> {
    let Tracer::Species(sp, w) = tracer else {
        return None;
    };
    if psi0 >= 0.0 {
        return None;
    }
    let (b, xi, into) = match (sp, region) {
        (crate::tracer::Species::Small, Region::PureSmall) if psi0 > w.psi_a => (
            Boundary::LeadAb,
            w.xi_a + (psi0 - w.psi_a) / w.lambda,
            Region::UpperFan,
        ),
        (crate::tracer::Species::Large, Region::PureLarge) if psi0 > w.psi_c => (
            Boundary::LeadCd,
            w.xi_c - (psi0 - w.psi_c) / w.lambda,
            Region::LowerFan,
        ),
        _ => return None,
    };
    let sheet = b.sheet();
    let z = w.cell.z_of(xi, psi0, sheet);
    Some(Exit {
        angle: w.cell.turn_angle(xi - 0.5 * w.width, z - 0.5),
        crossing: Crossing::Wave(b),
        to: Place {
            region: into,
            sheet,
        },
    })
}

/// Where a tracer in the eye leaves it. There `φ = φ_eye`, so its path is the straight line
/// `dψ/dξ = -Λ(1 - φ_eye)` for small grains, `Λ φ_eye` for large ones ((7.2) with `dξ/dt = v`;
/// (A9)/(A12)), and the chord (6.33)/(6.34) is one straight line in `(ξ, ψ)` for both halves:
/// the path meets it at one `ξ`, on the sheet it is moving towards it on (the upper sheet moves
/// to larger `ξ`, the lower to smaller), or, moving away, on the other sheet after it crosses the
/// midline (the eye halves share one formula, so the run does not stop there). A path that
/// enters the eye leaves it at the same `ξ` on the other sheet. Known in closed form, the exit is
/// caught when a step carries the tracer out of the eye and back: seen where the loop runs along
/// the eye's boundary at small Λ (small grains `1e-7` left of A at Λ = 0.1, 30:70, frozen in
/// the eye's formula for the rest of the loop, 2.9e-5 of the period off and `ok`).
pub(super) fn eye_exit(tracer: &Tracer, place: Place, xi0: f64, psi0: f64) -> Option<Exit> {
    let Tracer::Species(sp, w) = tracer else {
        return None;
    };
    if !place.region.is_eye() {
        return None;
    }
    let slope = match sp {
        crate::tracer::Species::Small => -w.lambda * (1.0 - w.phi_eye),
        _ => w.lambda * w.phi_eye,
    };
    let chord = w.boundary_slope(Boundary::EyeUpper, xi0);
    let gap = slope - chord;
    // `ψ - ψ_chord` along the path changes at `gap` per unit `ξ`; the eye is `ψ <= ψ_chord`.
    if gap == 0.0 || !gap.is_finite() {
        return None;
    }
    let xi = xi0 + (w.boundary_psi(Boundary::EyeUpper, xi0) - psi0) / gap;
    if !(xi > w.xi_a && xi < w.xi_c) {
        return None;
    }
    let heading = match place.sheet {
        Sheet::Upper => 1.0,
        Sheet::Lower => -1.0,
    };
    let sheet = if gap * heading > 0.0 {
        place.sheet
    } else {
        place.sheet.other()
    };
    let (b, fan) = match sheet {
        Sheet::Upper => (Boundary::EyeUpper, Region::UpperFan),
        Sheet::Lower => (Boundary::EyeLower, Region::LowerFan),
    };
    let z = w.cell.z_of(xi, w.boundary_psi(b, xi), sheet);
    Some(Exit {
        angle: w.cell.turn_angle(xi - 0.5 * w.width, z - 0.5),
        crossing: Crossing::Wave(b),
        to: Place { region: fan, sheet },
    })
}

impl Exit {
    /// Did a clockwise step from angle `from` to angle `to` pass this exit?
    pub fn passed(&self, from: f64, to: f64) -> bool {
        use std::f64::consts::{PI, TAU};
        let wrap = |a: f64| a.rem_euclid(TAU);
        // Clockwise turning is a falling angle; a step turns well under half a turn.
        let moved = wrap(from - to + PI) - PI;
        let ahead = wrap(from - self.angle);
        moved > 0.0 && ahead > 0.0 && ahead <= moved
    }
}
