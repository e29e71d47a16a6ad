//! Loops that start next to a side wall, integrated in coordinates measured from the walls
//! (README, "Loops by the walls"), against the closed-form bulk period, which is checked
//! first against two independent forms of it.

mod common;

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
/// wave, along the fans' edges at about their own distance (README, "Loops by the walls"). A
/// region method keeps its species' flux stream function at every crossing it locates, so from
/// `1e-2` to `1e-12 W`, at the defaults and at rtol 1e-12, the default method is `ok`, inside its
/// bar against the closed form (which now reaches every one of them) and within `10 rtol` of it
/// beyond the closed form's own bar (they were `ill-conditioned` within `1e-6 W`, whose error,
/// unprojected, grew like `rtol W/d`). So is the sibling scheme, which stopped on `event-failed`
/// for large grains at `1e-11 W` and closer at rtol 1e-10 while their crossings of the shock DA,
/// which the path grazes, were located by the Hénon trick alone (`integrate::events::bisect`).
/// A plain method, which keeps no region to project on, is flagged before any work within
/// `1e-6 W`.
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
            for &d in &DISTANCES {
                let y0 = at(d);
                let truth = exact(&tracer, y0, Measure::Period);
                let what = format!("{sp:?} {mix}, {d} W from the wall");
                assert_eq!(truth.status, Status::Ok, "{what}: {:?}", truth.reason);
                let (truth, truth_bar) = (truth.period.unwrap(), truth.period_error.unwrap());
                for (method, rtol) in [
                    (Method::Dop853Regions, 1e-10),
                    (Method::Dop853Regions, 1e-12),
                    (Method::Dopri5Regions, 1e-10),
                    (Method::Dopri5Regions, 1e-12),
                ] {
                    let settings = Settings {
                        method,
                        rtol,
                        ..Settings::default()
                    };
                    let r =
                        measure_checked(&tracer, y0, &Solver::Integrate(settings), Measure::Period);
                    let what = format!("{what}, {method:?} at rtol {rtol:e}");
                    assert_eq!(r.status, Status::Ok, "{what}: {:?}", r.reason);
                    let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                    let off = (t - truth).abs();
                    let say = format!("{what}: {t} ± {bar:e}, closed form {truth} ± {truth_bar:e}");
                    assert!(off <= bar + truth_bar, "{say}");
                    assert!(off <= 10.0 * rtol * truth + truth_bar, "{say}");
                    // Measured from A or C while passing next to it, the run at 1e-6 W costs
                    // 2,500-4,400 right-hand sides (7,700-8,300 measured from the vortex centre).
                    if d == 1e-6 && rtol == 1e-10 && method == Method::Dop853Regions {
                        assert!(r.rhs_evals < 5_000, "{what}: {} evaluations", r.rhs_evals);
                    }
                }
                let plain = Settings {
                    method: Method::Dop853,
                    ..Settings::default()
                };
                let r = measure_checked(&tracer, y0, &Solver::Integrate(plain), Measure::Period);
                if d < 1e-6 {
                    assert_eq!(r.status, Status::IllConditioned, "{what}: {:?}", r.reason);
                    assert_eq!(r.rhs_evals, 0, "{what}: flagged after the work");
                    assert!(
                        r.reason.unwrap().contains("a region method computes it"),
                        "{what}"
                    );
                }
            }
        }
    }
}

/// The region methods by the walls against 40-digit references, those well within the walls'
/// frames (`1e-2 W`), on flows where the far fan centre's formula loses more (Λ = 100 and 0.05
/// at 1:99) as well as at Λ = 1.5: every `ok` result at rtol 1e-10 and 1e-12 is inside its bar
/// of the interval between the two periods of each `common::MP_WALL_REFERENCES` (the two ends of where the wave's doubles let the path leave the eye, up to 1.7e-9 apart),
/// and at rtol 1e-10 within `rtol` of it. What had looked like a floor of the Λ = 100 lower fan
/// (`6-110 ε √(W/d)`) was the references' glue at `ξ_2`: against the chord's end the runs lie
/// within 2e-13 … 5e-12 of the period.
#[test]
fn region_methods_by_the_walls_are_within_their_bars_of_40_digit_references() {
    let mut ok = 0;
    let by_walls = common::MP_WALL_REFERENCES
        .iter()
        .filter(|r| r.3.min(WIDTH - r.3) < 0.5 * stripes::integrate::WALL_FRAME_REACH * WIDTH);
    let all = 4 * by_walls.clone().count();
    for &(lambda, small_fraction, species, y0, reference, from_xi2) in by_walls {
        let wave = Wave::solve(lambda, WIDTH, small_fraction).unwrap();
        let tracer = Tracer::new(species, Some(wave), wave.cell);
        for method in [Method::Dop853Regions, Method::Dopri5Regions] {
            for rtol in [1e-10, 1e-12] {
                let settings = Settings {
                    method,
                    rtol,
                    ..Settings::default()
                };
                let r = measure_checked(&tracer, y0, &Solver::Integrate(settings), Measure::Period);
                let what = format!("Λ = {lambda}, {species:?} from {y0}, {method:?} at {rtol:e}");
                if r.status != Status::Ok {
                    assert!(
                        r.reason.is_some(),
                        "{what}: {:?} without a reason",
                        r.status
                    );
                    continue;
                }
                ok += 1;
                let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                let off = common::off_between(t, reference, from_xi2);
                let say = format!("{what}: {t} ± {bar:e}, reference {reference} … {from_xi2}");
                assert!(off <= bar, "{say}");
                if rtol == 1e-10 {
                    assert!(off <= rtol * reference, "{say}");
                }
            }
        }
    }
    // Computed, not flagged: every one. Five were not while a grazing crossing could be located
    // by the Hénon trick alone: the checks at Λ = 0.05, 1e-9 W (four `uncertain`) and
    // dopri5-regions for large grains at 1e-12 W, rtol 1e-10 (`event-failed`).
    assert_eq!(ok, all, "{ok} of {all} ok");
}

/// The stream function of each species' flux that the region methods keep by the walls
/// (`Tracer::stream_in`): continuous across every boundary of the wave (with 0 in the other
/// species' pure region), and with gradient `c(-w_c, v)`, so that its level sets are the
/// species' paths (7.2), in every region of flows at Λ 0.05, 1.5 and 100.
#[test]
fn the_species_flux_stream_function_is_continuous_and_its_gradient_is_the_flux() {
    use stripes::wave::{Boundary, Region};
    for (lambda, small_fraction) in [
        (1.5, 0.7),
        (1.5, 0.5),
        (0.05, 0.99),
        (100.0, 0.99),
        (2.0, 0.1),
    ] {
        let wave = Wave::solve(lambda, WIDTH, small_fraction).unwrap();
        let cell = wave.cell;
        for sp in [Species::Small, Species::Large] {
            let tracer = Tracer::new(sp, Some(wave), cell);
            let flow = format!("Λ = {lambda}, {small_fraction}, {sp:?}");
            // Each boundary between the regions either side of it, over the ξ it spans.
            for (b, (r1, r2)) in [
                (Boundary::LeadAb, (Region::PureSmall, Region::UpperFan)),
                (Boundary::ShockBc, (Region::UpperFan, Region::PureLarge)),
                (Boundary::EyeUpper, (Region::UpperFan, Region::UpperEye)),
                (Boundary::EyeLower, (Region::LowerFan, Region::LowerEye)),
                (Boundary::LeadCd, (Region::LowerFan, Region::PureLarge)),
                (Boundary::ShockDa, (Region::LowerFan, Region::PureSmall)),
            ] {
                let (lo, hi) = wave.boundary_span(b);
                for k in 1..20 {
                    let xi = lo + (hi - lo) * k as f64 / 20.0;
                    let psi = wave.boundary_psi(b, xi);
                    let (a, c) = (tracer.stream_in(r1, xi, psi), tracer.stream_in(r2, xi, psi));
                    assert!(
                        (a - c).abs() <= 1e-13 * (1.0 + wave.psi_a.abs()),
                        "{flow}: {b:?} at ξ = {xi}: {a:e} against {c:e}"
                    );
                }
            }
            // The gradient, by central differences extrapolated to `h → 0` (Richardson), against
            // the species' flux.
            let h = 1e-5 * (wave.xi_c - wave.xi_a).min(1.0);
            let mut seen = std::collections::HashSet::new();
            // Across the cell, and across the wave alone (`ξ_A … ξ_C`), which is narrow at
            // large Λ.
            let across = (1..60).map(|i| WIDTH * i as f64 / 60.0);
            let wave_ys = (1..60).map(|i| wave.xi_a + (wave.xi_c - wave.xi_a) * i as f64 / 60.0);
            for y in across.chain(wave_ys) {
                for j in 1..40 {
                    let z = j as f64 / 40.0;
                    // Differences do not resolve the fan formulas next to their centres.
                    if (y - wave.xi_a).abs().min((y - wave.xi_c).abs()) < 100.0 * h {
                        continue;
                    }
                    let p = cell.point_centred(y - 0.5 * WIDTH, z - 0.5);
                    let region = tracer.place_at(&p).region;
                    let f = |y: f64, z: f64| tracer.stream_in(region, y, cell.psi(y, z));
                    let d = |g: &dyn Fn(f64) -> f64| {
                        let c = |h: f64| (g(h) - g(-h)) / (2.0 * h);
                        (4.0 * c(0.5 * h) - c(h)) / 3.0
                    };
                    let (dy, dz) = (d(&|e| f(y + e, z)), d(&|e| f(y, z + e)));
                    let phi = wave.phi_in(region, y, cell.psi(y, z));
                    let c = if sp == Species::Small { phi } else { 1.0 - phi };
                    let (v, wc) = tracer.velocity_at(Some(region), &p);
                    let scale = 1.0 + (c * wc).abs() + (c * v).abs();
                    assert!(
                        (dz - c * v).abs() <= 1e-6 * scale && (dy + c * wc).abs() <= 1e-6 * scale,
                        "{flow}, {region:?} at ({y}, {z}): ∇ = ({dy:e}, {dz:e}), c(-w_c, v) = ({:e}, {:e})",
                        -c * wc,
                        c * v
                    );
                    seen.insert(region);
                }
            }
            assert!(seen.len() >= 5, "{flow}: only {seen:?} sampled");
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
