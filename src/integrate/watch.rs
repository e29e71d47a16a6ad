//! What a segment of a run watches after every accepted step: the loop's end (the midline
//! crossed in the start's own direction), a boundary into another formula, the exit from the
//! tracer's own pure region, and a change of frame; and what it keeps of the path meanwhile.

use super::State;
use super::events::{self, Crossing};
use super::frame::Frame;
use super::rhs::Rhs;
use super::sampler::Marks;
use crate::tracer::Place;
use ode_solvers::dop_shared::System;

/// What stopped an integration segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Stop {
    /// The midline crossed in the loop's own direction.
    LoopEnd,
    /// Into a region with another formula, across one known boundary.
    Boundary(Place, Crossing),
    /// Across more than one boundary in one step: retry with shorter steps.
    Ambiguous,
    /// Near a wall, or away from one: go on measured from this frame ([`super::frame`]).
    Reframe(Frame),
    /// Out of the cell by more than a thousand times the tolerance on the coordinate.
    LeftCell,
}

/// What a segment's observer keeps between accepted steps.
pub(super) struct Watch<const N: usize> {
    pub(super) place: Place,
    /// Sign of `z - 1/2` at the last state off the midline.
    pub(super) side: f64,
    /// Sign of `dz/dt` at the start: the loop ends crossing the midline this way.
    pub(super) direction: f64,
    pub(super) prev_t: f64,
    pub(super) prev: State<N>,
    pub(super) last_t: f64,
    pub(super) last: State<N>,
    pub(super) stop: Option<Stop>,
    /// Where the tracer leaves its own pure region or the eye, when it is in one
    /// ([`events::pure_exit`], [`events::eye_exit`]).
    pub(super) exit: Option<events::Exit>,
    /// `(atol, rtol)` of a loop by an adaptive method, which stops when it leaves the cell by
    /// more than a thousand times its tolerance on the coordinate; `None` for other runs.
    pub(super) reach: Option<(f64, f64)>,
    /// Whether any step end or event so far lay outside the pure regions.
    pub(super) met_wave: bool,
    /// The least and greatest `y` at the step ends so far, measured from the run's own origin
    /// ([`Frame::y_from_home`]).
    pub(super) span: (f64, f64),
    /// States at fixed intervals, when asked for ([`Traced::marks`]).
    pub(super) marks: Option<Marks<N>>,
    /// The length of the step before the last, for a drive cut at a sample time.
    pub(super) h_before: f64,
}

impl<const N: usize> Watch<N> {
    /// What the run has seen of the field so far: whether it met the wave, and its span.
    pub(super) fn seen(&self) -> (bool, (f64, f64)) {
        (self.met_wave, self.span)
    }
}

/// One stretch of a run with one frozen formula, watched after every accepted step.
pub(super) struct Segment<'a, const N: usize> {
    pub(super) rhs: Rhs<'a>,
    pub(super) regions: bool,
    pub(super) watch: &'a mut Watch<N>,
}

impl<const N: usize> System<f64, State<N>> for Segment<'_, N> {
    fn system(&self, _t: f64, s: &State<N>, d: &mut State<N>) {
        self.rhs.eval(s, d);
    }

    fn solout(&mut self, t: f64, s: &State<N>, _d: &State<N>) -> bool {
        let w = &mut *self.watch;
        w.h_before = w.last_t - w.prev_t;
        w.prev_t = w.last_t;
        w.prev = w.last;
        w.last_t = t;
        w.last = *s;
        let off = self.rhs.frame.zeta(s[1]);
        let side = if off > 0.0 {
            1.0
        } else if off < 0.0 {
            -1.0
        } else {
            w.side
        };
        let ends = w.side == -w.direction && side == w.direction;
        let frame = self.rhs.frame;
        let cell = self.rhs.tracer.cell();
        let place = self.rhs.tracer.place_at(&frame.point(&cell, s[0], s[1]));
        w.met_wave |= !place.region.is_pure();
        let y = frame.y_from_home(cell.width, s[0]);
        w.span = (w.span.0.min(y), w.span.1.max(y));
        if self.regions {
            if !w.place.same_formula(place) {
                w.stop = Some(if ends {
                    Stop::Ambiguous
                } else {
                    match events::crossing(w.place, place) {
                        Some(c) => Stop::Boundary(place, c),
                        None => Stop::Ambiguous,
                    }
                });
                return true;
            }
            if let Some(exit) = w.exit {
                let angle =
                    |s: &State<N>| cell.turn_angle(frame.eta(cell.width, s[0]), frame.zeta(s[1]));
                let (from, to) = (angle(&w.prev), angle(s));
                if exit.passed(from, to) {
                    // Through a sliver of the wave and out again within one step.
                    w.stop = Some(if ends {
                        Stop::Ambiguous
                    } else {
                        Stop::Boundary(exit.to, exit.crossing)
                    });
                    return true;
                }
            }
            w.place = place;
        }
        // No loop leaves the cell: its walls, base and surface are streamlines of the bulk, and
        // no species' flux crosses them. A step across a boundary of the wave may end outside
        // it, in a formula continued past its region, and is located back inside (above); one
        // that stays in its formula and ends outside by more than a thousand times the
        // tolerance on the coordinate is the run's failure (seen: plain dopri5 at rtol 1e-4,
        // small grains 1e-3 left of C at 30:70, out through the boundary, then `step-underflow`
        // with no work counted).
        if let Some((atol, rtol)) = w.reach {
            let f = &self.rhs.frame;
            let width = self.rhs.tracer.cell().width;
            let (uy, uz) = f.units();
            let out = |a: f64, unit: f64, c: f64, span: f64| {
                let m = 1e3 * (atol + rtol * a.abs()) * unit;
                c < -m || c > span + m
            };
            if out(s[0], uy, f.cell_y(width, s[0]), width) || out(s[1], uz, f.cell_z(s[1]), 1.0) {
                w.stop = Some(Stop::LeftCell);
                return true;
            }
        }
        if ends {
            w.stop = Some(Stop::LoopEnd);
            return true;
        }
        w.side = side;
        if let Some(m) = w.marks.as_mut() {
            let mut f = State::<N>::zeros();
            self.rhs.eval(s, &mut f);
            let f0 = m.f_last;
            m.between(&frame, cell.width, (w.prev_t, &w.prev, &f0), (t, s, &f));
            m.f_last = f;
        }
        if let Some(next) = frame.next(cell.width, s) {
            w.stop = Some(Stop::Reframe(next));
            return true;
        }
        false
    }
}
