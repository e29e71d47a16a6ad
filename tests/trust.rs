//! Periods that are right or say they are not: starts whose loops only graze the wave, the
//! exact reference's reach, and the checks an `ok` must pass (issue 11).

mod common;
use stripes::integrate::{Method, Settings, Status};
use stripes::loops::{Measure, exact, measure};
use stripes::tracer::{Species, Tracer};
use stripes::wave::Wave;

fn tracer(sp: Species, lambda: f64, width: f64, fraction: f64) -> Tracer {
    let w = Wave::solve(lambda, width, fraction).unwrap();
    Tracer::new(sp, Some(w), w.cell)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The cases of the issue: loops that dip into the wave for a sliver next to A or C.
#[test]
fn grazing_loops_are_caught_by_the_default_method() {
    let cases = [
        (Species::Small, 0.85249, 1.5, 1.85, 0.7),
        (Species::Large, 1.8062424307125154, 1.5, 3.0, 0.3),
        (Species::Large, 0.28542988696534327, 2.0, 1.85, 0.1),
    ];
    for (sp, y0, l, w, f) in cases {
        let t = tracer(sp, l, w, f);
        let e = exact(&t, y0, Measure::Period);
        assert_eq!(e.status, Status::Ok);
        for rtol in [1e-10, 1e-12] {
            let s = Settings {
                rtol,
                atol: rtol * 1e-2,
                ..Settings::default()
            };
            let r = measure(&t, y0, &s);
            assert_eq!(r.status, Status::Ok, "{sp:?} {y0}");
            let err = rel(r.period.unwrap(), e.period.unwrap());
            assert!(err < 1e4 * rtol, "{sp:?} y0={y0} rtol={rtol}: {err:e}");
        }
    }
}

/// Next to the core's edge `W - ξ_A` (30:70 small grains, `ξ_A > W/2`), a start d outside the
/// core makes a loop that dips into the wave for a sliver only, and its period departs from
/// the bulk period of its streamline like `√d` (NOTES §7). The exact reference shows the law and
/// the default method follows it to its tolerance at every distance.
#[test]
fn the_period_departs_from_the_core_like_the_root_of_the_distance() {
    let t = tracer(Species::Small, 1.5, 1.85, 0.7);
    let w = *t.wave().unwrap();
    let edge = w.width - w.xi_a;
    let mut ratios = Vec::new();
    for d in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        let y0 = edge - d;
        let e = exact(&t, y0, Measure::Period).period.unwrap();
        let bulk = common::bulk_period(w.width, y0);
        ratios.push((e - bulk) / d.sqrt());
        let r = measure(&t, y0, &Settings::default());
        assert_eq!(r.status, Status::Ok, "d={d:e}");
        let err = rel(r.period.unwrap(), e);
        assert!(err < 1e-6, "d={d:e}: {err:e}");
        // Inside the core the loop is the bulk loop itself.
        let inside = exact(&t, edge + d, Measure::Period).period.unwrap();
        assert!(rel(inside, common::bulk_period(w.width, edge + d)) < 1e-12);
    }
    // (T - T_bulk)/√d settles to a constant as d → 0.
    let last = ratios[ratios.len() - 1];
    assert!(last.abs() > 1e-3, "{ratios:?}");
    for r in &ratios[2..] {
        assert!(rel(*r, last) < 0.05, "{ratios:?}");
    }
}

#[test]
fn plain_methods_that_step_over_the_sliver_say_so() {
    // A start 1e-9 outside the core: the sliver is far thinner than any step.
    let t = tracer(Species::Small, 1.5, 1.85, 0.7);
    let w = *t.wave().unwrap();
    let y0 = w.width - w.xi_a - 1e-9;
    let e = exact(&t, y0, Measure::Period).period.unwrap();
    for m in [Method::Dopri5, Method::Dop853, Method::Rk4] {
        let s = Settings {
            method: m,
            step: 0.01,
            ..Settings::default()
        };
        let r = measure(&t, y0, &s);
        if let Some(p) = r.period {
            assert!(rel(p, e) < 1e-6, "{m:?}: ok but {:e} off", rel(p, e));
        }
    }
}

#[test]
fn the_exact_reference_knows_its_reach() {
    // Narrow cell, eye-side start: the loop never leaves the eye; every integrator agrees.
    let t = tracer(Species::Large, 1.5, 0.01, 0.7);
    let e = exact(&t, 0.008, Measure::Period);
    let r = measure(&t, 0.008, &Settings::default());
    assert_eq!((e.status, r.status), (Status::Ok, Status::Ok));
    assert!(rel(e.period.unwrap(), r.period.unwrap()) < 1e-9);
    // On the fan centres themselves no loop has a period.
    let t = tracer(Species::Large, 1.5, 1.85, 0.7);
    let w = *t.wave().unwrap();
    assert_ne!(exact(&t, w.xi_c, Measure::Period).status, Status::Ok);
    let small = tracer(Species::Small, 1.5, 1.85, 0.7);
    assert_ne!(exact(&small, w.xi_a, Measure::Period).status, Status::Ok);
    // The 50:50 centre lies in the eye, where small grains sink: a loop, not a stagnation point.
    let t = tracer(Species::Small, 1.5, 1.85, 0.5);
    let e = exact(&t, 0.925, Measure::Period);
    let r = measure(&t, 0.925, &Settings::default());
    assert_eq!((e.status, r.status), (Status::Ok, Status::Ok));
    assert!(rel(e.period.unwrap(), r.period.unwrap()) < 1e-9);
}

#[test]
fn an_exploding_fixed_step_run_is_not_ok() {
    let t = tracer(Species::Small, 1e9, 1.85, 0.7);
    let s = Settings {
        method: Method::Rk4,
        ..Settings::default()
    };
    let r = measure(&t, 0.032375, &s);
    assert_ne!(r.status, Status::Ok);
    assert_eq!(r.period, None);
}

/// Exact against `dop853-regions` at rtol 1e-13 over Λ, widths and mixes, at every kind of
/// start: evenly across each domain (pure side, eye side, core) and 1 % of the width from the
/// walls, the fan centres and the core's edges. Where the reference cannot answer it must say
/// why; where both answer they must agree.
#[test]
fn exact_and_dop853_regions_agree_over_a_grid() {
    let tight = Settings {
        rtol: 1e-13,
        atol: 1e-15,
        ..Settings::default()
    };
    let (mut n, mut refused) = (0, 0);
    for l in [0.05, 1.5, 100.0, 1e4] {
        for width in [0.01, 1.85, 100.0] {
            for f in [0.01, 0.3, 0.5, 0.99] {
                let Ok(w) = Wave::solve(l, width, f) else {
                    continue;
                };
                for sp in Species::ALL {
                    let t = Tracer::new(sp, Some(w), w.cell);
                    let (lo, hi) = t.domain();
                    let mut starts = t.even_starts(8);
                    for p in [w.xi_a, w.xi_c, width - w.xi_a, width - w.xi_c, lo, hi] {
                        for s in [-1.0, 1.0] {
                            let y = p + s * 1e-2 * width;
                            if y > lo && y < hi {
                                starts.push(y);
                            }
                        }
                    }
                    for y0 in starts {
                        let e = exact(&t, y0, Measure::Period);
                        let r = measure(&t, y0, &tight);
                        n += 1;
                        match (e.period, r.period) {
                            (Some(a), Some(b)) => {
                                // Λ = 10⁴ squeezes the wave into 1e-6 of the cell: there the
                                // two agree to 1e-7 only (see the README).
                                let allowed = if l > 1e3 { 1e-7 } else { 1e-9 };
                                assert!(
                                    rel(a, b) < allowed,
                                    "Λ={l} W={width} f={f} {sp:?} y0={y0}: exact {a}, {b}"
                                );
                            }
                            (None, _) => {
                                refused += 1;
                                assert!(
                                    matches!(e.status, Status::OutOfReach | Status::NoReturn),
                                    "{:?}",
                                    e.status
                                );
                            }
                            (Some(_), None) => {}
                        }
                    }
                }
            }
        }
    }
    assert!(refused * 10 < n, "exact refused {refused} of {n}");
}

/// The approach study at the default tolerance and at 1e-12: starts 1e-1 ... 1e-12 from every
/// wall, fan centre and core edge, both mixes. The default method is never silently wrong
/// there, and flags at most a quarter of the starts for any reason but the start's own rounding
/// (`ill-conditioned`, which `loops::conditioning` decides before any work). Since the closed
/// form reaches loops down to 1e-11 of the cell from a fan centre, the study counts those too,
/// and rounding flags most of them: at 50:50 103 of 354 results are flagged, 99 of them so.
#[test]
fn the_default_method_is_never_silently_wrong_on_the_approach() {
    use stripes::flow::Flow;
    use stripes::study::{Plan, run};
    for small_fraction in [0.7, 0.5] {
        let plan = Plan {
            species: Species::ALL.to_vec(),
            starts: 10,
            configs: [1e-10, 1e-12]
                .map(|rtol| Settings {
                    rtol,
                    atol: rtol * 1e-2,
                    ..Settings::default()
                })
                .to_vec(),
            singular_margin: 1e-3,
            approach: true,
        };
        let flow = Flow {
            lambda: 1.5,
            width: 1.85,
            small_fraction,
        };
        let data = run(&plan, &flow, &stripes::observe::Silent).unwrap();
        assert!(data.approach.len() > 200, "{}", data.approach.len());
        let wrong: Vec<_> = data.approach.iter().filter(|p| p.silently_wrong).collect();
        assert!(wrong.is_empty(), "{small_fraction}: {wrong:#?}");
        let flagged = data
            .approach
            .iter()
            .filter(|p| !matches!(p.status, Status::Ok | Status::IllConditioned))
            .count();
        assert!(
            4 * flagged <= data.approach.len(),
            "{small_fraction}: {flagged} of {} flagged but not for rounding",
            data.approach.len()
        );
    }
}

/// Starts an adversarial review found `ok` and off by 1e-6 to 2e-5: next to a wall where the
/// small-rich strip is thin, and 1e-8 from C. Each must now be right to `10⁴ rtol` or flagged.
#[test]
fn starts_next_to_walls_and_fan_centres_are_right_or_flagged() {
    let cases = [
        (1e-7, 2.0, 1.85, 0.1),
        (1e-6, 2.0, 1.85, 0.1),
        (1e-7, 10.0, 0.5, 0.3),
        (1e-6, 1.5, 1.85, 0.1),
    ];
    let mut starts: Vec<(f64, f64, f64, f64)> = cases.to_vec();
    let w = Wave::solve(10.0, 0.5, 0.3).unwrap();
    starts.push((w.xi_c - 1e-8, 10.0, 0.5, 0.3));
    for (y0, l, width, f) in starts {
        let t = tracer(Species::Small, l, width, f);
        let e = exact(&t, y0, Measure::Period).period.unwrap();
        for m in [Method::Dop853Regions, Method::Dopri5Regions] {
            let s = Settings {
                method: m,
                ..Settings::default()
            };
            let r = measure(&t, y0, &s);
            if let Some(p) = r.period {
                assert!(
                    rel(p, e) < 1e-6,
                    "{m:?} y0={y0} Λ={l} W={width} f={f}: {:e}",
                    rel(p, e)
                );
            } else {
                assert_eq!(r.status, Status::IllConditioned, "{m:?} y0={y0}");
            }
        }
    }
}
