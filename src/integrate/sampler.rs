//! Fixed-interval samples of a run, from the method's own continuous output.
//!
//! A run ([`super::run`]) records where each of its pieces starts: the time, the state and the
//! frozen formula, which holds up to the next piece. Samples are made afterwards, piece by
//! piece: a piece is re-integrated from its first sample time with the crate's dense output
//! (the 7th-order interpolant of Dop853, the 4th-order one of Dopri5), which costs three more
//! right-hand sides a step and none per sample. Only the stretch from a piece's start to its
//! first sample time is one partial step. Runs that must resume later (a recording written a
//! block of time at a time) resume from their last sample, on the grid.
//!
//! rk4 has no continuous output: its samples come from its own fixed steps, each sample
//! interval taken in whole steps of at most the step size.
//!
//! A run that made its samples in its own pass ([`super::trace_sampled`]) hands them out
//! through the same [`Sampler`], which then integrates nothing ([`Sampler::held`]).

use super::frame::Frame;
use super::outcome::{Stats, Status};
use super::rhs::Rhs;
use super::settings::Settings;
use super::stepper::{Span, drive, drive_dense};
use super::{Piece, State};
use crate::tracer::Tracer;

/// Index of the last sample time `k·dt` that is not past `t_end` (by more than a rounding,
/// relative: `t_end = 1, dt = 1/3` has samples 0..=3, `dt = 0.33333333334` 0..=2).
pub fn last_sample(t_end: f64, dt: f64) -> usize {
    (t_end / dt * (1.0 + 1e-12)).floor() as usize
}

/// Whether a dense run's output at `x` is sample `k` (every `dt`), to be taken: on the grid to a
/// rounding (the crate steps its output times by repeated addition), and not the run's end
/// `to`, which ode_solvers 0.6.2 pushes as soon as its next output time comes within rounding
/// of it, from the step *before* the end: an extrapolation (seen off by up to 1e10). That
/// sample comes from a partial step, or from the step's end, instead.
pub(super) fn dense_sample(x: f64, k: usize, dt: f64, to: f64) -> bool {
    (x - k as f64 * dt).abs() <= 1e-9 * dt && x < to - 0.5 * dt
}

/// Samples a dense run makes at most before the next starts afresh from the last of them.
pub(super) const DENSE_RUN: usize = 256;

/// Samples a run made in its own pass, with its continuous output (see [`super::trace`]): at
/// `t = k·dt` from `k = 0`, in cell coordinates, as far as they reached, and why they stopped
/// short of the run's end if they did.
#[derive(Debug, Clone)]
pub(crate) struct Stored<const N: usize> {
    pub dt: f64,
    pub states: Vec<State<N>>,
    pub failed: Option<Status>,
}

/// Samples of one finished run at `t = k·dt`, made on demand in time order.
pub struct Sampler<'a, const N: usize> {
    tracer: &'a Tracer,
    settings: &'a Settings,
    dt: f64,
    pieces: Vec<Piece<N>>,
    /// Where the run ended: no sample lies past it.
    end: f64,
    /// The piece in use, and the last state reached in it.
    piece: usize,
    t: f64,
    state: State<N>,
    /// Index of the next grid time to fill.
    next: usize,
    stats: Stats,
    failed: Option<Status>,
    /// Samples the run made itself, handed out instead of integrating again.
    stored: Option<Stored<N>>,
}

impl<'a, const N: usize> Sampler<'a, N> {
    pub(super) fn new(
        tracer: &'a Tracer,
        settings: &'a Settings,
        dt: f64,
        pieces: Vec<Piece<N>>,
        end: f64,
    ) -> Self {
        let (t, state) = pieces
            .first()
            .map_or((0.0, State::<N>::zeros()), |p| (p.t, p.state));
        Sampler {
            tracer,
            settings,
            dt,
            pieces,
            end,
            piece: 0,
            t,
            state,
            next: 0,
            stats: Stats::default(),
            failed: None,
            stored: None,
        }
    }

    /// A sampler of one piece from sample `next` on, to `end`: the stretch of a run that its
    /// own pass could not sample ([`super::pass::OnePass::sample_cut_step`]).
    pub(super) fn tail(
        tracer: &'a Tracer,
        settings: &'a Settings,
        dt: f64,
        piece: Piece<N>,
        next: usize,
        end: f64,
    ) -> Self {
        let mut s = Sampler::new(tracer, settings, dt, vec![piece], end);
        s.next = next;
        s
    }

    /// A sampler that hands out the samples `stored` (made every `dt`) of a run that ended at
    /// `end`, and integrates nothing.
    pub(super) fn stored(
        tracer: &'a Tracer,
        settings: &'a Settings,
        stored: Stored<N>,
        end: f64,
    ) -> Self {
        let mut s = Sampler::new(tracer, settings, stored.dt, Vec::new(), end);
        s.stored = Some(stored);
        s
    }

    /// Whether the samples are the run's own, held ([`Sampler::held`]).
    pub fn holds(&self) -> bool {
        self.stored.is_some()
    }

    /// [`Sampler::until`] for a sampler that [holds](Sampler::holds) its samples: the next of
    /// them up to `k_last`, lent rather than copied (none from one that does not hold them).
    pub fn held(&mut self, k_last: usize) -> (&[State<N>], Result<(), Status>) {
        let Some(st) = &self.stored else {
            return (&[], Ok(()));
        };
        if let Some(s) = self.failed {
            return (&[], Err(s));
        }
        let end = k_last.saturating_add(1).min(st.states.len());
        let from = self.next.min(end);
        self.next = self.next.max(end);
        let r = match st.failed {
            Some(f) if k_last >= self.next => {
                self.failed = Some(f);
                Err(f)
            }
            _ => Ok(()),
        };
        let st = self
            .stored
            .as_ref()
            .map_or(&[][..], |s| &s.states[from..end]);
        (st, r)
    }

    /// Index of the next sample to be made.
    pub fn next(&self) -> usize {
        self.next
    }

    /// The work the samples cost so far (on top of the run's own).
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The grid index of the last sample the run reaches.
    pub fn last_index(&self) -> usize {
        last_sample(self.end, self.dt)
    }

    fn cell_state(&self, s: State<N>) -> State<N> {
        self.pieces[self.piece]
            .frame
            .cell_state(self.tracer.cell().width, &s)
    }

    /// `s` in cell coordinates, if it lies in the cell (`0 <= y <= W`, `0 <= z <= 1`, within
    /// rounding) and is finite.
    fn checked(&self, s: State<N>) -> Result<State<N>, Status> {
        let c = self.cell_state(s);
        let inside = c.iter().all(|v| v.is_finite())
            && crate::flow::in_cell(c[0], c[1], self.tracer.cell().width);
        if inside { Ok(c) } else { Err(Status::LeftCell) }
    }

    fn rhs(&self) -> Rhs<'a> {
        Rhs {
            tracer: self.tracer,
            frozen: self.pieces[self.piece].frozen,
            frame: self.pieces[self.piece].frame,
        }
    }

    /// One drive of the method from the present state to `to` (`to - t` at most one sample
    /// interval for rk4, or from a piece's start to its first sample time).
    fn step_to(&mut self, to: f64) -> Result<State<N>, Status> {
        let h = to - self.t;
        // A stretch of a rounding (a crossing located a few ulps before a sample time) moves
        // the state by less than the rounding itself.
        if h <= 1e-12 * self.dt {
            return Ok(self.state);
        }
        let cap = self.pieces[self.piece].h_max;
        let (mut t, mut state) = (self.t, self.state);
        // A fixed-step drive stops short of `to` by less than a step, which the next one takes.
        while t < to {
            let h = to - t;
            let span = Span {
                from: t,
                to,
                first: h.min(cap),
                max: self.settings.max_step(h.min(cap)),
            };
            let d = drive(
                self.settings.method.info().scheme,
                self.rhs(),
                span,
                state,
                self.settings,
                self.settings.max_steps.min(u32::MAX as u64) as u32,
                false,
            );
            match d.result {
                Ok(s) => self.stats += s,
                Err(e) => {
                    self.stats.rhs_evals += d.evals;
                    return Err(e);
                }
            }
            let (tl, sl) = d.last.ok_or(Status::StepUnderflow)?;
            if !sl.iter().all(|v| v.is_finite()) || tl <= t {
                return Err(Status::StepUnderflow);
            }
            (t, state) = (tl, sl);
        }
        Ok(state)
    }

    /// Appends the samples up to grid index `k_last` (or the run's end, if sooner) to `out`,
    /// in cell coordinates. A failure stops the samples where it happened, for good.
    pub fn until(&mut self, k_last: usize, out: &mut Vec<State<N>>) -> Result<(), Status> {
        if let Some(s) = self.failed {
            return Err(s);
        }
        if self.holds() {
            let (held, r) = self.held(k_last);
            out.extend_from_slice(held);
            return r;
        }
        let r = self.fill(k_last.min(self.last_index()), out);
        if let Err(s) = r {
            self.failed = Some(s);
        }
        r
    }

    fn fill(&mut self, k_last: usize, out: &mut Vec<State<N>>) -> Result<(), Status> {
        if self.pieces.is_empty() {
            return Ok(());
        }
        let dt = self.dt;
        let scheme = self.settings.method.info().scheme;
        while self.next <= k_last {
            let t_k = self.next as f64 * dt;
            let piece_end = self.pieces.get(self.piece + 1).map_or(self.end, |p| p.t);
            if t_k > piece_end && self.piece + 1 < self.pieces.len() {
                self.piece += 1;
                self.t = self.pieces[self.piece].t;
                self.state = self.pieces[self.piece].state;
                continue;
            }
            // Onto the grid: the piece's start to its first sample, or a sample the continuous
            // output left out at a piece's end.
            if self.t < t_k {
                self.state = self.step_to(t_k)?;
                self.t = t_k;
            }
            out.push(self.checked(self.state)?);
            self.next += 1;
            // The rest of the piece (or of the block) from this sample on.
            // Dense runs of at most DENSE_RUN samples: the crate steps its output times by
            // repeated addition, which drifts off the grid over long runs.
            let to = piece_end
                .min(k_last as f64 * dt)
                .min((self.next + DENSE_RUN) as f64 * dt);
            // Nothing to integrate (a piece that ends a rounding after this sample): the next
            // piece, or the next block, takes over.
            if self.next > k_last || to - self.t <= 1e-12 * dt {
                continue;
            }
            let h_max = self.settings.max_step(self.pieces[self.piece].h_max);
            match drive_dense(
                scheme,
                self.rhs(),
                self.t,
                to,
                h_max,
                self.state,
                self.settings,
                dt,
            ) {
                Some(r) => {
                    let (points, stats) = r?;
                    self.stats += stats;
                    // The next grid time, to a rounding and short of the run's end
                    // ([`dense_sample`]); `round` would be a libm call a sample.
                    for (x, s) in points {
                        if dense_sample(x, self.next, dt, to) && self.next <= k_last && x > self.t {
                            if !s.iter().all(|v| v.is_finite()) {
                                return Err(Status::StepUnderflow);
                            }
                            out.push(self.checked(s)?);
                            self.next += 1;
                            self.t = x;
                            self.state = s;
                        }
                    }
                }
                None => {
                    // rk4: each sample interval in the method's own steps.
                    while self.next <= k_last {
                        let t_k = self.next as f64 * dt;
                        if t_k > to * (1.0 + 1e-15) {
                            break;
                        }
                        self.state = self.step_to(t_k)?;
                        self.t = t_k;
                        out.push(self.checked(self.state)?);
                        self.next += 1;
                    }
                }
            }
        }
        Ok(())
    }
}

/// States at `t = j·every` made during a run, by cubic Hermite interpolation between the ends
/// of its accepted steps (the states and their velocities under the step's frozen formula).
/// Fourth order: on these paths (steps of about 0.1) within about 1e-6 of the run, enough for
/// a surface to look at, and one right-hand side a step. Samples that must be as exact as the
/// run come from [`Sampler`].
#[derive(Debug, Clone)]
pub(crate) struct Marks<const N: usize> {
    pub every: f64,
    /// Index of the next mark to make.
    pub next: usize,
    /// The marks so far, in cell coordinates.
    pub out: Vec<State<N>>,
    /// Velocity at the last accepted state, under the formula in use.
    pub f_last: State<N>,
}

impl<const N: usize> Marks<N> {
    /// Marks from `start`, given in cell coordinates.
    pub fn new(every: f64, start: State<N>) -> Self {
        Marks {
            every,
            next: 1,
            out: vec![start],
            f_last: State::<N>::zeros(),
        }
    }

    /// Makes every mark in `(t0, t1]` from the states and velocities at both ends, all in the
    /// units of `frame`.
    pub fn between(
        &mut self,
        frame: &Frame,
        width: f64,
        (t0, s0, f0): (f64, &State<N>, &State<N>),
        (t1, s1, f1): (f64, &State<N>, &State<N>),
    ) {
        let h = t1 - t0;
        loop {
            let t = self.next as f64 * self.every;
            if t > t1 || h <= 0.0 {
                return;
            }
            let th = ((t - t0) / h).clamp(0.0, 1.0);
            let (a, b) = (1.0 - th, th);
            let h00 = (1.0 + 2.0 * b) * a * a;
            let h10 = b * a * a;
            let h01 = b * b * (3.0 - 2.0 * b);
            let h11 = -b * b * a;
            let mark = s0 * h00 + f0 * (h10 * h) + s1 * h01 + f1 * (h11 * h);
            self.out.push(frame.cell_state(width, &mark));
            self.next += 1;
        }
    }
}
