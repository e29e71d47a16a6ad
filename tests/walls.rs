//! Loops that start next to a side wall, integrated in coordinates measured from the walls
//! (README, "Loops by the walls"), against the closed-form bulk period, which is checked
//! first against two independent forms of it.

use stripes::flow::Cell;
use stripes::integrate::{Method, Settings, Status};
use stripes::loops::{Measure, Solver, exact, measure_checked};
use stripes::reference::{bulk_period, streamline_by_region};
use stripes::tracer::{Species, Tracer};
use stripes::wave::Wave;

const WIDTH: f64 = 1.85;

/// Distances from a wall, as shares of the width.
const DISTANCES: [f64; 11] = [
    1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12,
];

/// Starts `d W` from each wall.
fn wall_starts() -> Vec<f64> {
    DISTANCES
        .iter()
        .flat_map(|d| [d * WIDTH, WIDTH - d * WIDTH])
        .collect()
}

/// `K(m)` as `m → 1` to third order in `k'² = 1 - m` (Abramowitz and Stegun 17.3.26):
/// `K = L + (k'²/4)(L - 1) + (9k'⁴/64)(L - 7/6)`, `L = ln(4/k')`. Its error is `O(k'⁶ L)`,
/// under 1e-16 of `K` for `k'² < 1e-5`.
fn k_near_one(kp2: f64) -> f64 {
    let l = (4.0 / kp2.sqrt()).ln();
    l + kp2 / 4.0 * (l - 1.0) + 9.0 * kp2 * kp2 / 64.0 * (l - 7.0 / 6.0)
}

/// The closed-form bulk period (an AGM) against an asymptotic series next to the walls,
/// against the tanh-sinh quadrature of the streamline's pieces away from them, and against
/// `2√2 W` at the centre.
#[test]
fn the_closed_form_bulk_period_holds_three_ways() {
    let cell = Cell::new(WIDTH);
    for &d in &DISTANCES[4..] {
        for y0 in [d * WIDTH, WIDTH - d * WIDTH] {
            let s0 = cell.s(y0);
            let kp2 = 2.0 * s0 / (1.0 + s0);
            let series = 8.0 * WIDTH / (std::f64::consts::PI * (1.0 + s0).sqrt()) * k_near_one(kp2);
            let t = bulk_period(&cell, y0);
            assert!(
                (t - series).abs() <= 8.0 * f64::EPSILON * t,
                "y0 = {y0}: {t} against the series {series}"
            );
        }
    }
    let wave = Wave::solve(1.5, WIDTH, 0.7).unwrap();
    for y0 in [1e-3 * WIDTH, 0.1, 0.3, 0.6, 1.2, 1.6, WIDTH * (1.0 - 1e-3)] {
        let pieces = streamline_by_region(&wave, y0).unwrap();
        let quadrature: f64 = pieces.iter().map(|(_, p)| p.time).sum();
        let t = bulk_period(&cell, y0);
        assert!(
            (t - quadrature).abs() <= 1e-12 * t,
            "y0 = {y0}: {t} against the quadrature {quadrature}"
        );
    }
    let centre = bulk_period(&cell, 0.5 * WIDTH);
    assert!((centre - 2.0 * 2f64.sqrt() * WIDTH).abs() <= 4.0 * f64::EPSILON * centre);
}

/// Bulk loops from 1e-2 to 1e-12 W from either wall, with every adaptive method, at the
/// defaults and at rtol 1e-12: `ok`, inside their error bar, and right to the tolerance.
#[test]
fn bulk_loops_next_to_either_wall_are_ok_and_right_to_the_tolerance() {
    let tracer = Tracer::new(Species::Bulk, None, Cell::new(WIDTH));
    for method in [
        Method::Dop853Regions,
        Method::Dopri5Regions,
        Method::Dop853,
        Method::Dopri5,
    ] {
        for rtol in [1e-10, 1e-12] {
            let settings = Settings {
                method,
                rtol,
                ..Settings::default()
            };
            for y0 in wall_starts() {
                let truth = exact(&tracer, y0, Measure::Period).period.unwrap();
                let r = measure_checked(&tracer, y0, &Solver::Integrate(settings), Measure::Period);
                let what = format!("{method:?} rtol {rtol}, y0 = {y0}");
                assert_eq!(r.status, Status::Ok, "{what}: {:?}", r.reason);
                let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                let error = (t - truth).abs();
                assert!(error <= bar, "{what}: off by {error:e}, bar {bar:e}");
                assert!(
                    error <= 10.0 * rtol * truth,
                    "{what}: off by {:e} of the period",
                    error / truth
                );
            }
        }
    }
}

/// Small grains next to the left wall and large grains next to the right one pass through the
/// wave. Where the closed form reaches (down to 1e-5 W here) they are `ok` and inside their
/// bar at the defaults. Closer, whatever is `ok` must agree with a run of the other scheme at
/// rtol 1e-13 to within its bar. Within 1e-6 W they run along the fans' edges at about their
/// own distance (README, "Loops by the walls"), and are `ill-conditioned` before any work: no
/// start ends on what the integrator met (`stiffness`, `max-steps` and `step-underflow` did,
/// at 1e-7 to 1e-12 W, when the `y` next to A and C was measured from the vortex centre).
#[test]
fn species_loops_next_to_their_wall_are_right_or_say_why_not() {
    for mix in [0.7, 0.5] {
        let wave = Wave::solve(1.5, WIDTH, mix).unwrap();
        for sp in [Species::Small, Species::Large] {
            let tracer = Tracer::new(sp, Some(wave), wave.cell);
            let at = |d: f64| match sp {
                Species::Small => d * WIDTH,
                _ => WIDTH - d * WIDTH,
            };
            let settings = Settings::default();
            for &d in &DISTANCES {
                let y0 = at(d);
                let what = format!("{sp:?} {mix}, {d} W from the wall");
                let r = measure_checked(&tracer, y0, &Solver::Integrate(settings), Measure::Period);
                let truth = exact(&tracer, y0, Measure::Period).period;
                match (truth, r.status) {
                    (Some(truth), Status::Ok) => {
                        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                        assert!(
                            (t - truth).abs() <= bar,
                            "{what}: {t} ± {bar:e}, truth {truth}"
                        );
                    }
                    (Some(_), s) => {
                        assert!(d < 1e-5, "{what}: {s:?} where the closed form reaches");
                    }
                    (None, Status::Ok) => {
                        let tight = Settings {
                            method: Method::Dopri5Regions,
                            rtol: 1e-13,
                            atol: 1e-15,
                            ..Settings::default()
                        };
                        let other = stripes::loops::measure(&tracer, y0, &tight);
                        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                        let o = other.period.expect("the tight run closes");
                        assert!((t - o).abs() <= bar, "{what}: {t} ± {bar:e}, tight run {o}");
                    }
                    (None, s) => {
                        assert_eq!(s, Status::IllConditioned, "{what}: {:?}", r.reason);
                        assert!(r.reason.is_some(), "{what}: no reason");
                    }
                }
                if r.status != Status::Ok {
                    assert!(d < 1e-6, "{what}: {:?} {:?}", r.status, r.reason);
                    assert_eq!(r.rhs_evals, 0, "{what}: flagged after the work");
                }
                // Measured from A or C while passing next to it, the run at 1e-6 W costs
                // 2,500-4,400 right-hand sides (7,700-8,300 measured from the vortex centre).
                if d == 1e-6 {
                    assert!(r.rhs_evals < 5_000, "{what}: {} evaluations", r.rhs_evals);
                }
                if d >= 1e-5 {
                    assert!(truth.is_some(), "{what}: the closed form no longer reaches");
                }
            }
        }
    }
}

/// A fan centre inside the wall band (Λ = 0.05, 99:1: `ξ_A = 3.2e-5`) is left to the wall's
/// frame. Measured from A, unscaled, as a fan centre farther out is, the large grains' loop from
/// `ξ_A + 1e-12` (which runs round the cell about `3.2e-5` from its boundary) kept that distance
/// only to `atol`: 1.9e-6 off, with checks that stopped on `max-steps`. In the wall's frame it is
/// `ok`, and its bar covers both Dormand-Prince pairs at rtol 1e-13 with `atol` 1e-20.
#[test]
fn a_fan_centre_inside_the_wall_band_is_left_to_the_walls_frame() {
    let wave = Wave::solve(0.05, WIDTH, 0.01).unwrap();
    assert!(
        wave.xi_a < 1e-4,
        "A is no longer next to the wall: {}",
        wave.xi_a
    );
    let large = Tracer::new(Species::Large, Some(wave), wave.cell);
    let y0 = wave.xi_a + 1e-12;
    let r = measure_checked(
        &large,
        y0,
        &Solver::Integrate(Settings::default()),
        Measure::Period,
    );
    assert_eq!(r.status, Status::Ok, "{:?}", r.reason);
    let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
    for method in [Method::Dop853Regions, Method::Dopri5Regions] {
        let tight = Settings {
            method,
            rtol: 1e-13,
            atol: 1e-20,
            ..Settings::default()
        };
        let o = stripes::loops::measure(&large, y0, &tight);
        assert_eq!(o.status, Status::Ok, "{method:?}: {:?}", o.reason);
        let o = o.period.unwrap();
        assert!((t - o).abs() <= bar, "{t} ± {bar:e}, {method:?} {o}");
    }
}
