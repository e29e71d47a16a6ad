//! Fixed-interval samples of a run.
//!
//! The state at a sample time `t_k` comes from an accepted state `(t_i, s_i)` before it: one
//! step of the same method over the remaining time, with the same frozen formula. Its local
//! error is of the method's own order, so samples are as accurate as the steps themselves (the
//! crate exposes no continuous output for Dop853).

use super::outcome::{Stats, Status};
use super::rhs::Rhs;
use super::settings::Settings;
use super::stepper::{Span, drive};
use ode_solvers::SVector;

/// The state at `t_k` from `(t_i, s_i)`, `t_i <= t_k`.
fn partial_step<const N: usize>(
    rhs: Rhs<'_>,
    settings: &Settings,
    t_i: f64,
    s_i: &SVector<f64, N>,
    t_k: f64,
    stats: &mut Stats,
) -> Option<SVector<f64, N>> {
    let h = t_k - t_i;
    if h <= 0.0 {
        return Some(*s_i);
    }
    let span = Span {
        from: t_i,
        to: t_k,
        first: h,
        max: h,
    };
    let d = drive(
        settings.method.info().scheme,
        rhs,
        span,
        *s_i,
        settings,
        1000,
        false,
    );
    *stats += d.result.ok()?;
    d.last
        .map(|l| l.1)
        .filter(|e| e.iter().all(|v| v.is_finite()))
}

/// Samples at `t = 0, dt, 2dt, ...`, in centred coordinates.
pub(super) struct Sampler<const N: usize> {
    pub dt: f64,
    /// Index of the next grid time `k·dt` to fill.
    pub next: usize,
    pub out: Vec<SVector<f64, N>>,
}

impl<const N: usize> Sampler<N> {
    pub fn new(dt: f64) -> Self {
        Sampler {
            dt,
            next: 0,
            out: Vec::new(),
        }
    }

    /// Fills every grid time in `(t_from, t_to]` from the accepted states `points` (time-ordered,
    /// starting at `t_from`, all valid up to `t_to`).
    pub fn fill(
        &mut self,
        rhs: Rhs<'_>,
        settings: &Settings,
        points: &[(f64, SVector<f64, N>)],
        t_to: f64,
        stats: &mut Stats,
    ) -> Result<(), Status> {
        let mut i = 0;
        loop {
            let t_k = self.next as f64 * self.dt;
            if t_k > t_to * (1.0 + 1e-15) {
                return Ok(());
            }
            while i + 1 < points.len() && points[i + 1].0 <= t_k {
                i += 1;
            }
            let (t_i, s_i) = points[i];
            let s = if t_k == t_i {
                s_i
            } else {
                partial_step(rhs, settings, t_i, &s_i, t_k, stats).ok_or(Status::StepUnderflow)?
            };
            self.out.push(s);
            self.next += 1;
        }
    }
}
