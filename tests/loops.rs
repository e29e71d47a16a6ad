//! Loop periods (figure 15) against an independent quadrature, the closed-form crossings of
//! appendices A and B, and the singular and zero points of §7.

mod common;
use std::f64::consts::PI;
use stripes::flow::Cell;
use stripes::integrate::{Method, Settings, Status};
use stripes::loops::{Measure, Solver, measure, sweep};
use stripes::observe::Silent;
use stripes::roots::bisect;
use stripes::tracer::{Species, Tracer};
use stripes::wave::Wave;

const W: f64 = 1.85;

fn s(y: f64) -> f64 {
    (PI * y / W).sin()
}

fn settings(method: Method, rtol: f64) -> Settings {
    Settings {
        method,
        rtol,
        atol: rtol * 1e-2,
        ..Settings::default()
    }
}

#[test]
fn bulk_periods_match_the_streamline_quadrature() {
    let field = Tracer::Bulk(Cell::new(W));
    for &y0 in &[0.01, 0.1, 0.3, 0.6, 0.9, 1.0, 1.3, 1.6, 1.8, 1.84] {
        let exact = common::bulk_period(W, y0);
        let r = measure(&field, y0, &settings(Method::Dop853Regions, 1e-12));
        assert_eq!(r.status, Status::Ok);
        let t = r.period.unwrap();
        assert!((t - exact).abs() / exact < 1e-10, "y0={y0}: {t} vs {exact}");
        // The default settings stay within their own tolerance.
        let d = measure(&field, y0, &Settings::default()).period.unwrap();
        assert!(
            (d - exact).abs() / exact < 1e-9,
            "y0={y0} default: {d} vs {exact}"
        );
    }
}

#[test]
fn bulk_periods_tend_to_two_root_two_w_at_the_centre() {
    let field = Tracer::Bulk(Cell::new(W));
    let limit = 2.0 * 2f64.sqrt() * W;
    let mut last = f64::INFINITY;
    for &d in &[1e-1, 1e-2, 1e-3] {
        let t = measure(&field, 0.5 * W + d, &Settings::default())
            .period
            .unwrap();
        let gap = (t - limit).abs();
        assert!(gap < last / 50.0 && t > limit, "offset {d}: {t} vs {limit}");
        last = gap;
    }
    assert!(last < 1e-5);
    // The centre itself is a stagnation point: no loop, and no number.
    let r = measure(&field, 0.5 * W, &Settings::default());
    assert_eq!((r.status, r.period), (Status::NoReturn, None));
}

/// Right next to the vortex centre, an elliptic point, a bulk loop's period depends on its size
/// only to second order, so rounding of its start moves it by an ulp: loops `1e-2 … 1e-10` from
/// the centre are `ok` by every adaptive method at the defaults and at rtol 1e-12, inside their
/// bars and within `10 rtol` of the closed form (the limit `2√2 W` to all digits there). The
/// fan-centre rounding rule flagged them `ill-conditioned` from `1e-6` in.
#[test]
fn bulk_loops_next_to_the_vortex_centre_are_ok_and_right() {
    let field = Tracer::Bulk(Cell::new(W));
    let cell = Cell::new(W);
    let adaptive = Method::ALL.into_iter().filter(|m| m.info().adaptive());
    for method in adaptive {
        for rtol in [1e-10, 1e-12] {
            let s = Settings {
                method,
                rtol,
                atol: if rtol == 1e-10 { 1e-12 } else { 1e-14 },
                ..Settings::default()
            };
            for d in [1e-2, 1e-4, 1e-6, 1e-8, 1e-10] {
                for y0 in [0.5 * W - d, 0.5 * W + d] {
                    let what = format!("{method:?} rtol {rtol}, {d} from the centre");
                    let r = stripes::loops::measure_checked(
                        &field,
                        y0,
                        &Solver::Integrate(s),
                        Measure::Period,
                    );
                    assert_eq!(r.status, Status::Ok, "{what}: {:?}", r.reason);
                    let truth = stripes::reference::bulk_period(&cell, y0);
                    let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
                    assert!((t - truth).abs() <= bar, "{what}: {t} ± {bar:e}, {truth}");
                    assert!(
                        (t - truth).abs() <= 10.0 * rtol * truth,
                        "{what}: {t}, {truth}"
                    );
                }
            }
        }
    }
}

#[test]
fn small_core_loops_are_bulk_loops_for_30_70() {
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let (small, bulk) = (
        Tracer::new(Species::Small, Some(w), w.cell),
        Tracer::Bulk(w.cell),
    );
    let (lo, hi) = (W - w.xi_a, w.xi_a);
    assert!(lo < hi, "30:70 at Λ = 3/2 has a core");
    for k in 1..10 {
        let y0 = lo + (hi - lo) * k as f64 / 10.0;
        if (y0 - 0.5 * W).abs() < 1e-3 {
            continue;
        }
        let a = measure(&small, y0, &Settings::default());
        let b = measure(&bulk, y0, &Settings::default());
        assert_eq!(a.events, 1, "a core loop meets no boundary");
        assert!(
            (a.period.unwrap() - b.period.unwrap()).abs() < 1e-12,
            "y0={y0}"
        );
    }
    // Just outside the core the wave speeds the loop up.
    let y0 = lo - 0.05;
    let a = measure(&small, y0, &Settings::default()).period.unwrap();
    let b = measure(&bulk, y0, &Settings::default()).period.unwrap();
    assert!(a < 0.9 * b, "{a} vs bulk {b}");
}

/// The second midline crossing of a loop from a pure start: (A8), (A10) for small grains,
/// (B3) and its eye path (B4) for large.
fn partner(w: &Wave, species: Species, y0: f64) -> f64 {
    let cell = w.cell;
    let psi0 = cell.psi_mid(y0);
    let (l, e) = (w.lambda, w.phi_eye);
    let f: Box<dyn Fn(f64) -> f64> = match species {
        Species::Small => {
            let xi2 = w.xi_a + (psi0 - w.psi_a) / (e * e * l);
            let psi2 = w.psi_a + (2.0 * e - 1.0) * (psi0 - w.psi_a) / (e * e);
            Box::new(move |x| cell.psi_mid(x) - (psi2 - l * (1.0 - e) * (x - xi2)))
        }
        _ => {
            let xi2 = w.xi_c - (psi0 - w.psi_c) / ((1.0 - e) * (1.0 - e) * l);
            let psi2 = w.psi_c - (2.0 * e - 1.0) * (psi0 - w.psi_c) / ((1.0 - e) * (1.0 - e));
            Box::new(move |x| cell.psi_mid(x) - (psi2 + l * e * (x - xi2)))
        }
    };
    bisect(f, w.xi_a + 1e-12, w.xi_c - 1e-12).expect("the eye path meets the midline")
}

#[test]
fn an_eye_start_and_its_partner_start_share_one_period() {
    for &frac in &[0.7, 0.5] {
        let w = Wave::solve(1.5, W, frac).unwrap();
        let small = Tracer::new(Species::Small, Some(w), w.cell);
        let large = Tracer::new(Species::Large, Some(w), w.cell);
        // Small starts left of the core, and in (ξ_A, ...) right of it on the pure side
        // (ψ0 between ψ_A and 0); large starts right of C.
        let small_starts: Vec<f64> = (1..6).map(|k| w.xi_a * k as f64 / 14.0).collect();
        let large_starts: Vec<f64> = (1..6)
            .map(|k| w.xi_c + (W - w.xi_c) * k as f64 / 8.0)
            .filter(|&y| s(y) / 4.0 < -w.psi_c)
            .collect();
        for (field, starts, sp) in [
            (&small, &small_starts, Species::Small),
            (&large, &large_starts, Species::Large),
        ] {
            assert!(!starts.is_empty());
            for &y0 in starts.iter() {
                let p = partner(&w, sp, y0);
                assert!(p > w.xi_a && p < w.xi_c);
                let a = measure(field, y0, &Settings::default());
                let b = measure(field, p, &Settings::default());
                let (ta, tb) = (a.period.unwrap(), b.period.unwrap());
                assert!(
                    (ta - tb).abs() < 1e-9 * ta,
                    "{sp:?} f={frac} y0={y0} partner {p}: {ta} vs {tb}"
                );
            }
        }
    }
}

#[test]
fn closure_errors_stay_below_1e_9_with_the_default_method() {
    for &frac in &[0.7, 0.5] {
        let w = Wave::solve(1.5, W, frac).unwrap();
        for sp in Species::ALL {
            let field = Tracer::new(sp, Some(w), w.cell);
            let starts = field.even_starts(200);
            for r in sweep(
                &field,
                &starts,
                &Solver::Integrate(Settings::default()),
                Measure::Period,
                &Silent,
            ) {
                if r.status != Status::Ok {
                    // Only a stagnation point may fail: the centre for bulk (and core) tracers.
                    assert!(
                        (r.y0 - 0.5 * W).abs() < 1e-2,
                        "{sp:?} y0={}: {:?}",
                        r.y0,
                        r.status
                    );
                    continue;
                }
                let c = r.closure_error.unwrap();
                assert!(c < 1e-9, "{sp:?} f={frac} y0={}: closure {c:e}", r.y0);
            }
        }
    }
}

fn period(field: &Tracer, y0: f64) -> f64 {
    let r = measure(field, y0, &Settings::default());
    assert_eq!(r.status, Status::Ok, "y0={y0}");
    r.period.unwrap()
}

/// Periods along starts approaching a point: strictly growing without bound, or shrinking to 0.
/// Next to a wall, a loop through the wave may be flagged `ill-conditioned` at the last
/// distances (see `loops::earned`); the ones that are `ok` must grow, and at least four are.
fn grows(field: &Tracer, at: impl Fn(f64) -> f64, what: &str) {
    let t: Vec<f64> = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6]
        .iter()
        .filter_map(|&d| {
            let r = measure(field, at(d), &Settings::default());
            match r.status {
                Status::Ok => r.period,
                Status::IllConditioned if d < 1e-5 => None,
                other => panic!("{what}: d={d:e}: {other:?}"),
            }
        })
        .collect();
    assert!(t.len() >= 4, "{what}: {t:?}");
    for p in t.windows(2) {
        assert!(p[1] > p[0] + 0.5, "{what}: {t:?}");
    }
}

fn shrinks(field: &Tracer, at: impl Fn(f64) -> f64, what: &str) {
    let t: Vec<f64> = [1e-2, 1e-3, 1e-4, 1e-5]
        .iter()
        .map(|&d| period(field, at(d)))
        .collect();
    for p in t.windows(2) {
        assert!(p[1] < 0.6 * p[0], "{what}: {t:?}");
    }
    assert!(t[3] < 0.05, "{what}: {t:?}");
}

#[test]
fn periods_blow_up_at_corners_and_vanish_at_fan_centres() {
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let bulk = Tracer::Bulk(w.cell);
    let small = Tracer::new(Species::Small, Some(w), w.cell);
    let large = Tracer::new(Species::Large, Some(w), w.cell);
    grows(&bulk, |d| d, "bulk y -> 0");
    grows(&bulk, |d| W - d, "bulk y -> W");
    grows(&small, |d| d, "small y -> 0");
    grows(&small, |d| w.xi_c - d, "small y -> y_C");
    grows(&large, |d| w.xi_a + d, "large y -> y_A");
    grows(&large, |d| W - d, "large y -> W");
    shrinks(&large, |d| w.xi_c + d, "large y -> y_C from the pure side");
    shrinks(&large, |d| w.xi_c - d, "large y -> y_C through the eye");
    // 50:50: small grains now also wrap tightly round A.
    let w = Wave::solve(1.5, W, 0.5).unwrap();
    let small = Tracer::new(Species::Small, Some(w), w.cell);
    let large = Tracer::new(Species::Large, Some(w), w.cell);
    shrinks(&small, |d| w.xi_a - d, "50:50 small y -> y_A");
    shrinks(
        &small,
        |d| w.xi_a + d,
        "50:50 small y -> y_A through the eye",
    );
    shrinks(&large, |d| w.xi_c + d, "50:50 large y -> y_C");
    grows(&small, |d| w.xi_c - d, "50:50 small y -> y_C");
    grows(&large, |d| w.xi_a + d, "50:50 large y -> y_A");
}

#[test]
fn one_and_two_threads_give_identical_numbers() {
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    for sp in Species::ALL {
        let field = Tracer::new(sp, Some(w), w.cell);
        let starts = field.even_starts(64);
        let run = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| {
                    sweep(
                        &field,
                        &starts,
                        &Solver::Integrate(Settings::default()),
                        Measure::Period,
                        &Silent,
                    )
                })
        };
        let (one, two) = (run(1), run(2));
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(
                a.period.map(f64::to_bits),
                b.period.map(f64::to_bits),
                "{sp:?} y0={}",
                a.y0
            );
            assert_eq!(a.rhs_evals, b.rhs_evals);
        }
    }
}

#[test]
fn bad_starts_and_settings_are_refused() {
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let small = Tracer::new(Species::Small, Some(w), w.cell);
    let large = Tracer::new(Species::Large, Some(w), w.cell);
    let bulk = Tracer::Bulk(w.cell);
    for (f, y0) in [
        (&small, w.xi_c + 0.01),
        (&large, w.xi_a - 0.01),
        (&bulk, 0.0),
        (&bulk, W),
        (&bulk, f64::NAN),
        (&small, -0.1),
    ] {
        let e = f.check_start(y0).unwrap_err().to_string();
        assert!(e.starts_with("y0 = "), "{e}");
    }
    assert!(small.check_start(0.5).is_ok() && large.check_start(1.7).is_ok());
    for (bad, field) in [
        (
            Settings {
                rtol: 0.0,
                ..Settings::default()
            },
            "rtol",
        ),
        (
            Settings {
                rtol: -1e-3,
                ..Settings::default()
            },
            "rtol",
        ),
        (
            Settings {
                atol: 0.0,
                ..Settings::default()
            },
            "atol",
        ),
        (
            Settings {
                step: -0.1,
                ..Settings::default()
            },
            "step",
        ),
        (
            Settings {
                step: f64::NAN,
                ..Settings::default()
            },
            "step",
        ),
        (
            Settings {
                t_max: 0.0,
                ..Settings::default()
            },
            "t_max",
        ),
    ] {
        assert_eq!(bad.validate().unwrap_err().name, field);
    }
}

#[test]
fn a_method_that_fails_reports_its_status_not_a_number() {
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let small = Tracer::new(Species::Small, Some(w), w.cell);
    let short = Settings {
        t_max: 1.0,
        ..Settings::default()
    };
    let r = measure(&small, 0.4, &short);
    assert_eq!(
        (r.status, r.period, r.closure_error),
        (Status::NoReturn, None, None)
    );
    let few = Settings {
        method: Method::Dop853,
        max_steps: 5,
        ..Settings::default()
    };
    let r = measure(&small, 0.4, &few);
    assert_eq!((r.status, r.period), (Status::MaxSteps, None));
    let rk4 = Settings {
        method: Method::Rk4,
        step: 0.5,
        t_max: 3.0,
        ..Settings::default()
    };
    // A loop from 0.4 takes about 5 > t_max = 3: rk4 must say so rather than return a period.
    let r = measure(&small, 0.4, &rk4);
    assert_eq!((r.status, r.period), (Status::NoReturn, None));
}

/// `⟨u⟩ = (1/T)∮ u dt` over the bulk streamline through `(y0, 1/2)`, by the same substitution as
/// [`bulk_period_by_quadrature`]; on each sheet `z = 1/2 ± (1/2)√((s - s0)/s)`.
fn bulk_drift_by_quadrature(y0: f64) -> f64 {
    let eta0 = (y0 - 0.5 * W).abs();
    let k = PI / W;
    let a = 0.5 * k * eta0;
    let sinc = |t: f64| if t == 0.0 { a } else { (a * t).sin() / t };
    let u = |z: f64| 1.0 - (1.0 - z).powf(1.5);
    let parts = |x: f64| {
        let eta = eta0 * x.sin();
        let sv = (k * eta).cos();
        let q = 0.25 * PI - 0.5 * x;
        let (one_minus, one_plus) = (2.0 * q.sin().powi(2), 2.0 * q.cos().powi(2));
        let diff = 2.0 * (a * one_plus).sin() * (a * one_minus).sin();
        let dd = 2.0 * sinc(one_plus) * sinc(one_minus);
        let dt = eta0 / (sv * dd).sqrt();
        let r = 0.5 * (diff / sv).max(0.0).sqrt();
        (dt, dt * (u(0.5 + r) + u(0.5 - r)))
    };
    let t = 2.0 * common::adaptive(&|x| parts(x).0, -0.5 * PI, 0.5 * PI, 1e-14);
    let x = common::adaptive(&|x| parts(x).1, -0.5 * PI, 0.5 * PI, 1e-14);
    x / t
}

#[test]
fn bulk_drift_is_the_time_average_of_u_over_the_streamline() {
    let field = Tracer::Bulk(Cell::new(W));
    let tight = settings(Method::Dop853Regions, 1e-12);
    for &y0 in &[0.02, 0.3, 0.7, 1.1, 1.6, 1.83] {
        let exact = bulk_drift_by_quadrature(y0);
        let r = stripes::loops::measure_with(
            &field,
            y0,
            &Solver::Integrate(tight),
            Measure::PeriodAndDrift,
        );
        let d = r.drift.unwrap();
        assert!((d - exact).abs() < 1e-10, "y0={y0}: {d} vs {exact}");
        // The projected run gives no drift.
        assert_eq!(measure(&field, y0, &tight).drift, None);
    }
}

#[test]
fn species_drift_matches_the_exact_paths() {
    let tight = settings(Method::Dop853Regions, 1e-12);
    for frac in [0.7, 0.5] {
        let w = Wave::solve(1.5, W, frac).unwrap();
        for sp in Species::ALL {
            let field = Tracer::new(sp, Some(w), w.cell);
            for y0 in field.even_starts(20) {
                let exact = stripes::reference::exact_loop(&field, y0).unwrap().drift;
                let d = stripes::loops::measure_with(
                    &field,
                    y0,
                    &Solver::Integrate(tight),
                    Measure::PeriodAndDrift,
                )
                .drift
                .unwrap();
                assert!(
                    (d - exact).abs() < 1e-9,
                    "{frac} {sp:?} y0={y0}: {d} vs {exact}"
                );
            }
        }
    }
    // Bulk drift by the reference agrees with the test's own quadrature.
    let bulk = Tracer::Bulk(Cell::new(W));
    for y0 in [0.2, 0.8, 1.5] {
        let r = stripes::reference::exact_loop(&bulk, y0).unwrap().drift;
        assert!((r - bulk_drift_by_quadrature(y0)).abs() < 1e-12, "y0={y0}");
    }
}

/// No loop leaves the cell (its walls, base and surface carry no flux of any species). A run
/// that steps out of it says so: plain dopri5 at rtol 1e-4 carried small grains 1e-3 left of C
/// (30:70) out through the boundary within one formula and ended `step-underflow`, having
/// counted no work. The same start by dop853 stays inside and is `ok`.
#[test]
fn a_run_that_steps_out_of_the_cell_is_left_cell() {
    let wave = Wave::solve(1.5, W, 0.7).unwrap();
    let small = Tracer::new(Species::Small, Some(wave), wave.cell);
    let loose = |method| Settings {
        method,
        rtol: 1e-4,
        atol: 1e-6,
        ..Settings::default()
    };
    let y0 = wave.xi_c - 1e-3;
    let r = measure(&small, y0, &loose(Method::Dopri5));
    assert_eq!(r.status, Status::LeftCell, "{:?}", r.reason);
    assert!(r.rhs_evals > 0);
    let r = measure(&small, y0, &loose(Method::Dop853));
    assert_eq!(r.status, Status::Ok, "{:?}", r.reason);
}

/// A run that fails counts the work it did: ode_solvers reports none for a drive that stops on
/// its step cap, and a bulk loop cut off at five steps said it had cost nothing; large grains
/// next to A at Λ = 100 were `max-steps` "after 8 steps".
#[test]
fn a_failed_run_counts_its_work() {
    let field = Tracer::Bulk(Cell::new(W));
    let s = Settings {
        max_steps: 5,
        ..Settings::default()
    };
    let r = measure(&field, 0.3, &s);
    assert_eq!(r.status, Status::MaxSteps);
    // Dop853 takes twelve right-hand sides a step, and the steps up to the cap were taken.
    assert!(r.rhs_evals >= 12 * 4, "{} evaluations", r.rhs_evals);
    assert_eq!(r.steps, s.max_steps, "max-steps after {} steps", r.steps);
}
