//! Path integration: one loop per species and method, and the figure-15 sweep.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stripes::integrate::{Goal, Method, Settings, run};
use stripes::loops::{Measure, Solver, measure, sweep, sweep_checked};
use stripes::observe::Silent;
use stripes::tracer::{Species, Tracer};
use stripes::wave::Wave;

fn one_loop(c: &mut Criterion) {
    let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let mut g = c.benchmark_group("loop");
    for method in Method::ALL {
        let settings = Settings {
            method,
            step: 1e-3,
            ..Settings::default()
        };
        // Starts that meet the wave for small and large grains (30:70, Λ = 3/2).
        for (sp, y0) in [
            (Species::Bulk, 0.3),
            (Species::Small, 0.3),
            (Species::Large, 1.7),
        ] {
            let field = Tracer::new(sp, Some(w), w.cell);
            g.bench_function(format!("{}/{}", method.name(), sp.name()), |b| {
                b.iter(|| measure(black_box(&field), black_box(y0), &settings))
            });
        }
    }
    g.finish();
}

fn fig15_sweep(c: &mut Criterion) {
    let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let jobs: Vec<(Tracer, Vec<f64>)> = Species::ALL
        .iter()
        .map(|&sp| {
            (
                Tracer::new(sp, Some(w), w.cell),
                Tracer::new(sp, Some(w), w.cell).even_starts(400),
            )
        })
        .collect();
    let settings = Settings::default();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(20);
    g.bench_function("fig15a-30-70 (3 x 400 loops)", |b| {
        b.iter(|| {
            jobs.iter()
                .map(|(f, s)| {
                    sweep(f, s, &Solver::Integrate(settings), Measure::Period, &Silent).len()
                })
                .sum::<usize>()
        })
    });
    // The same sweep with every loop's error bar (a check run at a hundredth of the
    // tolerance), as `loops` blocks and `stripes period` run it: side by side with the above.
    g.bench_function(
        "fig15a-30-70 checked (3 x 400 loops with error bars)",
        |b| {
            b.iter(|| {
                jobs.iter()
                    .map(|(f, s)| {
                        sweep_checked(f, s, &Solver::Integrate(settings), Measure::Period, &Silent)
                            .len()
                    })
                    .sum::<usize>()
            })
        },
    );
    g.finish();
}

fn one_path(c: &mut Criterion) {
    let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let settings = Settings::default();
    let mut g = c.benchmark_group("path");
    for (sp, y0) in [
        (Species::Bulk, 0.3),
        (Species::Small, 0.3),
        (Species::Large, 1.7),
    ] {
        let field = Tracer::new(sp, Some(w), w.cell);
        g.bench_function(format!("{}/t20-dt0.01", sp.name()), |b| {
            b.iter(|| {
                run::<3, 4>(
                    black_box(&field),
                    black_box(y0),
                    &settings,
                    Goal::Until(20.0),
                    Some(0.01),
                )
                .samples
                .len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, one_loop, fig15_sweep, one_path);
criterion_main!(benches);
