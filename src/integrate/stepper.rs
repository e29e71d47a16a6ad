//! One driver over the `ode_solvers` schemes: fixed-step and adaptive methods are run through the
//! same call, from one point to another with a first and a largest step.
//!
//! Every system handed to the crate must be autonomous (the right-hand side never reads the
//! independent variable): `Dop853` in ode_solvers 0.6.2 has wrong nodes `c12`, `c13` (upstream
//! PR #42) that only show on non-autonomous systems.

use super::method::Scheme;
use super::outcome::{Stats, Status};
use super::settings::Settings;
use ode_solvers::dop_shared::{OutputType, SolverResult, System};
use ode_solvers::{Dop853, Dopri5, Rk4, SVector};

/// The crate's own step-controller parameters of an adaptive scheme: `(beta, fac_min, fac_max)`.
fn controller(scheme: Scheme) -> (f64, f64, f64) {
    match scheme {
        Scheme::Dopri5 => (0.04, 0.2, 10.0),
        Scheme::Dop853 => (0.0, 0.333, 6.0),
        Scheme::Rk4 => (0.0, 1.0, 1.0),
    }
}

/// One adaptive run of `$solver` over `(from, to, dx)`, with the settings' tolerances, the
/// scheme's own controller, steps `(h_max, first h, n_max)` and output type `$out`: the solver
/// (for its outputs) and what `integrate` returned.
macro_rules! adaptive {
    ($solver:ident, $scheme:expr, $f:expr, ($from:expr, $to:expr, $dx:expr), $y0:expr, $settings:expr, ($h_max:expr, $h:expr, $n_max:expr), $out:expr) => {{
        let (beta, fac_min, fac_max) = controller($scheme);
        let mut s = $solver::from_param(
            $f,
            $from,
            $to,
            $dx,
            $y0,
            $settings.rtol,
            $settings.atol,
            0.9,
            beta,
            fac_min,
            fac_max,
            $h_max,
            $h,
            $n_max,
            1000,
            $out,
        );
        let r = s.integrate();
        (s, r)
    }};
}

/// Where a drive runs and how large its steps may be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    pub from: f64,
    pub to: f64,
    /// The first step of an adaptive scheme (0 lets the crate choose).
    pub first: f64,
    /// The largest step; a fixed-step scheme takes whole steps of this size and one shorter last
    /// one, never passing `to`.
    pub max: f64,
}

/// What one drive gives back: its statistics, its accepted outputs (when asked for) and its
/// last output.
pub struct Driven<const D: usize> {
    pub result: Result<Stats, Status>,
    pub points: Vec<(f64, SVector<f64, D>)>,
    pub last: Option<(f64, SVector<f64, D>)>,
    /// The right-hand sides the drive evaluated, counted as they are made: ode_solvers reports
    /// no statistics for a drive that fails, whose work would otherwise go uncounted.
    pub evals: u64,
    /// A dense drive lost a step's end ([`drive_dense_watched`]); never for the others.
    pub lost: bool,
    /// A dense drive's outputs, as the crate made them (not copied: a pass makes millions).
    pub dense: Option<SolverResult<f64, SVector<f64, D>>>,
}

/// A system whose right-hand sides are counted ([`Driven::evals`]).
struct Counted<'a, F> {
    f: F,
    evals: &'a std::cell::Cell<u64>,
}

impl<const D: usize, F: System<f64, SVector<f64, D>>> System<f64, SVector<f64, D>>
    for Counted<'_, F>
{
    fn system(&self, x: f64, y: &SVector<f64, D>, dy: &mut SVector<f64, D>) {
        self.evals.set(self.evals.get() + 1);
        self.f.system(x, y, dy);
    }

    fn solout(&mut self, x: f64, y: &SVector<f64, D>, dy: &SVector<f64, D>) -> bool {
        self.f.solout(x, y, dy)
    }
}

/// The last calls of a dense drive's right-hand side, in a ring: a step's end is among them
/// when `solout` is called ([`drive_dense_watched`]).
struct Recent<const D: usize> {
    calls: [(f64, SVector<f64, D>); RECENT_CALLS],
    next: usize,
}

/// Dop853 makes the three stages of its interpolant between the end of a step and `solout`.
const RECENT_CALLS: usize = 4;

/// A counted system whose `solout` is handed the step's end, read back from the right-hand
/// sides, instead of the crate's last dense output; `lost` is set (and the drive stopped) when
/// a step's end is not found among them.
struct StepEnds<'a, F, const D: usize> {
    f: F,
    evals: &'a std::cell::Cell<u64>,
    recent: std::cell::RefCell<Recent<D>>,
    lost: &'a std::cell::Cell<bool>,
}

impl<const D: usize, F: System<f64, SVector<f64, D>>> System<f64, SVector<f64, D>>
    for StepEnds<'_, F, D>
{
    fn system(&self, x: f64, y: &SVector<f64, D>, dy: &mut SVector<f64, D>) {
        self.evals.set(self.evals.get() + 1);
        self.f.system(x, y, dy);
        let mut r = self.recent.borrow_mut();
        let i = r.next;
        r.calls[i] = (x, *y);
        r.next = (i + 1) % RECENT_CALLS;
    }

    fn solout(&mut self, x: f64, _dense: &SVector<f64, D>, dy: &SVector<f64, D>) -> bool {
        let end = {
            let r = self.recent.borrow();
            (1..=RECENT_CALLS)
                .map(|j| r.calls[(r.next + RECENT_CALLS - j) % RECENT_CALLS])
                .find(|c| c.0 == x)
        };
        match end {
            Some((_, y)) => self.f.solout(x, &y, dy),
            None => {
                self.lost.set(true);
                true
            }
        }
    }
}

/// [`drive`] by Dop853 with its continuous output (7th order) every `dx` from `span.from`, in
/// [`Driven::points`], while `f` still watches the end of every step.
///
/// In dense mode ode_solvers 0.6.2 hands `solout` the last dense output in place of the step's
/// end. Its Dop853 evaluates the right-hand side at the end of every accepted step (the first
/// stage of the next, at `x + h`, the very time `solout` is then given) and then only the
/// three stages of the interpolant before `solout`: the end is read back from those calls,
/// bit for bit the state the sparse drive hands over. Dopri5 calls `solout` at output times
/// too, and is not driven so. A step whose end is not found stops the drive with
/// [`Driven::lost`] set, its watch left at the last step it was given (never seen; tested
/// against the sparse drive's steps).
pub fn drive_dense_watched<const D: usize, F: System<f64, SVector<f64, D>>>(
    f: F,
    span: Span,
    y0: SVector<f64, D>,
    settings: &Settings,
    n_max: u32,
    dx: f64,
) -> Driven<D> {
    let evals = std::cell::Cell::new(0);
    let lost = std::cell::Cell::new(false);
    let f = StepEnds {
        f,
        evals: &evals,
        recent: std::cell::RefCell::new(Recent {
            calls: [(f64::NAN, SVector::<f64, D>::zeros()); RECENT_CALLS],
            next: 0,
        }),
        lost: &lost,
    };
    let (s, r) = adaptive!(
        Dop853,
        Scheme::Dop853,
        f,
        (span.from, span.to, dx),
        y0,
        settings,
        (span.max, span.first, n_max),
        OutputType::Dense
    );
    Driven {
        result: r.map(Stats::from).map_err(|e| Status::of(&e)),
        points: Vec::new(),
        last: None,
        evals: evals.get(),
        lost: lost.get(),
        dense: Some(s.into()),
    }
}

/// Fixed-step runs are cut into chunks of at most this many steps: the crate preallocates its
/// output for the whole run.
const RK4_CHUNK: f64 = 4096.0;

/// Runs `f` over `span` from `y0`. An adaptive scheme uses the crate's own default step
/// controller; `solout` may stop either early. `keep` keeps every accepted output.
pub fn drive<const D: usize, F: System<f64, SVector<f64, D>>>(
    scheme: Scheme,
    f: F,
    span: Span,
    y0: SVector<f64, D>,
    settings: &Settings,
    n_max: u32,
    keep: bool,
) -> Driven<D> {
    let Span {
        from: x0,
        to: x1,
        first: h,
        max: h_max,
    } = span;
    let evals = std::cell::Cell::new(0);
    let f = Counted { f, evals: &evals };
    macro_rules! finish {
        ($s:expr, $result:expr) => {{
            let result = $result.map(Stats::from).map_err(|e| Status::of(&e));
            let points = if keep {
                $s.x_out()
                    .iter()
                    .copied()
                    .zip($s.y_out().iter().copied())
                    .collect()
            } else {
                Vec::new()
            };
            Driven {
                result,
                points,
                last: $s.x_out().last().copied().zip($s.y_out().last().copied()),
                evals: evals.get(),
                lost: false,
                dense: None,
            }
        }};
    }
    match scheme {
        Scheme::Dopri5 => {
            let (s, r) = adaptive!(
                Dopri5,
                scheme,
                f,
                (x0, x1, 0.0),
                y0,
                settings,
                (h_max, h, n_max),
                OutputType::Sparse
            );
            finish!(s, r)
        }
        Scheme::Dop853 => {
            let (s, r) = adaptive!(
                Dop853,
                scheme,
                f,
                (x0, x1, 0.0),
                y0,
                settings,
                (h_max, h, n_max),
                OutputType::Sparse
            );
            finish!(s, r)
        }
        Scheme::Rk4 => {
            // Whole steps of `h_max` up to the chunk size, ending at `to` when they reach it
            // (the crate rounds its step count up, so it is never handed an end a rounding
            // past a whole number of steps); what is left at the end is one shorter step.
            let dist = x1 - x0;
            let h = h_max.abs().copysign(dist);
            let whole = (dist / h * (1.0 + 1e-12)).floor().min(RK4_CHUNK);
            let (end, n) = if whole < 1.0 {
                (x1, 1.0)
            } else if whole * h.abs() >= dist.abs() {
                (x1, whole)
            } else {
                (x0 + whole * h, whole)
            };
            // The crate takes ceil((end - x0)/h) steps: choose h so that this is exactly n,
            // or the last step would carry the run past `end`.
            let mut h = (end - x0) / n;
            while ((end - x0) / h).ceil() > n {
                h *= 1.0 + f64::EPSILON;
            }
            let mut s = Rk4::new(f, x0, y0, end, h);
            let r = s.integrate();
            finish!(s, r)
        }
    }
}

/// Continuous output at `from + j·dx`, and the work it cost.
pub type Dense<const D: usize> = (Vec<(f64, SVector<f64, D>)>, Stats);

/// Runs `f` from `from` to `to` with an adaptive scheme's own continuous output, sampled every
/// `dx` from `from` (7th order for Dop853, 4th for Dopri5): the outputs at `from + j·dx` and
/// at `to` when it falls on that grid, in order, with the work they cost. A fixed-step scheme
/// has no continuous output and gives `None`.
///
/// In dense mode ode_solvers 0.6.2 hands `solout` the last *dense* output instead of the step's
/// end, so `f` must not watch the steps: only plain right-hand sides go through here.
#[allow(clippy::too_many_arguments)]
pub fn drive_dense<const D: usize, F: System<f64, SVector<f64, D>>>(
    scheme: Scheme,
    f: F,
    from: f64,
    to: f64,
    h_max: f64,
    y0: SVector<f64, D>,
    settings: &Settings,
    dx: f64,
) -> Option<Result<Dense<D>, Status>> {
    let n_max = settings.max_steps.min(u32::MAX as u64) as u32;
    macro_rules! dense {
        ($solver:ident) => {{
            let (s, r) = adaptive!(
                $solver,
                scheme,
                f,
                (from, to, dx),
                y0,
                settings,
                (h_max, 0.0, n_max),
                OutputType::Dense
            );
            Some(match r {
                Ok(st) => Ok((
                    s.x_out()
                        .iter()
                        .copied()
                        .zip(s.y_out().iter().copied())
                        .collect(),
                    Stats::from(st),
                )),
                Err(e) => Err(Status::of(&e)),
            })
        }};
    }
    match scheme {
        Scheme::Dopri5 => dense!(Dopri5),
        Scheme::Dop853 => dense!(Dop853),
        Scheme::Rk4 => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pendulum (autonomous, nonlinear, so that steps vary) whose `solout` keeps every step's
    /// end and stops at a chosen one.
    struct Pendulum {
        ends: Vec<(f64, SVector<f64, 2>)>,
        stop_after: usize,
    }

    impl System<f64, SVector<f64, 2>> for &mut Pendulum {
        fn system(&self, _: f64, y: &SVector<f64, 2>, dy: &mut SVector<f64, 2>) {
            dy[0] = y[1];
            dy[1] = -3.0 * y[0].sin();
        }
        fn solout(&mut self, x: f64, y: &SVector<f64, 2>, _: &SVector<f64, 2>) -> bool {
            self.ends.push((x, *y));
            self.ends.len() >= self.stop_after
        }
    }

    /// The dense drive hands its watch the very step ends (bit for bit) that the plain drive
    /// hands over, with the continuous output of `drive_dense`, also when the watch stops it.
    /// It fails if ode_solvers changes what it evaluates between a step's end and `solout`.
    #[test]
    fn a_dense_drive_watches_the_plain_drives_step_ends() {
        let settings = Settings {
            rtol: 1e-10,
            atol: 1e-12,
            ..Settings::default()
        };
        let y0 = SVector::<f64, 2>::new(2.5, 0.0);
        let span = Span {
            from: 0.3,
            to: 40.0,
            first: 0.0,
            max: 0.7,
        };
        for stop_after in [usize::MAX, 17] {
            let mut plain = Pendulum {
                ends: Vec::new(),
                stop_after,
            };
            let p = drive(
                Scheme::Dop853,
                &mut plain,
                span,
                y0,
                &settings,
                100_000,
                true,
            );
            let mut dense = Pendulum {
                ends: Vec::new(),
                stop_after,
            };
            let d = drive_dense_watched(&mut dense, span, y0, &settings, 100_000, 0.05);
            assert!(!d.lost && p.result.is_ok() && d.result.is_ok());
            assert!(plain.ends.len() > 100 || stop_after == 17);
            assert_eq!(plain.ends, dense.ends);
            // The plain drive's outputs are its step ends too (after the start).
            assert_eq!(&p.points[1..], &plain.ends[..]);
            // The continuous output is the crate's own, from the same steps.
            let to = if stop_after == 17 {
                plain.ends[16].0
            } else {
                span.to
            };
            let mut third = Pendulum {
                ends: Vec::new(),
                stop_after: usize::MAX,
            };
            let (out, _) = drive_dense(
                Scheme::Dop853,
                &mut third,
                span.from,
                to,
                span.max,
                y0,
                &settings,
                0.05,
            )
            .unwrap()
            .unwrap();
            let dense_out = d.dense.unwrap();
            let (xs, ys) = dense_out.get();
            let n = xs.iter().filter(|&&x| x < to - 0.025).count();
            assert!(n > 10);
            // To an ulp or two: the two instantiations of the crate's interpolant were seen to
            // round differently (1 ulp), from the same steps; another interpolant would be
            // 1e-10 off.
            if stop_after == usize::MAX {
                let steps = |p: &Pendulum| p.ends.iter().map(|e| e.0).collect::<Vec<_>>();
                assert_eq!(steps(&third), steps(&plain));
            }
            for (j, (x, y)) in xs.iter().zip(ys).take(n).enumerate() {
                assert_eq!(*x, out[j].0, "output {j}");
                let e = (y - out[j].1).amax();
                assert!(e <= 4.0 * f64::EPSILON * y.amax(), "output {j}: {e:e}");
            }
        }
    }
}
