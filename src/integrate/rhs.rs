//! The right-hand side of (7.1), (7.2) and (7.4) as an `ode_solvers` system, in the units of
//! the run's frame ([`super::frame`]).

use super::frame::Frame;
use crate::tracer::Tracer;
use crate::wave::Region;
use ode_solvers::SVector;
use ode_solvers::dop_shared::System;

/// A tracer's velocity with a frozen concentration formula (or the true one, for `None`).
#[derive(Clone, Copy)]
pub(super) struct Rhs<'a> {
    pub tracer: &'a Tracer,
    pub frozen: Option<Region>,
    /// Where the state is measured from.
    pub frame: Frame,
}

impl Rhs<'_> {
    #[inline]
    pub fn eval<const N: usize>(&self, s: &SVector<f64, N>, d: &mut SVector<f64, N>) {
        let p = self.frame.point(&self.tracer.cell(), s[0], s[1]);
        let (vy, vz) = self.tracer.velocity_at(self.frozen, &p);
        let (uy, uz) = self.frame.units();
        d[0] = vy / uy;
        d[1] = vz / uz;
        if N == 3 {
            // (7.4)
            d[2] = self.frame.u(s[1]);
        }
    }
}

impl<const N: usize> System<f64, SVector<f64, N>> for Rhs<'_> {
    fn system(&self, _t: f64, s: &SVector<f64, N>, d: &mut SVector<f64, N>) {
        self.eval(s, d);
    }
}
