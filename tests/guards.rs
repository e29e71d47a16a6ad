//! Holes an adversarial round found (issue 17), each reproduced first: a figure loop that never
//! ended, an output name taken by a file, a closed or full stdout, bytes after a scene, an
//! endless starts file, refusals without their field, and `exact` past `--t-max`.

mod common;
use common::{stripes, text};
use std::process::{Command, Stdio};

const FLOW: &str = r#""flow":{"lambda":1.5,"width":1.85,"mix":"30:70"}"#;

fn scene(dir: &std::path::Path, body: &str) -> std::path::PathBuf {
    let p = dir.join("s.json");
    std::fs::write(&p, body).unwrap();
    p
}

#[test]
fn an_axis_a_figure_cannot_use_is_refused_and_the_smallest_allowed_one_draws() {
    let d = tempfile::tempdir().unwrap();
    let bad = format!(
        r#"{{"name":"pam",{FLOW},"loops":{{"species":["bulk"],"starts":1,"period_axis_max":5e-324}}}}"#
    );
    let o = stripes(
        &["run", scene(d.path(), &bad).to_str().unwrap(), "--out", "o"],
        d.path(),
    );
    assert!(!o.status.success());
    assert!(text(&o).contains("loops.period_axis_max"), "{}", text(&o));
    let ok = format!(
        r#"{{"name":"pam",{FLOW},"loops":{{"species":["bulk"],"starts":3,"period_axis_max":1e-3}}}}"#
    );
    let o = stripes(
        &["run", scene(d.path(), &ok).to_str().unwrap(), "--out", "o"],
        d.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(d.path().join("o/pam/loops.svg").exists());
}

#[test]
fn a_file_where_the_scene_folder_goes_is_refused_and_kept() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("f"), b"mine").unwrap();
    // What a crash left: a staging *file* (cleanup once assumed folders).
    std::fs::write(out.join(".g.staging-99999"), b"left").unwrap();
    let s = format!(r#"{{"name":"f",{FLOW},"field":{{"grid":[4,4]}}}}"#);
    let o = stripes(
        &["run", scene(d.path(), &s).to_str().unwrap(), "--out", "o"],
        d.path(),
    );
    assert!(!o.status.success());
    assert!(
        text(&o).contains("exists and is not a folder"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(out.join("f")).unwrap(), b"mine");
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, vec!["f".to_string()], "staging left behind: {left:?}");
    // Another scene on the same --out still runs.
    let s = format!(r#"{{"name":"g",{FLOW},"field":{{"grid":[4,4]}}}}"#);
    let o = stripes(
        &["run", scene(d.path(), &s).to_str().unwrap(), "--out", "o"],
        d.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_device_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_stripes"))
        .args([
            "period",
            "--lambda",
            "1.5",
            "--mix",
            "30:70",
            "--species",
            "small",
            "--starts",
            "20000",
        ])
        .current_dir(d.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read one line, then hang up, as `| head -1` does.
    {
        use std::io::BufRead;
        let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
        let mut line = String::new();
        out.read_line(&mut line).unwrap();
        assert_eq!(line.trim(), "[");
    }
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("panicked"), "{}", text(&o));
    if std::path::Path::new("/dev/full").exists() {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_stripes"))
            .args(["wave", "--lambda", "1.5", "--mix", "30:70"])
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert!(
            text(&o).contains("writing to standard output"),
            "{}",
            text(&o)
        );
    }
}

#[test]
fn anything_after_the_scene_object_is_refused_with_its_place() {
    let one = format!(r#"{{"name":"a",{FLOW},"field":{{"grid":[4,4]}}}}"#);
    for tail in [" xyz", "]]]", &format!("\n{one}"), " \u{0}"] {
        let e = stripes::scenario::Scene::from_json(&format!("{one}{tail}"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("nothing after it") && e.contains("column"),
            "{tail:?}: {e}"
        );
    }
    assert!(stripes::scenario::Scene::from_json(&format!("{one}\n\n  ")).is_ok());
}

#[test]
fn a_starts_file_is_read_as_a_bounded_stream() {
    let d = tempfile::tempdir().unwrap();
    let period = |file: &str| {
        stripes(
            &[
                "period",
                "--lambda",
                "1.5",
                "--mix",
                "30:70",
                "--species",
                "small",
                "--y0-file",
                file,
            ],
            d.path(),
        )
    };
    let o = period("/dev/zero");
    assert!(!o.status.success());
    assert!(text(&o).contains("line 1: longer than"), "{}", text(&o));
    std::fs::write(d.path().join("bad.txt"), "0.3\n# note\n0.4\nzero\n").unwrap();
    let o = period("bad.txt");
    assert!(
        text(&o).contains("line 4: \"zero\" is not a number"),
        "{}",
        text(&o)
    );
    let many: String = (0..1_000_001).map(|_| "0.3\n").collect();
    std::fs::write(d.path().join("many.txt"), many).unwrap();
    let o = period("many.txt");
    assert!(
        text(&o).contains("more than 1000000 starts"),
        "{}",
        text(&o)
    );
    std::fs::write(d.path().join("ok.json"), "  [0.3, 0.4]").unwrap();
    let o = period("ok.json");
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn refusals_name_their_field_before_any_work() {
    let check = |body: String, needle: &str| {
        let e = stripes::scenario::Scene::from_json(&body)
            .and_then(|s| s.validate().map(|()| s))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{needle}: {e}");
        assert!(e.len() < 300, "{e}");
    };
    check(
        format!(r#"{{"name":"a",{FLOW},"field":{{"lambdas":[1.5,1e308]}}}}"#),
        "field.lambdas[1]",
    );
    for mix in ["1e16:1", "1:1e-300"] {
        check(
            format!(r#"{{"name":"a","flow":{{"lambda":1.5,"width":1.85,"mix":"{mix}"}}}}"#),
            "flow.mix",
        );
    }
    let many: Vec<String> = (0..100_001).map(|_| "0.3".to_string()).collect();
    check(
        format!(
            r#"{{"name":"a",{FLOW},"loops":{{"y0":[{}]}}}}"#,
            many.join(",")
        ),
        "loops.y0",
    );
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("s.json");
    std::fs::write(&p, b"{\"name\":\"a\",\n\"flow\":\xff}").unwrap();
    let e = format!("{:#}", stripes::scenario::Scene::load(&p).unwrap_err());
    assert!(e.contains("not UTF-8 text at line 2, column 8"), "{e}");
}

#[test]
fn exact_gives_up_past_t_max_as_the_integrators_do() {
    let d = tempfile::tempdir().unwrap();
    let statuses = |t_max: &str| -> Vec<(String, bool)> {
        let o = stripes(
            &[
                "period",
                "--lambda",
                "0.5",
                "--width",
                "2",
                "--mix",
                "70:30",
                "--species",
                "large",
                "--starts",
                "5",
                "--method",
                "exact",
                "--t-max",
                t_max,
            ],
            d.path(),
        );
        assert!(o.status.success(), "{}", text(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v.as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    r["status"].as_str().unwrap().to_string(),
                    r["period"].is_null(),
                )
            })
            .collect()
    };
    assert!(
        statuses("1")
            .iter()
            .all(|(s, none)| s == "no-return" && *none)
    );
    assert!(statuses("100").iter().all(|(s, none)| s == "ok" && !*none));
}

#[test]
fn paths_work_over_its_budget_is_refused_with_the_estimate_and_the_field_that_raises_it() {
    let validate = |paths: &str| {
        stripes::scenario::Scene::from_json(&format!(r#"{{"name":"p",{FLOW},"paths":{paths}}}"#))
            .and_then(|s| s.validate().map(|()| s))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    for (paths, field) in [
        (
            r#"{"tracers":1,"t_end":0.1,"dt":1e-9}"#,
            "paths.max_samples",
        ),
        (r#"{"tracers":1,"t_end":4e9,"dt":40}"#, "paths.max_samples"),
        (r#"{"tracers":100000}"#, "paths.max_samples"),
        (
            r#"{"tracers":1,"t_end":4e9,"dt":4e6}"#,
            "paths.max_tracer_time",
        ),
    ] {
        let e = validate(paths).unwrap_err();
        assert!(e.contains(field) && e.contains("about"), "{paths}: {e}");
    }
    // Raised, the same work passes the budget (the memory and disk guards still apply).
    assert!(validate(r#"{"tracers":100000,"max_samples":1e9,"max_tracer_time":1e7}"#).is_ok());
    assert!(
        validate(r#"{"tracers":100000,"max_samples":0.5}"#)
            .unwrap_err()
            .contains("paths.max_samples")
    );
    // The scenes of the default run are within it.
    for f in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios")).unwrap() {
        let p = f.unwrap().path();
        assert!(
            stripes::scenario::Scene::load(&p).is_ok(),
            "{}",
            p.display()
        );
    }
}

/// The refinement runs its added tracers to `t_end` too: it gets what the budget of tracer
/// time leaves, so a long release of a few tracers (which once refined for hours) stops at
/// that cap and says so, with the field that raises it.
#[test]
fn the_refinement_stays_within_the_budget_of_tracer_time() {
    let scene = stripes::scenario::Scene::from_json(&format!(
        r#"{{"name":"p",{FLOW},"paths":{{"species":["large"],"tracers":20,"t_end":1000,"dt":1,"figures":false,"max_tracer_time":25000}}}}"#
    ))
    .unwrap();
    scene.validate().unwrap();
    let spec = scene.paths.as_ref().unwrap();
    let release = spec.release();
    assert_eq!(release.refine_cap, 5);
    let cost = release.cost();
    assert!(cost.tracer_time <= spec.max_tracer_time, "{cost:?}");
    let dir = tempfile::tempdir().unwrap();
    let out = stripes::run::run_scene(&scene, 1 << 34, None, &stripes::observe::Silent, dir.path())
        .unwrap();
    let notes = out.summary.join("\n");
    assert!(
        notes.contains("cap of 5 added tracers") && notes.contains("paths.max_tracer_time"),
        "{notes}"
    );
    // At the default budget the figure scenes are not cut: the recorded summary of the default
    // run shows each species refined fully, within its cap.
    for name in ["fig13-paths-30-70", "fig16-paths-50-50"] {
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(format!(
                "{}/output/{name}/paths-summary.json",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap(),
        )
        .unwrap();
        let cap = summary["refine_cap"].as_u64().unwrap();
        for sp in summary["species"].as_array().unwrap() {
            let added = sp["surface_rows"].as_u64().unwrap() - sp["tracers"].as_u64().unwrap();
            assert!(
                added < cap && sp["end_line_capped"] == false,
                "{name}: {sp}"
            );
            assert_eq!(sp["gaps_left"], 0, "{name}: {sp}");
        }
    }
}

/// The disk a release needs is counted before the run from the stream's own layout (the
/// surface is counted once refined, see tests/record.rs): a small scene fits a small disk,
/// and a disk smaller than its samples is refused before any work, with the estimate.
#[test]
fn a_small_release_fits_a_small_disk_and_a_too_small_one_is_refused_first() {
    let scene = stripes::scenario::Scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/tiny-paths.json"
    )))
    .unwrap();
    let mut scene = scene;
    scene.paths.as_mut().unwrap().formats = vec![
        stripes::export::Format::Mcap,
        stripes::export::Format::Parquet,
    ];
    assert!(stripes::run::preflight(&scene, 1 << 34, Some(5_000_000)).is_ok());
    // The table is counted first: 504 rows do not fit 20 kB.
    let e = stripes::run::preflight(&scene, 1 << 34, Some(20_000)).unwrap_err();
    let text = format!("{e}");
    assert!(
        text.contains("paths.formats") && text.contains("504 rows") && text.contains("free"),
        "{text}"
    );
    // The recording alone does not fit either, and says so by its own field.
    let mut mcap_only = scene.clone();
    mcap_only.paths.as_mut().unwrap().formats = vec![stripes::export::Format::Mcap];
    let e = stripes::run::preflight(&mcap_only, 1 << 34, Some(20_000)).unwrap_err();
    let text = format!("{e}");
    assert!(
        text.contains("paths.dt") && text.contains("at least") && text.contains("free"),
        "{text}"
    );
    // With both, what fits the recording alone is refused once the table is set aside.
    let table = stripes::export::table::bytes_needed(3, 8, 21).unwrap();
    let recording = mcap_only
        .paths
        .as_ref()
        .unwrap()
        .release()
        .file_needed()
        .unwrap();
    assert!(stripes::run::preflight(&mcap_only, 1 << 34, Some(recording)).is_ok());
    assert!(stripes::run::preflight(&scene, 1 << 34, Some(recording)).is_err());
    assert!(stripes::run::preflight(&scene, 1 << 34, Some(recording + table)).is_ok());
    // Counted, not guessed: the estimate before the run is the samples' and the fixed parts'
    // bytes, the work's counts exact.
    let release = scene.paths.as_ref().unwrap().release();
    let cost = release.cost();
    assert_eq!(cost.samples, 3 * 8 * 21);
    assert_eq!(cost.bytes, release.file_needed().unwrap());
    assert!(cost.bytes < 5_000_000 && cost.bytes > 3 * 8 * 21 * 100);
    // The scene's cost counts every file it streams.
    assert_eq!(scene.cost().bytes, cost.bytes + table);
}

/// Every scene's work is counted before it runs, and the CLI shows the estimate beside the
/// time it took.
#[test]
fn every_scene_line_shows_its_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let f = scene(
        dir.path(),
        &format!(r#"{{"name":"e",{FLOW},"loops":{{"species":["bulk","small"],"starts":7}}}}"#),
    );
    let s = stripes::scenario::Scene::load(&f).unwrap();
    assert_eq!(s.cost().loops, 14);
    let out = dir.path().join("o");
    let o = stripes(
        &["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("(estimated 0.0 s)"), "{}", text(&o));
}

/// A unit of tracer time costs what the flow makes it cost. At Λ = 1e4 (30:70) a pilot measured
/// 28 and 126 times the right-hand sides of the paper's flow for small and large grains, and a
/// release of 100 of each to `t̃ = 20` (4,000 units against a budget of 1e6) refined its surface
/// for 127 s where its count promised about 1 s. The budget counts each species' tracer time at
/// that cost, before any work, and the refinement gets what that leaves. Since the fans' step
/// cap follows the tracer (`integrate::fan_cap`) that flow costs 1.7 and 6.7 times the
/// paper's; at Λ = 1e6, 90:10, small grains cost 17.6 times (large 0.66).
#[test]
fn the_budget_of_tracer_time_holds_at_the_scene_s_own_flow() {
    use stripes::tracer::Species;
    let scene = |paths: &str| {
        let s = stripes::scenario::Scene::from_json(&format!(
            r#"{{"name":"p","flow":{{"lambda":1e6,"width":1.85,"mix":"90:10"}},"paths":{paths}}}"#
        ))
        .unwrap();
        s.validate().unwrap();
        s
    };
    // Within the budget by its count (1.6e5 units against 1e6), over it at this flow.
    let over =
        scene(r#"{"species":["small","large"],"tracers":4000,"figures":false,"formats":[]}"#);
    let e = stripes::run::preflight(&over, 1 << 34, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("paths.max_tracer_time") && e.contains("times a unit at the paper's flow"),
        "{e}"
    );
    let raised = scene(
        r#"{"species":["small","large"],"tracers":4000,"max_tracer_time":1e8,"figures":false,"formats":[]}"#,
    );
    stripes::run::preflight(&raised, 1 << 34, None).unwrap();
    // The paper's flow, the same release: within its budget as before.
    let paper = stripes::scenario::Scene::from_json(&format!(
        r#"{{"name":"p",{FLOW},"paths":{{"species":["small","large"],"tracers":4000,"figures":false,"formats":[]}}}}"#
    ))
    .unwrap();
    stripes::run::preflight(&paper, 1 << 34, None).unwrap();
    // What a release integrates, its refinement included, counted at this flow's cost, stays
    // within the budget.
    let budget = 1e5;
    let small = scene(&format!(
        r#"{{"species":["small","large"],"tracers":20,"t_end":10,"dt":1,"max_tracer_time":{budget},"figures":false,"formats":[]}}"#
    ));
    let spec = small.paths.as_ref().unwrap();
    let release = spec.release();
    let flow = small.flow.resolve().unwrap();
    let pilot = release.pilot(&flow).unwrap();
    let f = pilot.of(Species::Small).unwrap();
    assert!(f > 10.0, "small grains: {f}");
    let dir = tempfile::tempdir().unwrap();
    let out = stripes::run::run_scene(&small, 1 << 34, None, &stripes::observe::Silent, dir.path())
        .unwrap();
    let summary = out
        .artefacts
        .iter()
        .find(|a| a.name == "paths-summary.json")
        .unwrap();
    let summary: serde_json::Value = serde_json::from_slice(&summary.bytes).unwrap();
    let mut weighted = 0.0;
    let mut added = 0;
    for (sp, s) in [Species::Small, Species::Large]
        .into_iter()
        .zip(summary["species"].as_array().unwrap())
    {
        let rows = s["surface_rows"].as_u64().unwrap();
        added += rows - 20;
        weighted += rows as f64 * 10.0 * pilot.of(sp).unwrap();
    }
    assert!(added > 0, "{summary}");
    assert!(weighted <= budget, "{weighted} > {budget}: {summary}");
}

/// A sweep's estimate follows its flow: at Λ = 1e6 (90:10) a checked loop takes about 3 times
/// the right-hand sides it takes at the paper's flow (both species; small grains about 11
/// times), which the fixed cost of a loop does not know. A pilot of 8 of the sweep's own starts
/// a species counts them within a factor of two. (At Λ = 1e4, 30:70, checked loops took 30-70 times the
/// paper's until the fans' step cap followed the tracer, `integrate::fan_cap`; they
/// take about the same now.)
#[test]
fn a_sweep_is_costed_at_its_own_flow() {
    use stripes::loops::{Solver, Starts, Sweep};
    use stripes::tracer::Species;
    let flow = stripes::flow::Flow {
        lambda: 1e6,
        width: 1.85,
        small_fraction: 0.1,
    };
    let sweep = Sweep {
        species: vec![Species::Small, Species::Large],
        starts: Starts::Even(48),
        solver: Solver::Integrate(stripes::integrate::Settings::default()),
        drift: false,
        period_axis_max: 1.0,
    };
    let (_, jobs) = sweep.prepare(&flow).unwrap();
    let estimate = sweep.cost_with(&jobs).cpu_seconds / stripes::cost::LOOP_RHS;
    let fixed = sweep.cost().cpu_seconds / stripes::cost::LOOP_RHS;
    let data = sweep.run(&flow, &stripes::observe::Silent).unwrap();
    let work: u64 = data
        .results
        .iter()
        .map(|r| r.rhs_evals + r.check_rhs_evals)
        .sum();
    let work = work as f64;
    assert!(
        estimate > 0.5 * work && estimate < 2.0 * work,
        "estimated {estimate:e} right-hand sides, took {work:e}"
    );
    assert!(
        fixed < 0.4 * work,
        "the fixed cost said {fixed:e}, it took {work:e}"
    );
}

/// A study is costed with its approach study, which does not grow with its starts (a 10-start
/// study of large grains took 6.8 s of CPU where a cost per configuration and start said 0.2 s),
/// and at its own flow, from a pilot of its own kinds of starts against the same at the paper's
/// flow: there the pilot's factors are exactly one, and at Λ = 1e4 (30:70) its sweep factor, as
/// the cost applies it, follows the right-hand sides the study's own loops take there against
/// the paper's flow (2.36). That was 4.75, with the pilot at 3.34, until the fans' step cap
/// followed the tracer for dop853 alone (`integrate::fan_cap`); since, dop853-regions'
/// loops there cost 1.13 times the paper's and dopri5-regions' more, and a pilot of the default
/// method alone fell outside a factor of two (at Λ = 1e6, 90:10, it said 6.0 where the study
/// took 1,398). The pilot now runs dopri5-regions too, for its configurations. (At Λ = 1e6 it
/// says 564: its dopri5-regions loops run out their pilot steps, and the cost says `rough`.)
#[test]
fn a_study_is_costed_with_its_approach_and_at_its_own_flow() {
    use stripes::cost::study_pilot;
    use stripes::tracer::Species;
    let plan = |species: Species, approach: bool| stripes::study::Plan {
        species: vec![species],
        starts: 10,
        configs: serde_json::from_str::<stripes::scenario::StudySpec>("{}")
            .unwrap()
            .configs(),
        singular_margin: 1e-3,
        approach,
    };
    assert_eq!(
        plan(Species::Small, true).configs.len(),
        stripes::cost::STUDY_CONFIGS,
        "the study's costs were measured with its default configurations"
    );
    let paper = stripes::flow::Flow {
        lambda: 1.5,
        width: 1.85,
        small_fraction: 0.7,
    };
    let high = stripes::flow::Flow {
        lambda: 1e4,
        ..paper
    };
    let tracer = |flow: &stripes::flow::Flow, sp: Species| {
        let w = stripes::wave::Wave::solve(flow.lambda, flow.width, flow.small_fraction).unwrap();
        stripes::tracer::Tracer::new(sp, Some(w), w.cell)
    };
    for sp in Species::ALL {
        let p = study_pilot(&[tracer(&paper, sp)], true);
        let f = p.of(sp).unwrap();
        assert_eq!(
            (
                f.sweep,
                f.approach,
                f.approach_starts,
                f.sweep_dopri5_regions,
                f.approach_dopri5_regions,
                f.capped
            ),
            (1.0, 1.0, 1.0, 1.0, 1.0, false),
            "{sp:?}"
        );
        // At 10 starts the approach study is most of the work.
        let with = plan(sp, true).cost_with(&p).cpu_seconds;
        let without = plan(sp, false).cost_with(&p).cpu_seconds;
        assert!(
            with > 10.0 * without,
            "{sp:?}: {with} s against {without} s"
        );
    }
    // The sweep's right-hand sides at Λ = 1e4 against the paper's flow, as the study runs them
    // (every configuration), and the pilot's factor for them.
    let work = |flow: &stripes::flow::Flow| {
        let data = stripes::study::run(
            &plan(Species::Small, false),
            flow,
            &stripes::observe::Silent,
        )
        .unwrap();
        data.rows
            .iter()
            .map(|r| r.mean_rhs_evals * r.starts as f64)
            .sum::<f64>()
    };
    let measured = work(&high) / work(&paper);
    let pilot = study_pilot(&[tracer(&high, Species::Small)], false);
    // The pilot's factor as the cost applies it: per configuration, by its method's factor.
    let costed = |flow_pilot: &stripes::cost::StudyPilot| {
        plan(Species::Small, false)
            .cost_with(flow_pilot)
            .cpu_seconds
    };
    let f = costed(&pilot) / costed(&stripes::cost::StudyPilot::default());
    assert!(
        measured > 2.0,
        "Λ = 1e4 should cost more than the paper's flow: {measured}"
    );
    assert!(
        f > measured / 2.0 && f < measured * 2.0,
        "the pilot's factor {f} against the study's {measured}: {pilot:?}"
    );
}
