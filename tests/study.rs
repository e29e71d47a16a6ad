//! The accuracy-cost study and its bars.

use stripes::flow::Flow;
use stripes::integrate::Method;
use stripes::observe::Silent;
use stripes::scenario::StudySpec;
use stripes::study::{StudyData, run};
use stripes::tracer::Species;

fn study(s: &StudySpec, lambda: f64, width: f64, small_fraction: f64) -> StudyData {
    s.validate().unwrap();
    let flow = Flow {
        lambda,
        width,
        small_fraction,
    };
    run(&s.plan(), &flow, &Silent).unwrap()
}

fn spec(methods: Vec<Method>, rtols: Vec<f64>, starts: usize) -> StudySpec {
    StudySpec {
        species: Species::ALL.to_vec(),
        starts,
        rk4_steps: vec![0.01],
        rtols,
        methods,
        singular_margin: 1e-3,
        approach: false,
    }
}

#[test]
fn dop853_regions_clears_the_bars_on_both_mixes() {
    for frac in [0.7, 0.5] {
        let s = spec(
            vec![Method::Dop853, Method::Dop853Regions],
            vec![1e-12],
            100,
        );
        let data = study(&s, 1.5, 1.85, frac);
        let bars = data.bars.expect("bars at rtol 1e-12");
        for (sp, e) in &bars.dop853_regions_max_error_at_1e_12 {
            let e = e.unwrap();
            assert!(e <= 1e-10, "{frac} {sp:?}: max error {e:e}");
        }
        for (sp, r) in &bars.eval_ratio_to_bulk_at_1e_12 {
            let r = &r.unwrap();
            assert!(*r <= 1.5, "{frac} {sp:?}: ratio {r}");
        }
        for p in &bars.plain_vs_regions_at_1e_12 {
            let sp = p.species;
            if sp == Species::Bulk {
                // Bulk tracers meet no boundary: the two runs are the same run.
                assert_eq!(p.plain_evals, p.regions_evals);
                continue;
            }
            assert!(
                p.plain_evals > 1.5 * p.regions_evals,
                "{frac} {sp:?}: {p:?}"
            );
            assert!(
                p.plain_max_error.unwrap() > p.regions_max_error.unwrap(),
                "{frac} {sp:?}"
            );
        }
    }
}

#[test]
fn tighter_tolerances_give_smaller_errors_for_the_region_methods() {
    let s = spec(
        vec![Method::Dopri5Regions, Method::Dop853Regions],
        vec![1e-4, 1e-7, 1e-10],
        60,
    );
    let data = study(&s, 1.5, 1.85, 0.7);
    for sp in Species::ALL {
        for m in [Method::Dopri5Regions, Method::Dop853Regions] {
            let errs: Vec<f64> = data
                .rows
                .iter()
                .filter(|r| r.species == sp && r.method == m)
                .map(|r| r.median_rel_error.unwrap())
                .collect();
            assert_eq!(errs.len(), 3);
            assert!(
                errs[0] > 10.0 * errs[1] && errs[1] > 10.0 * errs[2],
                "{sp:?} {m:?}: {errs:?}"
            );
            let evals: Vec<f64> = data
                .rows
                .iter()
                .filter(|r| r.species == sp && r.method == m)
                .map(|r| r.mean_rhs_evals)
                .collect();
            assert!(
                evals[0] < evals[1] && evals[1] < evals[2],
                "{sp:?} {m:?}: {evals:?}"
            );
        }
    }
}

#[test]
fn rk4_breaks_down_in_the_tiny_loops_round_a_fan_centre() {
    // 50:50: small loops shrink to nothing round A, large loops round C.
    let s = StudySpec {
        rk4_steps: vec![0.2, 0.05, 0.01],
        ..spec(vec![Method::Rk4], vec![], 200)
    };
    let data = study(&s, 1.5, 1.85, 0.5);
    let w = data.wave;
    let special = [0.0, w.xi_a, w.xi_c, w.width];
    for (sp, centre) in [(Species::Small, w.xi_a), (Species::Large, w.xi_c)] {
        for row in data.rows.iter().filter(|r| r.species == sp) {
            let errors = |keep: &dyn Fn(f64) -> bool| -> Vec<f64> {
                row.points
                    .iter()
                    .filter(|p| keep(p.y0))
                    .filter_map(|p| p.rel_error)
                    .collect()
            };
            let near = errors(&|y| (y - centre).abs() < 0.02);
            let mut far = errors(&|y| special.iter().all(|c| (y - c).abs() > 0.2));
            far.sort_by(f64::total_cmp);
            let worst_near = near.iter().cloned().fold(0.0, f64::max);
            let typical = far[far.len() / 2];
            assert!(
                worst_near > 5.0 * typical,
                "{sp:?} h={}: worst near the fan centre {worst_near:e}, typical {typical:e}",
                row.tolerance
            );
            assert!(
                row.points
                    .iter()
                    .any(|p| p.failed && (p.y0 - centre).abs() < 0.02)
            );
        }
    }
}

#[test]
fn bad_study_blocks_are_refused() {
    let base = spec(vec![Method::Dop853Regions], vec![1e-8], 50);
    for (bad, field) in [
        (
            StudySpec {
                starts: 5,
                ..base.clone()
            },
            "study.starts",
        ),
        (
            StudySpec {
                methods: vec![],
                ..base.clone()
            },
            "study.methods",
        ),
        (
            StudySpec {
                species: vec![Species::Small, Species::Small],
                ..base.clone()
            },
            "study.species[1]",
        ),
        (
            StudySpec {
                rtols: vec![],
                ..base.clone()
            },
            "study.rtols",
        ),
        (
            StudySpec {
                rtols: vec![2.0],
                ..base.clone()
            },
            "study.rtols[0]",
        ),
        (
            StudySpec {
                methods: vec![Method::Rk4],
                rk4_steps: vec![0.0],
                ..base.clone()
            },
            "study.rk4_steps[0]",
        ),
        (
            StudySpec {
                singular_margin: -1.0,
                ..base.clone()
            },
            "study.singular_margin",
        ),
    ] {
        assert_eq!(bad.validate().unwrap_err().path, field);
    }
}
