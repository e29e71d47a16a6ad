//! Sampled 3-D paths (7.1)-(7.4): samples against runs that end at the sample times, fixed-step
//! runs that stop at the end time, and the memory guard of a release.

mod common;
use common::{FLOW_30_70, release};
use stripes::integrate::{Goal, Settings, run};
use stripes::observe::Silent;
use stripes::tracer::{Species, Tracer};
use stripes::wave::Wave;

const W: f64 = 1.85;

#[test]
fn samples_are_the_integrated_states_at_the_sample_times() {
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let settings = Settings::default();
    for sp in Species::ALL {
        let field = Tracer::new(sp, Some(w), w.cell);
        let y0 = match sp {
            Species::Large => 1.6,
            _ => 0.4,
        };
        let sampled = run::<3, 4>(&field, y0, &settings, Goal::Until(4.0), Some(0.1));
        assert_eq!(sampled.samples.len(), 41);
        // t = 0 is the release point.
        assert_eq!(
            (
                sampled.samples[0][0],
                sampled.samples[0][1],
                sampled.samples[0][2]
            ),
            (y0, 0.5, 0.0)
        );
        for k in [3usize, 17, 29, 40] {
            let direct = run::<3, 4>(&field, y0, &settings, Goal::Until(k as f64 * 0.1), None);
            let d = (sampled.samples[k] - direct.state).norm();
            assert!(
                d < 1e-8,
                "{sp:?} sample {k}: {d:e} from a run that ends there"
            );
        }
    }
}

#[test]
fn a_release_too_large_for_memory_is_refused_with_the_need() {
    let s = release(100_000, 20.0, 1e-4);
    let e = s.check_memory(24 << 30).unwrap_err().to_string();
    assert!(
        e.starts_with("paths.tracers = 100000") && e.contains("would need") && e.contains("TiB"),
        "{e}"
    );
    assert!(release(200, 20.0, 0.01).check_memory(24 << 30).is_ok());
    let e = s
        .run(&FLOW_30_70, 24 << 30, &Silent)
        .unwrap_err()
        .to_string();
    assert!(e.contains("would need"), "{e}");
}

#[test]
fn fixed_step_paths_end_at_the_end_time_with_every_sample() {
    // A step that does not divide the end time must not carry the run past it.
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let settings = Settings {
        method: stripes::integrate::Method::Rk4,
        step: 0.03,
        ..Settings::default()
    };
    let field = Tracer::new(Species::Small, Some(w), w.cell);
    let r = run::<3, 4>(&field, 0.4, &settings, Goal::Until(2.0), Some(0.1));
    assert_eq!(r.status, stripes::integrate::Status::Ok);
    assert_eq!(r.t, 2.0);
    assert_eq!(r.samples.len(), 21);
    assert_eq!(r.samples[20], r.state);
}
