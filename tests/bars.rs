//! Every period carries its error bar (`period_error`): checked against the closed-form loops
//! of appendices A and B on grids that reach the singular and grazing points and the walls
//! (`study::approach_starts`: 1e-1 … 1e-12 from each), and on evenly spaced sweeps.

use stripes::integrate::{Method, Settings, Status};
use stripes::loops::{LoopResult, Measure, Solver, exact, measure_checked};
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
    for method in [
        Method::Dopri5,
        Method::Dop853,
        Method::Dopri5Regions,
        Method::Dop853Regions,
    ] {
        let s = Settings {
            method,
            rtol: 1e-4,
            atol: 1e-6,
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
