//! Sampled 3-D paths (7.1)-(7.4): samples against runs that end at the sample times, fixed-step
//! runs that stop at the end time, and the memory guard of a release.

mod common;
use common::{FLOW_30_70, release};
use stripes::integrate::{Goal, Settings, run};
use stripes::observe::Silent;
use stripes::tracer::{Species, Tracer};
use stripes::wave::Wave;

const W: f64 = 1.85;

/// Samples come from the method's continuous output; each must be as close to the true path as
/// the run's own steps are: within 1e-8 of a run at rtol 1e-13 that ends at the sample time,
/// across the wave and its fans, for every species.
#[test]
fn samples_are_within_1e_8_of_a_tight_run_that_ends_there() {
    let settings = Settings::default();
    let tight = Settings {
        rtol: 1e-13,
        atol: 1e-15,
        ..Settings::default()
    };
    for small in [0.7, 0.5] {
        let w = Wave::solve(1.5, W, small).unwrap();
        for sp in Species::ALL {
            let field = Tracer::new(sp, Some(w), w.cell);
            for y0 in field.even_starts(5) {
                let sampled = run::<3, 4>(&field, y0, &settings, Goal::Until(6.0), Some(0.01));
                assert_eq!(sampled.status, stripes::integrate::Status::Ok);
                assert_eq!(sampled.samples.len(), 601);
                // t = 0 is the release point.
                let s0 = sampled.samples[0];
                assert!((s0[0] - y0).abs() < 1e-15 && s0[1] == 0.5 && s0[2] == 0.0);
                for k in (1..=600).step_by(37).chain([600]) {
                    let direct =
                        run::<3, 4>(&field, y0, &tight, Goal::Until(k as f64 * 0.01), None);
                    let d = (sampled.samples[k] - direct.state).norm();
                    assert!(
                        d < 1e-8,
                        "{small} {sp:?} y0 = {y0}, sample {k}: {d:e} from the tight run"
                    );
                }
            }
        }
    }
}

/// The guard counts what a streamed release really holds (its tracers, not its samples), with
/// checked arithmetic, and refuses a recording the disk cannot take.
#[test]
fn a_release_too_large_for_memory_or_disk_is_refused_with_the_need() {
    let big = release(100_000, 20.0, 0.01);
    let e = big.check_memory(1 << 30).unwrap_err().to_string();
    assert!(
        e.starts_with("paths.tracers = 100000") && e.contains("would need") && e.contains("GiB"),
        "{e}"
    );
    // 10,000 tracers × 2,001 samples fit in 1 GiB: memory does not grow with the samples.
    let mut one = release(10_000, 20.0, 0.01);
    one.species = vec![Species::Small];
    assert!(one.check_memory(1 << 30).is_ok());
    one.dt = 1e-6;
    assert!(one.check_memory(1 << 30).is_ok());
    // ... but the disk must hold them: 10,000 × 2e7 samples are about 20 TB.
    let e = one.check_disk(1 << 40).unwrap_err().to_string();
    assert!(
        e.starts_with("paths.dt = 0.000001") && e.contains("recording of about"),
        "{e}"
    );
    assert!(release(200, 20.0, 0.01).check_disk(1 << 30).is_ok());
    // Counts that overflow are refused, not wrapped.
    let mut huge = release(1, 20.0, 0.01);
    huge.tracers = usize::MAX;
    let e = huge.check_memory(u64::MAX).unwrap_err().to_string();
    assert!(e.contains("more than 16 EiB"), "{e}");
    let e = huge.check_disk(u64::MAX).unwrap_err().to_string();
    assert!(e.contains("more than 16 EiB"), "{e}");
    // A run is refused before any work.
    let e = big
        .run(&FLOW_30_70, 1 << 30, &Silent, &mut stripes::paths::Discard)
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
    // The samples come from rk4's own steps of at most 0.03 from sample to sample, the run's
    // end from steps from 0: both rk4, across the same shocks.
    assert!(
        (r.samples[20] - r.state).norm() < 1e-3,
        "{:?}",
        r.samples[20] - r.state
    );
}
