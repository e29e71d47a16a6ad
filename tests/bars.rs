//! Every period carries its error bar (`period_error`): checked against the closed-form loops
//! of appendices A and B on grids that reach the singular and grazing points and the walls
//! (`study::approach_starts`: 1e-1 … 1e-12 from each), and on evenly spaced sweeps.

use stripes::integrate::{Method, Settings, Status, run_loop};
use stripes::loops::{LoopResult, Measure, Solver, exact, measure_checked, measure_with};
use stripes::tracer::{Species, Tracer};
use stripes::wave::Wave;

/// Each `ok` result against its closed form: (true error, bar, period), where the closed form
/// reaches.
fn checked(
    settings: &Settings,
    starts: &dyn Fn(&Tracer) -> Vec<f64>,
) -> Vec<(f64, f64, f64, String)> {
    let mut out = Vec::new();
    for mix in [0.7, 0.5] {
        let wave = Wave::solve(1.5, 1.85, mix).unwrap();
        for sp in Species::ALL {
            let tracer = Tracer::new(sp, Some(wave), wave.cell);
            for y0 in starts(&tracer) {
                let Some(truth) = exact(&tracer, y0, Measure::Period).period else {
                    continue;
                };
                let r: LoopResult =
                    measure_checked(&tracer, y0, &Solver::Integrate(*settings), Measure::Period);
                if r.status == Status::Ok {
                    let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                    out.push(((t - truth).abs(), bar, t, format!("{sp:?} {mix} y0 = {y0}")));
                }
                if r.status == Status::Uncertain {
                    // An uncertain result keeps its period and its (too wide) bar.
                    assert!(r.period.is_some() || r.period_error.is_none());
                }
            }
        }
    }
    out
}

/// At most 1 % of `ok` results outside their bar, none off by more than 10× it, and the bar
/// not useless: its median within 100× of the error (or of 100 ulp of the period).
fn honest(what: &str, v: &[(f64, f64, f64, String)]) {
    assert!(
        v.len() > 50,
        "{what}: only {} ok results reached by the closed form",
        v.len()
    );
    let outside: Vec<_> = v.iter().filter(|p| p.0 > p.1).collect();
    assert!(
        outside.len() * 100 <= v.len(),
        "{what}: {} of {} outside their bar, e.g. {:?}",
        outside.len(),
        v.len(),
        outside.first()
    );
    for p in &outside {
        assert!(
            p.0 <= 10.0 * p.1,
            "{what}: {} off by {:e}, bar {:e}",
            p.3,
            p.0,
            p.1
        );
    }
    let mut ratio: Vec<f64> = v
        .iter()
        .map(|p| p.1 / p.0.max(100.0 * f64::EPSILON * p.2))
        .collect();
    ratio.sort_by(f64::total_cmp);
    let median = ratio[ratio.len() / 2];
    assert!(median <= 100.0, "{what}: median bar/error {median:e}");
}

fn approach(t: &Tracer) -> Vec<f64> {
    stripes::study::approach_starts(t)
        .iter()
        .map(|a| a.y0)
        .collect()
}

fn even(t: &Tracer) -> Vec<f64> {
    t.even_starts(40)
}

#[test]
fn the_error_bar_holds_at_the_defaults_and_tight_next_to_every_singular_point() {
    for rtol in [1e-10, 1e-12] {
        let s = Settings {
            rtol,
            atol: rtol * 1e-2,
            ..Settings::default()
        };
        honest(&format!("approach, rtol {rtol:e}"), &checked(&s, &approach));
        honest(&format!("sweep, rtol {rtol:e}"), &checked(&s, &even));
    }
}

/// A deliberately loosened run is not `ok` with a bar that misses its error, for every method.
#[test]
fn a_loosened_run_is_never_ok_outside_its_bar() {
    for method in Method::ALL {
        // rk4 loosened is a step of 1e-2, ten times its default.
        let s = Settings {
            method,
            rtol: 1e-4,
            atol: 1e-6,
            step: 1e-2,
            ..Settings::default()
        };
        for (what, starts) in [
            ("approach", &approach as &dyn Fn(&Tracer) -> Vec<f64>),
            ("sweep", &even),
        ] {
            let v = checked(&s, starts);
            let outside: Vec<_> = v.iter().filter(|p| p.0 > p.1).collect();
            assert!(
                outside.len() * 100 <= v.len() && outside.iter().all(|p| p.0 <= 10.0 * p.1),
                "{method:?} {what}: {} of {} ok results outside their bar: {:?}",
                outside.len(),
                v.len(),
                outside.iter().take(3).collect::<Vec<_>>()
            );
        }
    }
}

/// The closed form's own bar is its quadrature's estimate: it covers the difference from a
/// tight integration, for every species on both mixes.
#[test]
fn the_exact_loops_carry_their_quadrature_error() {
    for mix in [0.7, 0.5] {
        let wave = Wave::solve(1.5, 1.85, mix).unwrap();
        for sp in Species::ALL {
            let tracer = Tracer::new(sp, Some(wave), wave.cell);
            for y0 in tracer.even_starts(9) {
                let e = exact(&tracer, y0, Measure::Period);
                let (t, bar) = (e.period.unwrap(), e.period_error.unwrap());
                assert!(bar > 0.0 && bar < 1e-9 * t, "{sp:?} {y0}: {bar:e}");
                let tight = measure_checked(
                    &tracer,
                    y0,
                    &Solver::Integrate(Settings {
                        rtol: 1e-13,
                        atol: 1e-15,
                        ..Settings::default()
                    }),
                    Measure::Period,
                );
                let d = (tight.period.unwrap() - t).abs();
                assert!(
                    d <= bar + tight.period_error.unwrap(),
                    "{sp:?} {mix} {y0}: {d:e} apart, bars {bar:e} and {:e}",
                    tight.period_error.unwrap()
                );
            }
        }
    }
}

/// The accuracy scenes' own report (`error-bars.csv`, every method at rtol 1e-10 on the approach
/// starts and the sweep, against the closed form): at most 1 % of each method's `ok` results
/// outside their bar, none by more than 10×, and every bar within 100× of its error (or of
/// 100 ulp of the period) at the median.
#[test]
fn the_study_reports_honest_bars_for_every_method() {
    for scene in ["accuracy-30-70", "accuracy-50-50"] {
        let text = std::fs::read_to_string(format!(
            "{}/output/{scene}/error-bars.csv",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
        let (m, st, err, bar, per) = (
            col("method"),
            col("status"),
            col("error"),
            col("period_error"),
            col("period"),
        );
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        for method in [
            "rk4",
            "dopri5",
            "dop853",
            "dopri5-regions",
            "dop853-regions",
        ] {
            let ok: Vec<(f64, f64, f64)> = rows
                .iter()
                .filter(|r| r[m] == method && r[st] == "ok")
                .map(|r| {
                    (
                        r[err].parse().unwrap(),
                        r[bar].parse().unwrap(),
                        r[per].parse().unwrap(),
                    )
                })
                .collect();
            assert!(ok.len() > 500, "{scene} {method}: {} ok", ok.len());
            let outside: Vec<_> = ok.iter().filter(|p| p.0 > p.1).collect();
            assert!(
                outside.len() * 100 <= ok.len(),
                "{scene} {method}: {} outside",
                outside.len()
            );
            assert!(
                outside.iter().all(|p| p.0 <= 10.0 * p.1),
                "{scene} {method}: {outside:?}"
            );
            let mut ratio: Vec<f64> = ok
                .iter()
                .map(|p| p.1 / p.0.max(100.0 * f64::EPSILON * p.2))
                .collect();
            ratio.sort_by(f64::total_cmp);
            assert!(ratio[ratio.len() / 2] <= 100.0, "{scene} {method}");
        }
    }
}

/// Why the sibling scheme checks next to a fan centre: there dop853-regions' error stalls as
/// its tolerance falls (small grains at `ξ_A + 1e-9`, 30:70), so a check by the same scheme
/// cannot see it. And the case that started this, large grains 6e-8 beyond `ỹ_C` at 50:50, a
/// loop 1.3e-7 across: it was off by 1.4e-5 relative at the defaults, `atol / extent`, and
/// `uncertain`. Run again in units of its own size it is `ok`, within its bar of the issue's
/// closed-form value (0.0018430369) and within 100 rtol of dopri5-regions at rtol 1e-13 (whose
/// `atol` is set below any loop's size).
#[test]
fn next_to_a_fan_centre_the_error_stalls_and_the_bar_still_covers_it() {
    let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let small = Tracer::new(Species::Small, Some(wave), wave.cell);
    let y0 = wave.xi_a + 1e-9;
    let truth = exact(&small, y0, Measure::Period).period.unwrap();
    let errors: Vec<f64> = [1e-12, 1e-13, 1e-14]
        .iter()
        .map(|&rtol| {
            let s = Settings {
                rtol,
                atol: rtol * 1e-2,
                ..Settings::default()
            };
            let r = stripes::loops::measure(&small, y0, &s);
            (r.period.unwrap() - truth).abs()
        })
        .collect();
    assert!(
        errors.iter().all(|&e| e > 1e-11 * truth),
        "the error no longer stalls: {errors:?}"
    );
    let checked = measure_checked(
        &small,
        y0,
        &Solver::Integrate(Settings {
            rtol: 1e-12,
            atol: 1e-14,
            ..Settings::default()
        }),
        Measure::Period,
    );
    assert!((checked.period.unwrap() - truth).abs() <= checked.period_error.unwrap());

    let wave = Wave::solve(1.5, 1.85, 0.5).unwrap();
    let large = Tracer::new(Species::Large, Some(wave), wave.cell);
    let r = measure_checked(
        &large,
        1.2179343432964291,
        &Solver::Integrate(Settings::default()),
        Measure::Period,
    );
    assert_eq!(r.status, Status::Ok, "{:?}", r.reason);
    let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
    assert!((t - 0.0018430369).abs() <= bar, "{t} ± {bar}");
    let tight = Settings {
        method: Method::Dopri5Regions,
        rtol: 1e-13,
        atol: 1e-20,
        ..Settings::default()
    };
    let other = run_loop::<2, 3>(&large, 1.2179343432964291, &tight);
    assert_eq!(other.status, Status::Ok);
    assert!(
        (t - other.t).abs() <= bar,
        "{t} ± {bar}, dopri5 {}",
        other.t
    );
    assert!(
        (t - other.t).abs() <= 100.0 * 1e-10 * t,
        "{t} against dopri5 {}",
        other.t
    );
}

/// A check gets at most a hundred times the run's steps (at least 100,000), within the run's own
/// `max_steps`, and one that takes them all leaves its loop `uncertain`, saying after how many.
/// Next to C at Λ = 100 (30:70), a check of a 68-step run that never converged had gone on to
/// the full two million steps (15.8 million right-hand sides); since grazing crossings are
/// bisected, that start's second run in its own units finishes, and it is flagged before any
/// check (rounding alone moves its loop, `1e-14` across, by a third of its period). Here a
/// check at a hundredth of the tolerance, which needs more steps than its run, is held to
/// `max_steps` a third above the run's own. A check that needed 17,000 steps after a run of
/// 80 (`atol` 1e-20) still finishes, and its loop stays `ok`.
#[test]
fn a_check_that_does_not_converge_stops_at_its_budget() {
    let wave = Wave::solve(100.0, 1.85, 0.7).unwrap();
    let large = Tracer::new(Species::Large, Some(wave), wave.cell);
    let r = measure_checked(
        &large,
        1.2990323653280829,
        &Solver::Integrate(Settings::default()),
        Measure::Period,
    );
    assert_eq!(r.status, Status::IllConditioned, "{:?}", r.reason);
    assert_eq!(r.check_rhs_evals, 0);
    assert!(r.rhs_evals < 2_000_000, "{} evaluations", r.rhs_evals);
    let mild = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let small = Tracer::new(Species::Small, Some(mild), mild.cell);
    let free = measure_checked(
        &small,
        0.5,
        &Solver::Integrate(Settings::default()),
        Measure::Period,
    );
    assert_eq!(free.status, Status::Ok, "{:?}", free.reason);
    let held = Settings {
        max_steps: free.steps + free.steps / 3,
        ..Settings::default()
    };
    let r = measure_checked(&small, 0.5, &Solver::Integrate(held), Measure::Period);
    assert_eq!(r.status, Status::Uncertain, "{:?}", r.reason);
    let said = format!("after {} steps", held.max_steps);
    assert!(
        r.reason.as_deref().unwrap().contains(&said),
        "{:?}",
        r.reason
    );
    assert_eq!(r.period, free.period);
    let loose = Settings {
        rtol: 1e-8,
        atol: 1e-20,
        ..Settings::default()
    };
    let r = measure_checked(
        &large,
        1.2990323652280793,
        &Solver::Integrate(loose),
        Measure::Period,
    );
    assert_eq!(r.status, Status::Ok, "{:?}", r.reason);
}

/// `max-steps` means the run took its `max_steps`. A crossing whose location fails (the
/// integration in the event function stops on its own cap, and bisecting the step in time finds
/// no change of side) is `event-failed`: small grains 1e-12 left of C at Λ = 0.2, 99:1, were
/// `max-steps` after 418,595 of 2,000,000 steps (since grazing crossings are bisected, that
/// loop's crossings are all found, and it runs to its `max_steps`). Large grains `5e-15` beyond
/// C at Λ = 1000, 30:70, stop on `event-failed` after 44 steps.
#[test]
fn a_crossing_that_cannot_be_located_is_event_failed_not_max_steps() {
    let settings = Settings::default();
    let steep = Wave::solve(1000.0, 1.85, 0.7).unwrap();
    let large = Tracer::new(Species::Large, Some(steep), steep.cell);
    let y0 = 1.2954043818104175;
    assert!((y0 - steep.xi_c - 5e-15).abs() < 1e-15);
    let r = stripes::loops::measure(&large, y0, &settings);
    assert_eq!(r.status, Status::EventFailed, "{:?}", r.reason);
    assert!(r.steps < 1_000, "{} steps", r.steps);
    let wave = Wave::solve(0.2, 1.85, 0.01).unwrap();
    for (sp, y0) in [
        (Species::Small, wave.xi_c - 1e-12),
        (Species::Small, wave.xi_c - 1e-9),
        (Species::Large, wave.xi_a + 1e-12),
        (Species::Large, wave.xi_c + 1e-12),
    ] {
        let t = Tracer::new(sp, Some(wave), wave.cell);
        let r = stripes::loops::measure(&t, y0, &settings);
        assert!(
            r.status != Status::MaxSteps || r.steps >= settings.max_steps,
            "{sp:?} at {y0}: max-steps after {} steps",
            r.steps
        );
    }
}

/// The eye's exit is known in closed form, as the pure regions' is: at small Λ the eye spans
/// nearly the whole midline and a grazing loop runs along its boundary, leaving it through a
/// sliver and coming back within one step. The region methods, frozen in the eye's formula
/// (whose halves share one), did not see it: 3 crossings where the loop has 5, `ok` and off by
/// 2.5e4 … 9e6 times their bars (an adversarial round's cases). Against plain dopri5 at
/// rtol 1e-12, which freezes no formula, each is now inside its bar.
#[test]
fn a_loop_that_leaves_the_eye_through_a_sliver_is_caught() {
    for (sp, lambda, small_fraction, y0) in [
        (Species::Small, 0.1, 0.7, 0.1768340428966802),
        (Species::Large, 0.05, 0.7, 1.8295028574420837),
        (Species::Large, 0.1, 0.01, 1.4880409303130306),
    ] {
        let wave = Wave::solve(lambda, 1.85, small_fraction).unwrap();
        let tracer = Tracer::new(sp, Some(wave), wave.cell);
        let r = measure_checked(
            &tracer,
            y0,
            &Solver::Integrate(Settings::default()),
            Measure::Period,
        );
        let what = format!("{sp:?} at {y0}, Λ = {lambda}");
        assert_eq!(r.status, Status::Ok, "{what}: {:?}", r.reason);
        assert_eq!(r.events, 5, "{what}: crossings");
        let plain = Settings {
            method: Method::Dopri5,
            rtol: 1e-12,
            atol: 1e-20,
            ..Settings::default()
        };
        let reference = run_loop::<2, 3>(&tracer, y0, &plain);
        assert_eq!(reference.status, Status::Ok, "{what}: reference");
        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
        assert!(
            (t - reference.t).abs() <= bar,
            "{what}: {t} ± {bar:e}, plain dopri5 {}",
            reference.t
        );
    }
}

/// Next to A the loops that pass through the upper fan part from those that do not. Small grains
/// `1e-12` right of A (30:70) cross pure small, the upper fan, the eye and the lower fan; at
/// rtol 1e-6 the run's error in `ψ` reached past the start's own `ψ - ψ_A` and it closed the
/// neighbouring loop, 1.4e-8 left of A with the upper fan skipped: `ok`, 2e-6 of the period off
/// and 17 times outside its bar, since its check took the same way round (61 times at
/// `1e-11`). A region method's run is held to the regions of its start's closed form: a run
/// that skipped one is `missed-wave` unless a check took the right way (then the change carries
/// the difference of the two loops, and its bar holds: seen at rtol 1e-8). Without checks a
/// skipped region is always `missed-wave`.
#[test]
fn a_loop_that_skips_a_fan_next_to_its_centre_is_flagged() {
    let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let tracer = Tracer::new(Species::Small, Some(wave), wave.cell);
    for d in [1e-12, 1e-11, 1e-10] {
        let y0 = wave.xi_a + d;
        let truth = exact(&tracer, y0, Measure::Period).period.unwrap();
        for method in [Method::Dop853Regions, Method::Dopri5Regions] {
            for rtol in [1e-6, 1e-8, 1e-10] {
                let settings = Settings {
                    method,
                    rtol,
                    ..Settings::default()
                };
                let solver = Solver::Integrate(settings);
                let r = measure_checked(&tracer, y0, &solver, Measure::Period);
                let what = format!("{method:?} at rtol {rtol:e}, ξ_A + {d:e}");
                if r.status == Status::Ok {
                    let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                    assert!(
                        (t - truth).abs() <= bar,
                        "{what}: {t} ± {bar:e}, exact {truth}"
                    );
                }
                let plain = measure_with(&tracer, y0, &solver, Measure::Period);
                if plain.status == Status::Ok {
                    assert!(
                        plain.time_in.fan_upper.unwrap() > 0.0,
                        "{what}: fan skipped"
                    );
                }
                if rtol == 1e-6 && d <= 1e-11 {
                    // The cases that were silently wrong.
                    assert_eq!(r.status, Status::MissedWave, "{what}");
                    let why = r.reason.unwrap();
                    assert!(
                        why.contains("upper-fan") && why.contains("checks"),
                        "{what}: {why}"
                    );
                    assert_eq!(plain.status, Status::MissedWave, "{what}");
                }
            }
        }
    }
}

/// A loop through the wave from `d` off a wall runs along the fans' edges at about that
/// distance, where rounding put about `1e-2 ε W/d` on its period whatever the tolerance: small
/// grains 1e-6 W off the wall (Λ = 0.05, 1:99) came out 2e-12 of the period off at rtol 1e-12 and
/// 1e-13, 3.9 and 5.5 times outside their bars, against a 40-digit quadrature of the closed-form
/// path (`tests/tools/mp_small_loop.py`). Since the region methods project such a run's
/// crossings onto its stream function it is 3.5e-13 off, and its bar carries
/// `4 max(1, Λ) ε √(W/d)` (`loops::conditioning`).
#[test]
fn next_to_a_wall_the_bar_carries_the_rounding_along_the_fans() {
    let reference = 31.25502145943552;
    let wave = Wave::solve(0.05, 1.85, 0.99).unwrap();
    let tracer = Tracer::new(Species::Small, Some(wave), wave.cell);
    for rtol in [1e-12, 1e-13] {
        let settings = Settings {
            rtol,
            atol: 1e-22,
            ..Settings::default()
        };
        let r = measure_checked(
            &tracer,
            1.85e-6,
            &Solver::Integrate(settings),
            Measure::Period,
        );
        assert_eq!(r.status, Status::Ok, "rtol {rtol:e}: {:?}", r.reason);
        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
        let what = format!("rtol {rtol:e}: {t} ± {bar:e}, reference {reference}");
        assert!((t - reference).abs() <= bar, "{what}");
        assert!(bar <= 100.0 * (t - reference).abs(), "{what}");
    }
}

/// The change between a run and its check is the run's error only while the check's error is
/// the smaller. Small grains at 0.05 W (Λ = 0.05, 30:70) at rtol 1e-8 and atol 1e-12 come out
/// 6.9e-11 off the closed form; their check at rtol 1e-10 is 6.2e-11 off the same way (the
/// errors there do not fall between rtol 1e-8 and 1e-10), and the bar of twice the change was
/// 2.3e-11, 3 times too small (an adversarial round). Nothing measures the check's error below
/// its own tolerance, so the bar carries that too.
#[test]
fn a_check_that_errs_as_far_as_its_run_does_not_shrink_the_bar() {
    let wave = Wave::solve(0.05, 1.85, 0.7).unwrap();
    let tracer = Tracer::new(Species::Small, Some(wave), wave.cell);
    let y0 = 0.09250000000000001;
    let exact = exact(&tracer, y0, Measure::Period);
    assert_eq!(exact.status, Status::Ok, "{:?}", exact.reason);
    let (truth, truth_bar) = (exact.period.unwrap(), exact.period_error.unwrap());
    let settings = Settings {
        rtol: 1e-8,
        atol: 1e-12,
        ..Settings::default()
    };
    let r = measure_checked(&tracer, y0, &Solver::Integrate(settings), Measure::Period);
    assert_eq!(r.status, Status::Ok, "{:?}", r.reason);
    let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
    let error = (t - truth).abs();
    let what = format!("{t} ± {bar:e}, exact {truth} ± {truth_bar:e}, error {error:e}");
    // The run's error is real (ten times the closed form's own bar) and far below its rtol.
    assert!(
        error > 10.0 * truth_bar && error < 1e-3 * settings.rtol * t,
        "{what}"
    );
    assert!(error <= bar, "{what}");
    assert!(bar <= 100.0 * error, "{what}");
}

/// A bulk loop's bar comes from its closed-form period, with no check run, for every method:
/// it covers the run's error against an independent tight integration (dop853-regions at rtol
/// 1e-13) from the walls to the vortex centre. A run measuring the drift, which has no closed
/// form, is still checked by a second run.
#[test]
fn a_bulk_loop_is_checked_by_its_closed_form_without_a_second_run() {
    let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let bulk = Tracer::new(Species::Bulk, Some(wave), wave.cell);
    let tight = Settings {
        rtol: 1e-13,
        atol: 1e-15,
        ..Settings::default()
    };
    let starts: Vec<f64> = approach(&bulk).into_iter().chain(even(&bulk)).collect();
    for method in Method::ALL {
        for rtol in [1e-4, 1e-10] {
            let s = Settings {
                method,
                rtol,
                atol: rtol * 1e-2,
                ..Settings::default()
            };
            let mut ok = 0;
            for &y0 in &starts {
                let r = measure_checked(&bulk, y0, &Solver::Integrate(s), Measure::Period);
                assert_eq!(r.check_rhs_evals, 0, "{method:?} y0 = {y0}");
                let (Some(t), Some(bar)) = (r.period, r.period_error) else {
                    continue;
                };
                let reference = measure_with(&bulk, y0, &Solver::Integrate(tight), Measure::Period);
                let Some(truth) = reference.period else {
                    continue;
                };
                assert!(
                    (t - truth).abs() <= bar + 1e-12 * truth,
                    "{method:?} rtol {rtol:e} y0 = {y0}: off by {:e}, bar {bar:e}",
                    (t - truth).abs()
                );
                ok += usize::from(r.status == Status::Ok);
            }
            assert!(
                ok * 10 >= starts.len() * 9,
                "{method:?} rtol {rtol:e}: {ok} ok"
            );
        }
    }
    let drift = measure_checked(
        &bulk,
        0.3,
        &Solver::Integrate(Settings::default()),
        Measure::PeriodAndDrift,
    );
    assert!(drift.check_rhs_evals > 0 && drift.drift_error.is_some());
}
