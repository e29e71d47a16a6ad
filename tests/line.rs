//! The released line's measures (figures 13, 14, 16, 17) against what holds independently of
//! them: the exact loops' drifts and periods, a rigorous bound on the ballistic spread, the
//! recorded paths' own returns, a brute-force dense line, and the line's length under finer
//! resolution.

mod common;
use common::{FLOW_30_70, release};
use stripes::line::SpeciesLine;
use stripes::loops::{Measure, exact};
use stripes::observe::Silent;
use stripes::paths::{Discard, PathsData, Release};
use stripes::tracer::{Species, Tracer, wave_for};

const FLOW_50_50: stripes::flow::Flow = stripes::flow::Flow {
    lambda: 1.5,
    width: 1.85,
    small_fraction: 0.5,
};

fn run(release: &Release, flow: &stripes::flow::Flow) -> PathsData {
    release.run(flow, 1 << 34, &Silent, &mut Discard).unwrap()
}

fn of(species: &[Species], tracers: usize, (t_end, dt): (f64, f64)) -> Release {
    Release {
        species: species.to_vec(),
        ..release(tracers, t_end, dt)
    }
}

fn tracer(sp: Species, flow: &stripes::flow::Flow) -> Tracer {
    let wave = wave_for(&[sp], flow).unwrap();
    Tracer::new(sp, wave, flow.cell())
}

/// Population standard deviation.
fn std(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// The ballistic limit and every start's rate agree with the closed-form loops (7.1)-(7.4) to
/// 1e-6 relative, for every species on both of the paper's mixes; bulk tracers keep ψ, so the
/// bulk limit comes from the bulk loops' drifts alone.
#[test]
fn the_ballistic_limit_and_the_turns_agree_with_the_exact_loops() {
    for flow in [FLOW_30_70, FLOW_50_50] {
        let data = run(&release(40, 2.0, 0.1), &flow);
        for line in &data.line {
            let tr = tracer(line.species, &flow);
            let exact: Vec<_> = line
                .starts
                .iter()
                .map(|s| exact(&tr, s.y0, Measure::PeriodAndDrift))
                .collect();
            let speeds: Vec<f64> = exact.iter().filter_map(|r| r.drift).collect();
            assert_eq!(speeds.len(), line.starts.len(), "{:?}", line.species);
            assert_eq!(line.loops_measured, line.starts.len());
            let limit = line.ballistic_limit.unwrap();
            let want = std(&speeds);
            assert!(
                ((limit - want) / want).abs() < 1e-6,
                "{:?} {}: {limit} against {want}",
                line.species,
                flow.small_fraction
            );
            for (s, e) in line.starts.iter().zip(&exact) {
                let nu = 1.0 / e.period.unwrap();
                assert!(
                    ((s.nu.unwrap() - nu) / nu).abs() < 1e-6,
                    "{:?} y0 = {}: ν {} against {nu}",
                    line.species,
                    s.y0,
                    s.nu.unwrap()
                );
            }
            for h in &line.highlighted {
                let e = exact[h.index].period.unwrap();
                let turns = data.t_end / e;
                assert!(((h.turns.unwrap() - turns) / turns).abs() < 1e-6);
            }
        }
    }
}

/// Each tracer moves as `x(t) = U t + p(t)` with `|p| <= T` (the downslope speed lies in
/// [0, 1] and `p` returns to 0 every loop), so `|σ_x(t)/t − σ_U| <= max T / t` at every time:
/// the spread is ballistic, and `σ_x/t` tends to the limit at that rate.
#[test]
fn the_spread_tends_to_its_ballistic_limit_within_the_loops_bound() {
    let data = run(&of(&Species::ALL, 30, (300.0, 3.0)), &FLOW_30_70);
    for line in &data.line {
        let limit = line.ballistic_limit.unwrap();
        let t_max = line
            .starts
            .iter()
            .filter_map(|s| s.period)
            .fold(0.0, f64::max);
        for t in line.times.iter().filter(|t| t.t > 0.0) {
            let off = (t.x_std / t.t - limit).abs();
            assert!(
                off <= t_max / t.t,
                "{:?} t = {}: σ_x/t = {} against {limit} (bound {})",
                line.species,
                t.t,
                t.x_std / t.t,
                t_max / t.t
            );
        }
        let last = line.times.last().unwrap();
        assert!(
            (last.x_std / last.t - limit).abs() < 0.05 * limit,
            "{:?}",
            line.species
        );
    }
}

/// The turns `t_end/T(ỹ0)` of the highlighted tracers are the returns their recorded paths
/// make: the path crosses `z̃ = 1/2` in its starting direction once a loop. On the paper's
/// flow the bulk green path makes "nearly four" turns by `t = 20`, the magenta about 1.75.
#[test]
fn the_highlighted_turns_are_the_returns_of_the_recorded_paths() {
    let data = run(&release(200, 20.0, 0.01), &FLOW_30_70);
    for (sp, line) in data.species.iter().zip(&data.line) {
        for (k, h) in line.highlighted.iter().enumerate() {
            let path = &sp.highlight_paths[k];
            assert_eq!(sp.highlight_stride, 1);
            let dir = (path[1][2] - 0.5).signum();
            let returns = path
                .windows(2)
                .skip(1)
                .filter(|w| (w[0][2] - 0.5) * dir < 0.0 && (w[1][2] - 0.5) * dir >= 0.0)
                .count();
            let turns = h.turns.unwrap();
            let frac = turns - turns.floor();
            if frac > 0.02 && frac < 0.98 {
                assert_eq!(
                    returns,
                    turns.floor() as usize,
                    "{:?} path {k} from {}: {turns} turns",
                    line.species,
                    h.y0
                );
            }
        }
    }
    let bulk = &data.line[0];
    let (magenta, green) = (
        bulk.highlighted[0].turns.unwrap(),
        bulk.highlighted[4].turns.unwrap(),
    );
    assert!((3.5..4.0).contains(&green), "green: {green}");
    assert!((1.5..2.0).contains(&magenta), "magenta: {magenta}");
    assert!((bulk.turns_between.unwrap() - (green - magenta)).abs() < 1e-12);
}

/// At small times the refined line's length is the length of a brute-force dense line of
/// 3,980 evenly released tracers (every 199th of them a start of the 20-tracer line) over the
/// same stretch of release points, within the two error bars, for every species.
#[test]
fn the_length_at_small_times_is_the_dense_lines() {
    for sp in Species::ALL {
        let coarse = run(&of(&[sp], 20, (1.0, 0.05)), &FLOW_30_70);
        let dense = run(&of(&[sp], 20 * 199, (1.0, 0.05)), &FLOW_30_70);
        let c = &coarse.line[0];
        let (first, last) = (coarse.species[0].starts[0], coarse.species[0].starts[19]);
        let s = &dense.species[0].surface;
        let span: Vec<usize> = (0..s.starts.len())
            .filter(|&r| s.starts[r] >= first - 1e-12 && s.starts[r] <= last + 1e-12)
            .collect();
        assert!((s.starts[span[0]] - first).abs() < 1e-12, "{sp:?}");
        assert!(
            (s.starts[*span.last().unwrap()] - last).abs() < 1e-12,
            "{sp:?}"
        );
        for (col, a) in c.times.iter().enumerate() {
            assert!(a.converged(), "{sp:?} t = {}", a.t);
            // Brute force: every dense segment outside the cores, and every other row for its
            // own error; a segment across a core's edge is left out, which may cost the
            // longest of the edge segments at each edge.
            let outside = |y: f64| c.cores.iter().all(|k| y <= k[0] || y >= k[1]);
            let line = |step: usize, three_d: bool| -> (f64, f64) {
                let mut idx: Vec<usize> = span.iter().copied().step_by(step).collect();
                if idx.last() != span.last() {
                    idx.push(*span.last().unwrap());
                }
                let (mut sum, mut edge) = (0.0, 0.0f64);
                for w in idx.windows(2) {
                    let (p, q) = (s.points[w[0]][col], s.points[w[1]][col]);
                    let d2 = (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                    let d = if three_d {
                        (d2 + (p[0] - q[0]).powi(2)).sqrt()
                    } else {
                        d2.sqrt()
                    };
                    match (outside(s.starts[w[0]]), outside(s.starts[w[1]])) {
                        (true, true) => sum += d,
                        (false, false) => {}
                        _ => edge = edge.max(d),
                    }
                }
                (sum, edge)
            };
            for (three_d, l, e) in [
                (false, a.length_2d, a.length_2d_error),
                (true, a.length_3d, a.length_3d_error),
            ] {
                let ((brute, edge), (coarser, _)) = (line(1, three_d), line(2, three_d));
                let bar =
                    e + (brute - coarser).abs() + 2.0 * c.cores.len() as f64 * edge + 1e-12 * brute;
                assert!(
                    (l - brute).abs() <= bar,
                    "{sp:?} t = {} (3-D {three_d}): {l} ± {e} against the dense {brute} (bar {bar})",
                    a.t
                );
            }
        }
        // The release line itself: straight, its length its span's.
        let l0 = &c.times[0];
        assert!((l0.length_2d + l0.length_2d_core - (last - first)).abs() < 1e-12);
        assert!(l0.length_2d_error < 1e-12 && l0.layers == 1);
    }
}

/// Doubling the resolution changes the reported length by less than its stated uncertainty, at
/// a few times on the paper's 30:70 flow, for each species.
#[test]
fn the_length_converges_under_refinement() {
    let at =
        |line: &SpeciesLine, t: f64| *line.times.iter().find(|x| (x.t - t).abs() < 1e-9).unwrap();
    for sp in Species::ALL {
        let base = of(&[sp], 50, (20.0, 0.2));
        let fine = Release {
            resolution: base.resolution / 2.0,
            ..base.clone()
        };
        let (a, b) = (run(&base, &FLOW_30_70), run(&fine, &FLOW_30_70));
        for t in [5.0, 10.0, 20.0] {
            let (x, y) = (at(&a.line[0], t), at(&b.line[0], t));
            assert!(x.converged() && y.converged(), "{sp:?} t = {t}");
            assert!(y.resolution <= x.resolution, "{sp:?} t = {t}");
            for (l, e, lf) in [
                (x.length_2d, x.length_2d_error, y.length_2d),
                (x.length_3d, x.length_3d_error, y.length_3d),
            ] {
                assert!(
                    (lf - l).abs() <= e,
                    "{sp:?} t = {t}: {l} ± {e}, at twice the resolution {lf}"
                );
            }
        }
    }
}

/// The release line crosses its probe (the vertical through its middle) once at `t = 0`, and
/// winds into more layers as it turns: the bulk half-line from the vortex centre to a wall end
/// turns `t·|ν_in − ν_out|` times about the centre relative to its inner end, and each turn
/// crosses the vertical through the centre twice, above and below.
#[test]
fn the_layers_start_at_one_and_grow() {
    let data = run(&release(60, 20.0, 0.2), &FLOW_30_70);
    for line in &data.line {
        assert_eq!(line.times[0].layers, 1, "{:?}", line.species);
        let (mid, last) = (
            &line.times[line.times.len() / 4],
            line.times.last().unwrap(),
        );
        assert!(
            last.layers > mid.layers && mid.layers > 1,
            "{:?}: {} then {} layers",
            line.species,
            mid.layers,
            last.layers
        );
    }
    let bulk = &data.line[0];
    let (inner, outer) = (&bulk.starts[bulk.starts.len() / 2], &bulk.starts[0]);
    let turns = 20.0 * (inner.nu.unwrap() - outer.nu.unwrap()).abs();
    let last = bulk.times.last().unwrap();
    assert!(
        last.layers as f64 >= 2.0 * (turns.floor() - 1.0),
        "{} layers for {turns} relative turns",
        last.layers
    );
}

/// The line is measured on a release alone: its resolution asked of another block is refused
/// with the field and where it belongs, and out of its range with the range.
#[test]
fn line_fields_are_checked_and_placed() {
    let flow = r#""flow":{"lambda":1.5,"width":1.85,"mix":"30:70"}"#;
    let load = |block: &str| {
        stripes::scenario::Scene::from_json(&format!(r#"{{"name":"x",{flow},{block}}}"#))
            .and_then(|s| s.validate().map(|()| s))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    for block in ["loops", "mixing", "study", "field"] {
        let e = load(&format!(r#""{block}":{{"resolution":0.02}}"#)).unwrap_err();
        assert!(
            e.starts_with(&format!("{block}.resolution = 0.02")) && e.contains("paths.resolution"),
            "{e}"
        );
    }
    for bad in ["0", "0.05", "0.2", "1e-4", "-0.04"] {
        let e = load(&format!(r#""paths":{{"resolution":{bad}}}"#)).unwrap_err();
        assert!(e.starts_with("paths.resolution"), "{bad}: {e}");
    }
    assert!(load(r#""paths":{"resolution":0.02}"#).is_ok());
}
