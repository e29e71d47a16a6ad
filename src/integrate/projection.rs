//! A region run by a wall kept on the level of its species' flux stream function
//! ([`Tracer::stream_in`]): projected at every crossing it locates (see the README, "Loops by
//! the walls").
//!
//! The species' paths are the level sets of that function in the steady wave, so a path comes
//! back to its pure region on the streamline it left it on ((A20): the small path exits the
//! wave on `ψ_0`; appendix B for large). A loop that starts `d` from a wall runs through the
//! fans at about `d` from their edges, and past the far fan centre (C for small grains) within
//! `~d` of the midline, where `|v| ~ √d`, while the tolerances act on coordinates of order 1.
//! Unprojected, the streamline it came back on was off by about `rtol` itself, `rtol W/d` of its
//! own `ψ`, and the time along the walls, `(4W/π) ln(1/d)`, with it: small grains `1e-8 W` from
//! the wall (Λ = 1.5, 30:70, dop853-regions at rtol 1e-10) came out 3.8e-5 long, all of it in
//! the pure piece after the wave, against appendix A's path at 40 digits
//! (`tests/tools/mp_small_loop.py`). This is a projection onto a first integral of the frozen
//! system (Hairer, Lubich and Wanner, *Geometric Numerical Integration*, IV.4), made once per
//! region entered.

use super::State;
use super::frame::{Frame, in_wall_band};
use super::method::Method;
use crate::tracer::{Species, Tracer};
use crate::wave::Region;

/// Whether a run by `method` from `(y0, 1/2)` is kept on its species' flux stream function: a
/// region method's run of small or large grains from within the walls' frames
/// ([`super::WALL_FRAME_REACH`]) that starts in the species' own pure region. Only there is the level
/// `ψ` itself, held relative to the start's distance: a loop that starts in the wave by a wall
/// circles a fan centre inside the wall band, and the fan formulas' values, good to `ε|ψ_A|`,
/// are coarser than such a loop (large grains `1e-12` beyond `ξ_A = 3.2e-5`, Λ = 0.05, 99:1,
/// stopped on `event-failed` when projected onto them). Runs from farther out than the walls'
/// frames reach are not projected (`rtol W/d` is below `100 rtol` there).
pub fn projects(tracer: &Tracer, method: Method, y0: f64) -> bool {
    let cell = tracer.cell();
    let own = match tracer.species() {
        Species::Small => Region::PureSmall,
        Species::Large => Region::PureLarge,
        Species::Bulk => return false,
    };
    method.uses_regions()
        && tracer.wave().is_some()
        && in_wall_band(&cell, y0)
        && tracer
            .place_at(&cell.point_centred(y0 - 0.5 * cell.width, 0.0))
            .region
            == own
}

/// The level a run from `(y0, 1/2)`, at `start` in `frame`, keeps where it is kept
/// ([`projects`]): its `ψ` (6.5), the species' own pure region's value, as the frame evaluates
/// it from the start's distance to the wall.
pub(super) fn start_level<const N: usize>(
    tracer: &Tracer,
    method: Method,
    y0: f64,
    (frame, start): (&Frame, &State<N>),
) -> Option<f64> {
    projects(tracer, method, y0).then(|| frame.point(&tracer.cell(), start[0], start[1]).flow.psi)
}

/// Moves a located crossing into `region`, `state` in `frame`, onto `level` of the species' flux
/// stream function, by one Newton step along `y` or `z`, whichever the path crosses more
/// steeply (`∇ψ^c = c(-w_c, v)`). In the pure region the function is `ψ` itself, held relative
/// to the start's own distance in the walls' frames; in the wave it is a difference of terms of
/// order 1, good to about `ε|ψ_A|`.
pub(super) fn project<const N: usize>(
    tracer: &Tracer,
    frame: &Frame,
    level: f64,
    region: Region,
    state: &mut State<N>,
) {
    let Some(wave) = tracer.wave() else {
        return;
    };
    let cell = tracer.cell();
    let p = frame.point(&cell, state[0], state[1]);
    let off = tracer.stream_in(region, p.y, p.flow.psi) - level;
    let phi = wave.phi_in(region, p.y, p.flow.psi).clamp(0.0, 1.0);
    let c = match tracer.species() {
        Species::Small => phi,
        _ => 1.0 - phi,
    };
    let (vy, vz) = tracer.velocity_at(Some(region), &p);
    let (uy, uz) = frame.units();
    let (k, slope) = if vz.abs() > vy.abs() {
        (0, -c * vz * uy)
    } else {
        (1, c * vy * uz)
    };
    let moved = state[k] - off / slope;
    if slope != 0.0 && moved.is_finite() {
        state[k] = moved;
    }
}
