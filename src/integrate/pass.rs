//! Samples at `t = k·dt` made by a run in its own pass ([`super::trace_sampled`]), so that no
//! piece is integrated a second time for them ([`super::Sampler`]).
//!
//! Each stretch from a sample time to at most [`DENSE_RUN`] samples on is driven with Dop853's
//! continuous output every `dt` ([`super::stepper::drive_dense_watched`]); a run that leaves
//! the grid at a located crossing is driven plainly to the next sample time, and the samples
//! inside the step that the crossing cut are made as a second integration makes them
//! ([`OnePass::sample_cut_step`]).

use super::frame::Frame;
use super::outcome::{Stats, Status};
use super::sampler::{DENSE_RUN, Sampler, Stored, dense_sample, last_sample};
use super::settings::Settings;
use super::{Piece, State};
use crate::tracer::Tracer;

/// The samples a run makes in its pass, and how far it has got.
pub(super) struct OnePass<const N: usize> {
    dt: f64,
    /// Index of the next sample, and of the last that the run's end time allows.
    next: usize,
    last: usize,
    /// The samples so far, in cell coordinates.
    states: Vec<State<N>>,
    /// A sample out of the cell (or not finite) ends them, as it ends a sampler's.
    failed: Option<Status>,
    /// Lost: a step's end that the dense drive did not give back, or a sample time the
    /// crate's output times (stepped by repeated addition) missed by more than a rounding. The
    /// run's pieces then make the samples afterwards.
    lost: bool,
}

impl<const N: usize> OnePass<N> {
    /// No samples yet of a run to `t_end`, every `dt`.
    pub(super) fn new(dt: f64, t_end: f64) -> Self {
        let last = last_sample(t_end, dt);
        OnePass {
            dt,
            next: 0,
            last,
            states: Vec::with_capacity(last.saturating_add(1).min(1 << 24)),
            failed: None,
            lost: false,
        }
    }

    /// Whether the pass still makes samples: not once they failed, ended, or were lost.
    pub(super) fn active(&self) -> bool {
        !self.lost && self.failed.is_none() && self.next <= self.last
    }

    fn grid(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    /// How far from a sample time `t_k` a run may stand and be at it: a rounding of either,
    /// and at the run's end the slack of [`last_sample`].
    fn slack(&self, t_k: f64, at_end: bool) -> f64 {
        1e-12 * self.dt + 4.0 * f64::EPSILON * t_k.abs() + if at_end { 1e-12 * t_k } else { 0.0 }
    }

    /// The next sample, `cell` in cell coordinates.
    fn push(&mut self, cell: State<N>, width: f64) {
        if cell.iter().all(|v| v.is_finite()) && crate::flow::in_cell(cell[0], cell[1], width) {
            self.states.push(cell);
            self.next += 1;
        } else {
            self.failed = Some(Status::LeftCell);
        }
    }

    /// Takes the run's `state` (measured in `frame`) at `t` if `t` is the next sample time
    /// (`at_end`: at the run's end time); a run found past one it did not take has lost its
    /// samples (never seen).
    pub(super) fn take(
        &mut self,
        t: f64,
        (frame, state): (&Frame, &State<N>),
        width: f64,
        at_end: bool,
    ) {
        let t_k = self.grid(self.next);
        let off = t_k - t;
        if off.abs() <= self.slack(t_k, at_end) {
            self.push(frame.cell_state(width, state), width);
        } else if off < 0.0 {
            self.lost = true;
        }
    }

    /// Where a drive from `t` ends and the spacing of its continuous output: from a sample
    /// time, a dense run; off the grid, a plain drive to the next sample time; never past
    /// `t_end`.
    pub(super) fn stretch(&self, t: f64, t_end: f64) -> (f64, Option<f64>) {
        let on_grid = self.next > 0 && {
            let t_k = self.grid(self.next - 1);
            (t_k - t).abs() <= self.slack(t_k, false)
        };
        if on_grid {
            let to = self.grid((self.next - 1 + DENSE_RUN).min(self.last));
            (to.min(t_end), Some(self.dt))
        } else {
            (self.grid(self.next).min(t_end), None)
        }
    }

    /// Takes the samples of a dense drive `(xs, ss)`, measured in `frame`, that ended at `to`
    /// (or before, stopped): those at sample times up to `until`, where the run goes on from
    /// or where a crossing's step began ([`dense_sample`]: the crate's output at the drive's
    /// end is left out; that sample is taken from the step's end by the next drive).
    pub(super) fn collect(
        &mut self,
        (xs, ss): (&[f64], &[State<N>]),
        (frame, width): (&Frame, f64),
        to: f64,
        lost: bool,
        until: f64,
    ) {
        self.lost |= lost;
        for (x, s) in xs.iter().zip(ss) {
            if !self.active() {
                break;
            }
            if dense_sample(*x, self.next, self.dt, to) && *x <= until {
                self.push(frame.cell_state(width, s), width);
            }
        }
        if self.active() && self.grid(self.next) < until.min(to - 0.5 * self.dt) - 1e-9 * self.dt {
            self.lost = true;
        }
    }

    /// The samples between the start of the step that a located crossing cut (`piece`, frozen
    /// in the formula it left) and the crossing `at`, made as a second integration makes them,
    /// and their work: that step's own interpolant is built from stages past the crossing, in
    /// the formula continued beyond its region, which is clamped there (the downslope speed
    /// outside the cell, `φ` in a fan). Found by two adversarial rounds: `x` of large grains
    /// beside the surface up to 7e-7 off where `y` and `z` held, from fans and from stages out
    /// of the cell; re-sampling only those left `y` of large grains leaving a pure region
    /// beside the surface 7 times the second integration's error (1.5e-9 at rtol 1e-9). Every
    /// crossing's step is sampled again: 0.4 M more right-hand sides than those alone, on the
    /// 1,000-tracer scene 7.1 M in all against 8.9 M with every piece integrated twice. A
    /// sample time at the crossing itself is the next drive's.
    pub(super) fn sample_cut_step(
        &mut self,
        (tracer, settings): (&Tracer, &Settings),
        piece: Piece<N>,
        at: f64,
    ) -> Stats {
        if !self.active() {
            return Stats::default();
        }
        let slack = self.slack(at, false);
        let mut k_last = (at / self.dt).floor() as usize;
        while k_last >= self.next && self.grid(k_last) >= at - slack && k_last > 0 {
            k_last -= 1;
        }
        if k_last < self.next || self.grid(k_last) >= at - slack {
            return Stats::default();
        }
        let mut s = Sampler::tail(tracer, settings, self.dt, piece, self.next, at);
        let mut out = Vec::with_capacity(k_last + 1 - self.next);
        let r = s.until(k_last, &mut out);
        self.states.extend_from_slice(&out);
        self.next += out.len();
        match r {
            Err(status) => self.failed = Some(status),
            Ok(()) if self.next != k_last + 1 => self.lost = true,
            Ok(()) => {}
        }
        s.stats()
    }

    /// The samples made, unless they were lost.
    pub(super) fn into_stored(self) -> Option<Stored<N>> {
        (!self.lost).then_some(Stored {
            dt: self.dt,
            states: self.states,
            failed: self.failed,
        })
    }
}
