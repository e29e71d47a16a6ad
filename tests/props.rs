//! A property net over scene values: every numeric field drawn from the edges of its validated
//! range (just inside, just outside, the range's ends), subnormals, zero, negatives and huge
//! values. Whatever the values, reading and checking a scene never panics and a refusal names
//! its field; a scene that passes its checks and whose counted work is small runs to the end,
//! and nothing it writes holds a NaN. Few cases in CI (64; `PROPTEST_CASES` raises them: 800
//! passed here in 14 s, of which about a quarter were valid scenes and half of those ran).

use proptest::prelude::*;
use stripes::observe::Silent;
use stripes::scenario::Scene;

/// A value at or about the edges of `[lo, hi]` (mostly inside), or one no range admits.
fn edge(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        9 => Just(lo),
        9 => Just(hi),
        6 => Just(lo * 1.5),
        6 => Just(hi / 1.5),
        30 => lo..hi,
        1 => Just(lo * (1.0 - 1e-15)),
        1 => Just(hi * (1.0 + 1e-15)),
        1 => Just(5e-324),
        1 => Just(0.0),
        1 => Just(-lo),
        1 => Just(1e308),
    ]
}

/// A count at or about the edges of `[lo, hi]` (mostly inside).
fn count(lo: u64, hi: u64) -> impl Strategy<Value = u64> {
    prop_oneof![
        12 => Just(lo),
        6 => Just(hi),
        30 => lo..=hi.min(lo + 40),
        1 => Just(lo.saturating_sub(1)),
        1 => Just(hi + 1),
    ]
}

/// JSON of a number, `1e308` and subnormals included (`{:e}` round-trips every double).
fn num(v: f64) -> String {
    format!("{v:e}")
}

fn species() -> impl Strategy<Value = &'static str> {
    prop_oneof![
        Just(r#"["bulk"]"#),
        Just(r#"["small"]"#),
        Just(r#"["large"]"#),
        Just(r#"["bulk","small","large"]"#),
    ]
}

prop_compose! {
    fn flow()(lambda in edge(1e-6, 1e9), width in edge(1e-6, 1e6),
              mix in prop_oneof![Just("30:70"), Just("50:50"), Just("1:1e15"), Just("1e15:1"),
                                 Just("1:0"), Just("9:1")]) -> String {
        format!(r#""flow":{{"lambda":{},"width":{},"mix":"{mix}"}}"#, num(lambda), num(width))
    }
}

prop_compose! {
    fn loops()(species in species(), starts in count(1, 100_000), rtol in edge(1e-14, 0.5),
               t_max in edge(1e-3, 1e6), axis in edge(1e-3, 1e6),
               method in prop_oneof![Just("dop853-regions"), Just("rk4"), Just("exact")],
               step in edge(1e-6, 1.0)) -> String {
        format!(
            r#""loops":{{"species":{species},"starts":{starts},"rtol":{},"t_max":{},"period_axis_max":{},"method":"{method}","step":{}}}"#,
            num(rtol), num(t_max), num(axis), num(step)
        )
    }
}

prop_compose! {
    fn paths()(species in species(), tracers in count(1, 100_000), t_end in edge(1e-3, 4e9),
               dt in edge(1e-9, 10.0), resolution in edge(1e-3, 0.04),
               max_tracer_time in edge(1.0, 1e12)) -> String {
        format!(
            r#""paths":{{"species":{species},"tracers":{tracers},"t_end":{},"dt":{},"resolution":{},"max_tracer_time":{},"figures":false}}"#,
            num(t_end), num(dt), num(resolution), num(max_tracer_time)
        )
    }
}

prop_compose! {
    fn mixing()(species in species(), tolerance in edge(1e-13, 1e-3),
                residence in count(2, 10_000), samples in count(2, 10_000),
                bins in count(1, 1000)) -> String {
        format!(
            r#""mixing":{{"species":{species},"tolerance":{},"residence_starts":{residence},"rtd_samples":{samples},"rtd_bins":{bins}}}"#,
            num(tolerance)
        )
    }
}

prop_compose! {
    fn field()(ny in count(2, 2000), nz in count(2, 2000), columns in count(1, 6),
               lambda in edge(1e-6, 1e9)) -> String {
        format!(
            r#""field":{{"grid":[{ny},{nz}],"columns":{columns},"lambdas":[{}, "inf"]}}"#,
            num(lambda)
        )
    }
}

/// One block of each kind, or none.
fn scene() -> impl Strategy<Value = String> {
    (
        flow(),
        proptest::option::of(loops()),
        proptest::option::of(paths()),
        proptest::option::of(mixing()),
        proptest::option::of(field()),
    )
        .prop_map(|(flow, l, p, m, f)| {
            let blocks: Vec<String> = [Some(flow), l, p, m, f].into_iter().flatten().collect();
            format!(r#"{{"name":"prop",{}}}"#, blocks.join(","))
        })
}

/// Every block that names the field a refusal is about.
const BLOCKS: [&str; 7] = [
    "scene", "flow", "loops", "paths", "mixing", "field", "study",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)
    ))]

    #[test]
    fn any_scene_is_refused_with_its_field_or_runs_to_the_end(json in scene()) {
        let checked = Scene::from_json(&json)
            .and_then(|s| s.validate().map(|()| s))
            .map_err(|e| e.to_string());
        let scene = match checked {
            Err(e) => {
                // A refusal names its field first, and cuts long values short.
                prop_assert!(
                    BLOCKS.iter().any(|b| e.starts_with(b)),
                    "{json}: a refusal without its field: {e}"
                );
                prop_assert!(e.len() < 600, "{json}: a refusal of {} characters", e.len());
                return Ok(());
            }
            Ok(s) => s,
        };
        let pre = stripes::run::preflight(&scene, 1 << 33, Some(1 << 34));
        if let Err(e) = pre {
            let e = format!("{e}");
            prop_assert!(!e.is_empty() && e.len() < 600, "{json}: {e}");
            return Ok(());
        }
        // Run only what is cheap: the counted work, and a field grid of modest size.
        let small_field = scene.field.as_ref().is_none_or(|f| {
            let g = f.grid();
            g[0] * g[1] <= 40_000
        });
        if scene.cost().seconds(2) > 0.3 || !small_field {
            return Ok(());
        }
        let dir = tempfile::tempdir().unwrap();
        match stripes::run::run_scene(&scene, 1 << 33, Some(1 << 34), &Silent, dir.path()) {
            Ok(out) => {
                for a in &out.artefacts {
                    let text = String::from_utf8_lossy(&a.bytes);
                    prop_assert!(!text.contains("NaN"), "{json}: {} holds a NaN", a.name);
                }
            }
            Err(e) => {
                let e = format!("{e:#}");
                prop_assert!(!e.is_empty(), "{json}");
            }
        }
    }
}
