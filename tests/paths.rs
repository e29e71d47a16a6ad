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
        e.starts_with("paths.dt = 0.000001") && e.contains("TiB at least, before its surface"),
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

/// Keeps the samples of every tracer at the sample indices asked for.
struct Keep {
    at: Vec<usize>,
    kept: std::collections::HashMap<(usize, usize, usize), [f64; 3]>,
}

impl stripes::paths::SampleSink for Keep {
    fn begin(&mut self, _: &stripes::paths::PathsData) -> Result<(), stripes::paths::SinkError> {
        Ok(())
    }
    fn frames(&mut self, f: &stripes::paths::Frames) -> Result<(), stripes::paths::SinkError> {
        for &k in &self.at {
            if (f.k0..f.k0 + f.len).contains(&k) {
                for (s, block) in f.blocks.iter().enumerate() {
                    for (i, p) in block.at(k) {
                        self.kept.insert((s, i, k), *p);
                    }
                }
            }
        }
        Ok(())
    }
}

/// The samples that end a stretch of continuous output (block ends at k = 255, 256, 511, the end
/// time) are where ode_solvers' dense output extrapolates its end: they must be as close to the
/// truth as the rest, for every species, next to the fan centres too.
#[test]
fn samples_at_block_ends_and_at_the_end_time_are_right() {
    let tight = Settings {
        rtol: 1e-13,
        atol: 1e-15,
        ..Settings::default()
    };
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let at = vec![254, 255, 256, 257, 511, 512, 600];
    let mut keep = Keep {
        at: at.clone(),
        kept: Default::default(),
    };
    let r = release(9, 6.0, 0.01);
    // Made in stage 1's own pass (the second integration is tested above, by `run`).
    assert!(r.one_pass());
    let data = r.run(&FLOW_30_70, 1 << 34, &Silent, &mut keep).unwrap();
    assert_eq!(data.samples, 601);
    for (s, sp) in data.species.iter().enumerate() {
        let tracer = Tracer::new(sp.species, Some(w), w.cell);
        for (i, &y0) in sp.starts.iter().enumerate() {
            for &k in &at {
                let p = keep.kept[&(s, i, k)];
                let d = run::<3, 4>(&tracer, y0, &tight, Goal::Until(k as f64 * 0.01), None);
                let e = (p[0] - d.state[2])
                    .hypot(p[1] - d.state[0])
                    .hypot(p[2] - d.state[1]);
                assert!(e < 1e-8, "{:?} y0 = {y0}, sample {k}: {e:e}", sp.species);
            }
        }
    }
    // One sample interval that is the whole run: its end is a partial step, not extrapolated.
    for sp in Species::ALL {
        let tracer = Tracer::new(sp, Some(w), w.cell);
        for y0 in tracer.even_starts(5) {
            let s = run::<3, 4>(
                &tracer,
                y0,
                &Settings::default(),
                Goal::Until(1.0),
                Some(1.0),
            );
            let d = run::<3, 4>(&tracer, y0, &tight, Goal::Until(1.0), None);
            assert_eq!(s.samples.len(), 2);
            assert!((s.samples[1] - d.state).norm() < 1e-8, "{sp:?} {y0}");
        }
    }
}

#[test]
fn the_sample_count_never_passes_the_end_time() {
    let mut r = release(3, 1.0, 1.0 / 3.0);
    assert_eq!(r.samples(), 4);
    r.dt = 0.33333333334;
    assert_eq!(r.samples(), 3);
    r.dt = 0.1;
    assert_eq!(r.samples(), 11);
}

/// A method too coarse for the flow leaves the cell: such paths are not `ok`, their samples stop
/// inside the cell, and neither the surface nor the end-time line holds a point outside it.
#[test]
fn paths_that_leave_the_cell_are_not_ok_and_stay_out_of_the_surface() {
    let mut r = release(12, 6.0, 0.05);
    r.settings.method = stripes::integrate::Method::Rk4;
    r.settings.step = 1.0;
    let mut keep = Keep {
        at: (0..r.samples()).collect(),
        kept: Default::default(),
    };
    let data = r.run(&FLOW_30_70, 1 << 34, &Silent, &mut keep).unwrap();
    let left: usize = data
        .species
        .iter()
        .map(|s| {
            s.status
                .iter()
                .filter(|st| **st == stripes::integrate::Status::LeftCell)
                .count()
        })
        .sum();
    assert!(left > 0, "rk4 at step 1 should leave the cell");
    for p in keep.kept.values() {
        assert!(stripes::paths::in_cell(p, W), "a sample at {p:?}");
    }
    for sp in &data.species {
        for p in sp.surface.points.iter().flatten().chain(&sp.end_line) {
            assert!(
                stripes::paths::in_cell(p, W),
                "{:?}: a surface point at {p:?}",
                sp.species
            );
        }
        for p in sp.highlight_paths.iter().flatten() {
            assert!(
                stripes::paths::in_cell(p, W),
                "{:?}: a highlight at {p:?}",
                sp.species
            );
        }
    }
}

/// Every end-time gap over 0.01 W that is left is counted (and so reported). With the
/// refinement held to a few tracers the end line keeps gaps; the old premise, release points a
/// rounding apart ending 4 % of W apart next to a fan centre at Λ = 0.5, was the eye's exit
/// missed by runs along its boundary (`events::eye_exit`), and those gaps are closed now.
#[test]
fn every_end_line_gap_left_is_counted() {
    let flow = stripes::flow::Flow {
        lambda: 0.5,
        width: W,
        small_fraction: 0.5,
    };
    let mut r = release(20, 20.0, 0.05);
    r.species = vec![Species::Small, Species::Large];
    r.refine_cap = 4;
    let data = r
        .run(&flow, 1 << 34, &Silent, &mut stripes::paths::Discard)
        .unwrap();
    let mut any = 0;
    for sp in &data.species {
        let over = sp
            .end_line
            .windows(2)
            .filter(|p| (p[0][1] - p[1][1]).hypot(p[0][2] - p[1][2]) > 0.01 * W)
            .count();
        assert!(
            over <= sp.gaps_left,
            "{:?}: {over} gaps, {} counted",
            sp.species,
            sp.gaps_left
        );
        any += sp.gaps_left;
    }
    assert!(any > 0, "no gap left with the refinement held to 4 tracers");
}

/// Each highlighted tracer is a different tracer, in the paper's colour order: five of a
/// release of many, fewer of a release of few (three tracers were highlighted five times, the
/// same path drawn in several colours).
#[test]
fn a_release_of_few_tracers_highlights_each_once() {
    let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
    for sp in Species::ALL {
        let tracer = Tracer::new(sp, Some(w), w.cell);
        for n in [1, 3, 200] {
            let starts = tracer.even_starts(n);
            let h = stripes::paths::highlighted(sp, Some(&w), w.width, &starts);
            let mut distinct = h.clone();
            distinct.sort_unstable();
            distinct.dedup();
            assert_eq!(distinct.len(), h.len(), "{sp:?}, {n} tracers: {h:?}");
            assert!(
                !h.is_empty() && h.len() <= n.min(5),
                "{sp:?}, {n} tracers: {h:?}"
            );
            if n == 200 {
                assert_eq!(h.len(), 5, "{sp:?}: {h:?}");
            }
        }
    }
    // Released, each highlighted path is drawn once.
    let mut r = release(3, 2.0, 0.1);
    r.species = vec![Species::Small];
    let data = r
        .run(&FLOW_30_70, 1 << 33, &Silent, &mut stripes::paths::Discard)
        .unwrap();
    let sp = &data.species[0];
    assert_eq!(sp.highlight_paths.len(), sp.highlighted.len());
    assert!(sp.highlighted.len() <= 3, "{:?}", sp.highlighted);
    // The figures' keys count the paths drawn (they said "five" for any release).
    let words = ["no", "one", "two", "three", "four", "five"];
    let key = |data: &stripes::paths::PathsData| {
        let n = data
            .species
            .iter()
            .map(|s| s.highlighted.len())
            .max()
            .unwrap();
        format!(
            "{} highlighted path{}",
            words[n],
            if n == 1 { "" } else { "s" }
        )
    };
    let big = release(40, 2.0, 0.1)
        .run(&FLOW_30_70, 1 << 33, &Silent, &mut stripes::paths::Discard)
        .unwrap();
    assert_eq!(key(&big), "five highlighted paths");
    for data in [&data, &big] {
        let want = key(data);
        for svg in [
            stripes::export::svg::paths_axis_svg(data, "t").unwrap(),
            stripes::export::svg::paths_3d_svg(data, "t").unwrap(),
        ] {
            let doc = roxmltree::Document::parse(&svg).unwrap();
            let texts: Vec<&str> = doc
                .descendants()
                .filter(|n| n.tag_name().name() == "text")
                .filter_map(|n| n.text())
                .collect();
            assert!(
                texts.iter().any(|t| t.trim() == want),
                "{want:?} not in {texts:?}"
            );
            assert!(
                data.species[0].highlighted.len() == 5 || !texts.iter().any(|t| t.contains("five")),
                "{texts:?}"
            );
        }
    }
}

/// The samples every `dt` to `t_end` that the run from `y0` made in its own pass (marks every
/// `stride` samples), which it must have made there and ended well.
fn pass_samples(
    field: &Tracer,
    y0: f64,
    settings: &Settings,
    t_end: f64,
    (dt, stride): (f64, usize),
) -> Vec<stripes::integrate::State<3>> {
    let goal = Goal::Until(t_end);
    let one = stripes::integrate::trace_sampled::<3, 4>(field, y0, settings, goal, (dt, stride));
    assert!(one.sampled_in_pass(dt), "y0 = {y0}: not in the pass");
    assert_eq!(one.run.status, stripes::integrate::Status::Ok);
    let mut s = Vec::new();
    one.sampler(field, settings, dt)
        .until(usize::MAX, &mut s)
        .unwrap();
    s
}

/// How far `p` lies from the run from `y0` at rtol 1e-13 that ends at `t`.
fn off_tight(field: &Tracer, y0: f64, p: &stripes::integrate::State<3>, t: f64) -> f64 {
    let tight = Settings {
        rtol: 1e-13,
        atol: 1e-15,
        ..Settings::default()
    };
    (p - run::<3, 4>(field, y0, &tight, Goal::Until(t), None).state).norm()
}

/// Samples made in the run's own pass (a release of 64 samples or more, by Dop853), with no
/// second integration: within 1e-8 of a run at rtol 1e-13 that ends at the sample time, as the
/// second integration's are, for every species, right next to the walls and the fan centres
/// (1e-12 … 1e-6 W) and next to the starts whose loops graze the wave.
///
/// Not asserted at a fan centre itself, where a tracer circles in place at 1e5 steps a unit
/// time and the reference at rtol 1e-13 runs out of steps, nor at a grazing start itself,
/// where the path hangs on where the steps fall whichever way it is sampled (see the README,
/// "Samples in one pass").
#[test]
fn samples_made_in_the_pass_are_within_1e_8_of_a_tight_run_at_the_singular_starts() {
    let settings = Settings::default();
    let (dt, stride) = (0.01, 20);
    for small in [0.7, 0.5] {
        let w = Wave::solve(1.5, W, small).unwrap();
        for sp in Species::ALL {
            let field = Tracer::new(sp, Some(w), w.cell);
            let (lo, hi) = field.domain();
            let mut starts = field.even_starts(3);
            for d in [1e-12, 1e-9, 1e-6] {
                starts.push(lo + d * W);
                starts.push(hi - d * W);
            }
            for g in [W - w.xi_a, W - w.xi_c] {
                let off_fans = [w.xi_a, w.xi_c].iter().all(|c| (g - c).abs() > 1e-6 * W);
                if g > lo && g < hi && off_fans {
                    starts.extend([g * (1.0 - 1e-9), g * (1.0 + 1e-9)]);
                }
            }
            for y0 in starts {
                let samples = pass_samples(&field, y0, &settings, 6.0, (dt, stride));
                assert_eq!(samples.len(), 601);
                assert!((samples[0][0] - y0).abs() < 1e-15 && samples[0][1] == 0.5);
                for k in (1..=600).step_by(97).chain([600]) {
                    let e = off_tight(&field, y0, &samples[k], k as f64 * dt);
                    assert!(
                        e < 1e-8,
                        "{small} {sp:?} y0 = {y0}, sample {k}: {e:e} from the tight run"
                    );
                }
            }
        }
    }
}

/// A pass keeps its samples up to `ONE_PASS_MAX_SAMPLES` a tracer at any end time (the crate's
/// output times, stepped by repeated addition, stay on the grid); far past it, where they drift
/// off, the pass is run again with a second integration, whose samples are those of `run`, bit
/// for bit.
#[test]
fn a_pass_keeps_its_samples_to_its_limit_and_one_that_loses_them_is_sampled_again() {
    use stripes::integrate::trace_sampled;
    use stripes::paths::ONE_PASS_MAX_SAMPLES;
    let settings = Settings::default();
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let field = Tracer::new(Species::Small, Some(w), w.cell);
    let y0 = field.even_starts(3)[1];
    let t_end = 20_000.0;
    let dt = t_end / (ONE_PASS_MAX_SAMPLES - 1) as f64;
    let s = pass_samples(&field, y0, &settings, t_end, (dt, 1));
    assert_eq!(s.len(), ONE_PASS_MAX_SAMPLES);

    let (t_end, dt) = (2500.0, 0.001);
    let lost = trace_sampled::<3, 4>(&field, y0, &settings, Goal::Until(t_end), (dt, 100));
    assert!(!lost.sampled_in_pass(dt));
    let mut s = Vec::new();
    lost.sampler(&field, &settings, dt)
        .until(usize::MAX, &mut s)
        .unwrap();
    let two = run::<3, 4>(&field, y0, &settings, Goal::Until(t_end), Some(dt));
    assert_eq!(s.len(), 2_500_001);
    assert!(
        s == two.samples,
        "the samples of a lost pass are the second integration's"
    );
}

/// The samples in a step that a located crossing cut are made again up to the crossing, not
/// read off that step's interpolant: built from stages past the crossing, in a formula
/// continued beyond its region, it put `x` of large grains beside the surface (where the
/// downslope speed is clamped) up to 7e-8 off at the default tolerance, isolated spikes among
/// samples 1e-11 right (found by an adversarial round: 5,000 large tracers, `t̃ = 2`).
#[test]
fn samples_beside_a_crossing_are_as_right_as_the_rest() {
    let settings = Settings::default();
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    let field = Tracer::new(Species::Large, Some(w), w.cell);
    let starts = field.even_starts(5000);
    let dt = 0.02;
    for (i, k) in [(18, 21), (117, 24), (141, 24)] {
        let y0 = starts[i];
        let s = pass_samples(&field, y0, &settings, 2.0, (dt, 1));
        for (k, p) in s.iter().enumerate().skip(k - 3).take(7) {
            let e = off_tight(&field, y0, p, k as f64 * dt);
            assert!(
                e < 1e-9,
                "large tracer {i}, sample {k}: {e:e} from the tight run"
            );
        }
    }
    // Leaving a pure region beside the surface (the second round: Λ = 0.05, 50:50, rtol 1e-9,
    // `y` 1.56e-9 off against 2.6e-10 from a second integration, 1.9e-10 sampled again).
    let loose = Settings {
        rtol: 1e-9,
        ..Settings::default()
    };
    let w = Wave::solve(0.05, W, 0.5).unwrap();
    let field = Tracer::new(Species::Large, Some(w), w.cell);
    let y0 = field.even_starts(5000)[93];
    let s = pass_samples(&field, y0, &loose, 2.1, (dt, 1));
    for (k, p) in s.iter().enumerate().skip(95).take(6) {
        let e = off_tight(&field, y0, p, k as f64 * dt);
        assert!(
            e < 6e-10,
            "large tracer 93 at Λ = 0.05, sample {k}: {e:e} from the tight run"
        );
    }
}
