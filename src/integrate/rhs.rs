//! The right-hand side `d(η, ζ[, x])/dt` of (7.1), (7.2) and (7.4) as an `ode_solvers` system.

use crate::flow::bagnold;
use crate::tracer::Tracer;
use crate::wave::Region;
use ode_solvers::SVector;
use ode_solvers::dop_shared::System;

/// A tracer's velocity with a frozen concentration formula (or the true one, for `None`).
#[derive(Clone, Copy)]
pub(super) struct Rhs<'a> {
    pub tracer: &'a Tracer,
    pub frozen: Option<Region>,
    /// `η` of the state's origin (see [`super::origin`]): the state holds `η - origin`.
    pub origin: f64,
}

impl Rhs<'_> {
    #[inline]
    pub fn eval<const N: usize>(&self, s: &SVector<f64, N>, d: &mut SVector<f64, N>) {
        let (vy, vz) = self
            .tracer
            .velocity_centred(self.frozen, self.origin + s[0], s[1]);
        d[0] = vy;
        d[1] = vz;
        if N == 3 {
            // (7.4)
            d[2] = bagnold(0.5 + s[1]);
        }
    }
}

impl<const N: usize> System<f64, SVector<f64, N>> for Rhs<'_> {
    fn system(&self, _t: f64, s: &SVector<f64, N>, d: &mut SVector<f64, N>) {
        self.eval(s, d);
    }
}
