//! The command line: JSON for scripts, clear refusals, and no half-written output.

mod common;
use std::process::{Command, Output};

use common::{stripes, text};

#[test]
fn wave_prints_one_json_object_matching_the_library() {
    let d = tempfile::tempdir().unwrap();
    let o = stripes(
        &[
            "wave", "--lambda", "1.5", "--width", "1.85", "--mix", "30:70",
        ],
        d.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = stripes::wave::Wave::solve(1.5, 1.85, 0.7).unwrap();
    for (k, x) in [
        ("xi_a", w.xi_a),
        ("xi_b", w.xi_b),
        ("xi_c", w.xi_c),
        ("xi_d", w.xi_d),
        ("psi_a", w.psi_a),
        ("psi_c", w.psi_c),
        ("phi_eye", w.phi_eye),
        ("small_fraction", 0.7),
    ] {
        assert_eq!(v[k].as_f64(), Some(x), "{k}");
    }
}

#[test]
fn bad_wave_inputs_name_the_field() {
    let d = tempfile::tempdir().unwrap();
    for (args, field) in [
        (vec!["--lambda", "-1", "--mix", "30:70"], "lambda"),
        (vec!["--lambda", "nan", "--mix", "30:70"], "lambda"),
        (
            vec!["--lambda", "1.5", "--width", "0", "--mix", "30:70"],
            "width",
        ),
        (vec!["--lambda", "1.5", "--mix", "100:0"], "--mix"),
        (vec!["--lambda", "1.5", "--mix", "30-70"], "--mix"),
        (
            vec!["--lambda", "0.01", "--width", "0.1", "--mix", "10:90"],
            "point B",
        ),
    ] {
        let mut all = vec!["wave"];
        all.extend(args.iter());
        let o = stripes(&all, d.path());
        assert!(!o.status.success(), "{all:?} succeeded");
        assert!(text(&o).contains(field), "{all:?}: {}", text(&o));
        assert!(o.stdout.is_empty());
    }
}

#[test]
fn a_bad_scene_is_refused_and_leaves_no_output() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        (
            r#"{"name":"bad","flow":{"lambda":-1,"width":1.85,"mix":"30:70"},"field":{}}"#,
            "flow.lambda",
        ),
        (
            r#"{"name":"bad","flow":{"lambda":1.5,"width":1.85,"mix":"0:70"},"field":{}}"#,
            "flow.mix",
        ),
        (
            r#"{"name":"bad","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},"feild":{}}"#,
            "feild",
        ),
        (
            r#"{"name":"bad","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},"field":{"lambdas":[0]}}"#,
            "field.lambdas[0]",
        ),
        (
            r#"{"name":"../up","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"}}"#,
            "name",
        ),
        (
            r#"{"name":"bad","flow":{"lambda":0.01,"width":0.1,"mix":"10:90"},"field":{}}"#,
            "no steady wave",
        ),
    ];
    for (scene, needle) in cases {
        let f = d.path().join("scene.json");
        std::fs::write(&f, scene).unwrap();
        let out = d.path().join("out");
        let o = stripes(
            &["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()],
            d.path(),
        );
        assert!(!o.status.success(), "{scene} succeeded");
        assert!(text(&o).contains(needle), "{scene}: {}", text(&o));
        assert!(
            !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
            "{scene}: output left"
        );
    }
}

#[test]
fn a_field_scene_writes_its_figure_and_numbers() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("s.json");
    std::fs::write(
        &f,
        r#"{"name":"f","flow":{"lambda":1.5,"width":1.85,"mix":"50:50"},"field":{"lambdas":["inf",1.5]}}"#,
    )
    .unwrap();
    let out = d.path().join("out");
    let o = stripes(
        &["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()],
        d.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let svg = std::fs::read_to_string(out.join("f/field.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Λ = ∞") && svg.contains("Λ = 3/2"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("f/field.json")).unwrap()).unwrap();
    assert_eq!(json["panels"].as_array().unwrap().len(), 2);
    let eye = json["panels"][1]["wave"]["phi_eye"].as_f64().unwrap();
    assert!((eye - 0.5).abs() < 1e-14, "{eye}");
    // The wave's mass is the mix's small fraction; the grid says its layout, and keeps it.
    let mass = json["panels"][1]["wave"]["mass"].as_f64().unwrap();
    assert!((mass - 0.5).abs() < 1e-12, "{mass}");
    let grid = &json["panels"][1]["grid"];
    assert_eq!(grid["layout"], stripes::field::GRID_LAYOUT);
    let w = stripes::wave::Wave::solve(1.5, 1.85, 0.5).unwrap();
    let (y, z) = (grid["y"].as_array().unwrap(), grid["z"].as_array().unwrap());
    let phi = grid["phi"].as_array().unwrap();
    assert_eq!(
        (phi.len(), phi[0].as_array().unwrap().len()),
        (z.len(), y.len())
    );
    assert_ne!(y.len(), z.len(), "a square grid would not tell the layout");
    for (j, i) in [(0, 0), (3, 60), (40, 10), (20, 74)] {
        let at = w.phi(y[i].as_f64().unwrap(), z[j].as_f64().unwrap());
        assert_eq!(phi[j][i].as_f64().unwrap(), at, "({j}, {i})");
    }
    let names: Vec<String> = std::fs::read_dir(out.join("f"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

#[test]
fn period_prints_one_object_per_start_and_refuses_bad_input() {
    let d = tempfile::tempdir().unwrap();
    let base = ["period", "--lambda", "1.5", "--mix", "30:70"];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = base.to_vec();
        a.extend_from_slice(extra);
        stripes(&a, d.path())
    };
    let o = run(&["--species", "small", "--y0", "0.3,1.2"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let arr = v.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    for k in [
        "y0",
        "period",
        "closure_error",
        "rhs_evals",
        "steps",
        "rejected",
        "status",
    ] {
        assert!(arr[0].get(k).is_some(), "{k}");
    }
    assert_eq!(arr[0]["status"], "ok");
    let o = run(&["--species", "small", "--y0", "0.3", "--method", "exact"]);
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e[0]["rhs_evals"], 0);
    let rel = (e[0]["period"].as_f64().unwrap() - arr[0]["period"].as_f64().unwrap()).abs();
    assert!(rel < 1e-8);
    for (extra, needle) in [
        (vec!["--species", "small", "--y0", "1.7"], "y0 = 1.7"),
        (vec!["--species", "large", "--y0", "0.5"], "y0 = 0.5"),
        (vec!["--species", "bulk", "--y0", "2"], "y0 = 2"),
        (
            vec!["--species", "bulk", "--y0", "0.5", "--rtol", "0"],
            "--rtol = 0",
        ),
        (
            vec![
                "--species",
                "bulk",
                "--y0",
                "0.5",
                "--method",
                "rk4",
                "--step",
                "-1",
            ],
            "--step = -1",
        ),
        (
            vec!["--species", "bulk", "--y0", "0.5", "--method", "euler"],
            "euler",
        ),
        (vec!["--species", "pebbles", "--y0", "0.5"], "pebbles"),
    ] {
        let o = run(&extra);
        assert!(!o.status.success(), "{extra:?}");
        assert!(text(&o).contains(needle), "{extra:?}: {}", text(&o));
    }
}

#[test]
fn period_takes_starts_by_count_from_a_file_and_from_stdin() {
    let d = tempfile::tempdir().unwrap();
    let base = [
        "period",
        "--species",
        "small",
        "--lambda",
        "1.5",
        "--mix",
        "30:70",
    ];
    let count = |o: &Output| -> usize {
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v.as_array().unwrap().len()
    };
    let mut a = base.to_vec();
    a.extend(["--starts", "20000"]);
    let o = stripes(&a, d.path());
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(count(&o), 20000);
    let f = d.path().join("starts.txt");
    std::fs::write(&f, "0.3\n# a comment\n\n0.5\n0.7\n").unwrap();
    let mut a = base.to_vec();
    a.extend(["--y0-file", f.to_str().unwrap()]);
    let o = stripes(&a, d.path());
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(count(&o), 3);
    // Standard input, a JSON array, CSV out.
    let mut a = base.to_vec();
    a.extend(["--y0-file", "-", "--format", "csv"]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_stripes"))
        .args(&a)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"[0.3, 0.4, 0.5, 0.6]")
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    let csv = String::from_utf8(o.stdout).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.starts_with("species,y0,period,"));
    // A bad line is named.
    std::fs::write(&f, "0.3\nzero\n").unwrap();
    let mut a = base.to_vec();
    a.extend(["--y0-file", f.to_str().unwrap()]);
    let o = stripes(&a, d.path());
    assert!(
        !o.status.success() && text(&o).contains("line 2"),
        "{}",
        text(&o)
    );
}

#[test]
fn the_whole_mix_range_works_and_flags_name_themselves() {
    let d = tempfile::tempdir().unwrap();
    for mix in ["1:999", "999:1"] {
        let o = stripes(&["wave", "--lambda", "1.5", "--mix", mix], d.path());
        assert!(o.status.success(), "{mix}: {}", text(&o));
    }
    for (args, needle) in [
        (
            vec!["wave", "--lambda", "1e16", "--mix", "30:70"],
            "--lambda = 1e16: is too large",
        ),
        (vec!["wave", "--lambda", "1.5", "--mix", "-1:2"], "--mix"),
    ] {
        let o = stripes(&args, d.path());
        assert!(
            !o.status.success() && text(&o).contains(needle),
            "{args:?}: {}",
            text(&o)
        );
    }
    let o = stripes(
        &["wave", "--lambda", "1.5", "--mix", "1e308:1e308"],
        d.path(),
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["small_fraction"], 0.5);
}

/// The synopsis `stripes [run] [SCENE.json ...] [--out DIR]`: `run` may be left out, with
/// scene files or without (then every scene in scenarios/).
#[test]
fn run_may_be_left_out_as_the_synopsis_says() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("scenarios")).unwrap();
    let scene =
        r#"{"name":"f1","flow":{"lambda":1.5,"width":1.85,"mix":"50:50"},"field":{"grid":[5,4]}}"#;
    std::fs::write(d.path().join("scenarios/f1.json"), scene).unwrap();
    for (args, out) in [
        (vec!["run", "scenarios/f1.json", "--out", "o1"], "o1"),
        (vec!["scenarios/f1.json", "--out", "o2"], "o2"),
        (vec!["--out", "o3"], "o3"),
        (vec!["--out", "o4", "scenarios/f1.json"], "o4"),
    ] {
        let o = stripes(&args, d.path());
        assert!(o.status.success(), "{args:?}: {}", text(&o));
        let json = std::fs::read(d.path().join(out).join("f1/field.json")).unwrap();
        assert_eq!(
            json,
            std::fs::read(d.path().join("o1/f1/field.json")).unwrap(),
            "{args:?}"
        );
    }
    // Bare `stripes` writes output/.
    let o = stripes(&[], d.path());
    assert!(o.status.success(), "{}", text(&o));
    assert!(d.path().join("output/f1/field.json").exists());
    // A subcommand's name is still the subcommand.
    let o = stripes(&["wave", "--lambda", "1.5", "--mix", "30:70"], d.path());
    assert!(o.status.success(), "{}", text(&o));
}

/// Outside the checkout, a bare run says where it looked and what to do instead.
#[test]
fn a_run_without_scenarios_names_the_folder_and_gives_a_hint() {
    let d = tempfile::tempdir().unwrap();
    let o = stripes(&["--out", "o"], d.path());
    assert!(!o.status.success());
    let t = text(&o);
    let dir = std::fs::canonicalize(d.path()).unwrap();
    assert!(
        t.contains(&format!("{}/scenarios", dir.display()))
            || t.contains(&format!("{}/scenarios", d.path().display())),
        "{t}"
    );
    assert!(
        t.contains("run from the stripes checkout") && t.contains("SCENE.json"),
        "{t}"
    );
}

/// Every option of every command says what it is, and the numbers in its help are the ones the
/// checks enforce and the defaults used, written as a person writes them.
#[test]
fn help_describes_every_option_with_its_range_and_default() {
    use stripes::integrate::{Settings, settings};
    let d = tempfile::tempdir().unwrap();
    let help = |cmd: &str| {
        let o = stripes(&[cmd, "--help"], d.path());
        assert!(o.status.success());
        String::from_utf8(o.stdout).unwrap()
    };
    for cmd in ["run", "wave", "period", "mixing"] {
        let h = help(cmd);
        // Every option line has words after its name.
        for line in h.lines().filter(|l| l.trim_start().starts_with("--")) {
            let words = line.trim().split_once("  ").map_or("", |x| x.1).trim();
            assert!(words.len() > 10, "{cmd}: {line:?} is not described");
        }
        assert!(!h.contains("0.0000"), "{cmd}: a number in full: {h}");
        assert!(h.contains("RAYON_NUM_THREADS") || cmd == "wave", "{cmd}");
    }
    let p = help("period");
    let s = Settings::default();
    for needle in [
        format!("{} [default: {:e}]", settings::RTOL_ALLOWED, s.rtol),
        format!("{} [default: {:e}]", settings::ATOL_ALLOWED, s.atol),
        format!("{} [default: {:e}]", settings::STEP_ALLOWED, s.step),
        format!("{} [default: {}]", settings::T_MAX_ALLOWED, s.t_max),
        format!(
            "in [{:e}, {:e}]",
            stripes::scenario::LAMBDA_RANGE.0,
            stripes::scenario::LAMBDA_RANGE.1
        ),
        format!(
            "in [{:e}, {:e}]",
            stripes::scenario::WIDTH_RANGE.0,
            stripes::scenario::WIDTH_RANGE.1
        ),
        format!("within {:e}", stripes::scenario::MAX_MIX_RATIO),
        "--format csv".into(),
        "rotation units".into(),
    ] {
        assert!(p.contains(&needle), "period --help lacks {needle:?}:\n{p}");
    }
    // The period command's own line does not promise JSON alone.
    assert!(!p.contains("and print a JSON array"), "{p}");
    let m = help("mixing");
    let (lo, hi) = stripes::mixing::TOLERANCE_RANGE;
    assert!(m.contains(&format!("in [{lo:e}, {hi:e}]")), "{m}");
    // And the ranges are the checks': the bounds pass, just past them fails.
    let period = |extra: &[&str]| {
        let mut a = vec![
            "period",
            "--species",
            "bulk",
            "--y0",
            "0.3",
            "--mix",
            "30:70",
        ];
        a.extend_from_slice(extra);
        stripes(&a, d.path()).status.success()
    };
    assert!(period(&["--lambda", "1e9"]) && !period(&["--lambda", "1.0001e9"]));
    assert!(period(&[
        "--lambda", "1.5", "--step", "1", "--method", "rk4"
    ]));
    assert!(!period(&[
        "--lambda", "1.5", "--step", "1.0001", "--method", "rk4"
    ]));
}

#[test]
fn a_starts_file_takes_trailing_comments() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("starts.txt");
    std::fs::write(
        &f,
        "# starts\n0.3 # near the wall\n0.5\t# tab, then a note\n  0.7#\n",
    )
    .unwrap();
    let o = stripes(
        &[
            "period",
            "--species",
            "bulk",
            "--lambda",
            "1.5",
            "--mix",
            "30:70",
            "--y0-file",
            f.to_str().unwrap(),
        ],
        d.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let y0: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["y0"].as_f64().unwrap())
        .collect();
    assert_eq!(y0, [0.3, 0.5, 0.7]);
    // A note is not a number: `0.3 0.4 # two` is still refused.
    std::fs::write(&f, "0.3 0.4 # two\n").unwrap();
    let o = stripes(
        &[
            "period",
            "--species",
            "bulk",
            "--lambda",
            "1.5",
            "--mix",
            "30:70",
            "--y0-file",
            f.to_str().unwrap(),
        ],
        d.path(),
    );
    assert!(
        !o.status.success() && text(&o).contains("line 1"),
        "{}",
        text(&o)
    );
}

/// Odd counts put a bulk start on the vortex centre, where a grain is at rest: the starts
/// avoid it, so every start of every count has a loop.
#[test]
fn even_starts_avoid_the_stagnation_point() {
    let d = tempfile::tempdir().unwrap();
    for (species, mix) in [("bulk", "30:70"), ("small", "30:70"), ("large", "50:50")] {
        for n in ["1", "3", "5", "7"] {
            let o = stripes(
                &[
                    "period",
                    "--species",
                    species,
                    "--lambda",
                    "1.5",
                    "--mix",
                    mix,
                    "--starts",
                    n,
                ],
                d.path(),
            );
            assert!(o.status.success(), "{}", text(&o));
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            for r in v.as_array().unwrap() {
                assert_eq!(r["status"], "ok", "{species} {n}: {r}");
            }
        }
    }
}

/// The thread count changes nothing in what is printed.
#[test]
fn results_are_identical_across_thread_counts() {
    let d = tempfile::tempdir().unwrap();
    let run = |threads: &str, args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_stripes"))
            .args(args)
            .env("RAYON_NUM_THREADS", threads)
            .current_dir(d.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        o.stdout
    };
    for args in [
        &[
            "period",
            "--species",
            "large",
            "--lambda",
            "1.5",
            "--mix",
            "30:70",
            "--starts",
            "300",
        ][..],
        &[
            "mixing", "--lambda", "1.5", "--mix", "30:70", "--format", "csv",
        ][..],
    ] {
        let one = run("1", args);
        assert_eq!(one, run("2", args), "{args:?}");
        assert_eq!(one, run("3", args), "{args:?}");
    }
}

/// Every result that is not `ok` says why, in JSON and in CSV; an `ok` one carries no reason.
#[test]
fn every_status_but_ok_carries_its_reason() {
    let d = tempfile::tempdir().unwrap();
    let w = stripes::wave::Wave::solve(1.5, 1.85, 0.7).unwrap();
    let (a, c) = (w.xi_a.to_string(), w.xi_c.to_string());
    let near_c = (w.xi_c - 1e-3).to_string();
    let base = ["period", "--lambda", "1.5", "--mix", "30:70"];
    // Starts from the approach study that fail in several ways: a coarse rk4 next to A and C
    // and a wall, dopri5 by the vortex centre, the exact loops on a fan centre and past t_max.
    let runs: Vec<Vec<&str>> = vec![
        vec![
            "--species",
            "small",
            "--method",
            "rk4",
            "--step",
            "0.2",
            "--y0",
        ],
        vec![
            "--species",
            "small",
            "--method",
            "rk4",
            "--step",
            "0.002",
            "--y0",
        ],
        vec![
            "--species",
            "bulk",
            "--method",
            "dopri5",
            "--rtol",
            "1e-6",
            "--atol",
            "1e-8",
            "--y0",
        ],
        vec!["--species", "small", "--method", "exact", "--y0"],
        vec![
            "--species",
            "large",
            "--method",
            "exact",
            "--t-max",
            "1",
            "--y0",
        ],
        vec!["--species", "large", "--t-max", "1", "--y0"],
    ];
    let starts = [
        format!("0.1,0.9984967602555002,1.5020509911798234,{near_c},0.3"),
        "0.001,0.00001,0.3".to_string(),
        "0.92499999999,0.92500000001,0.3".to_string(),
        format!("{a},0.3"),
        format!("{c},1.2"),
        "1.2".to_string(),
    ];
    let mut seen = std::collections::BTreeSet::new();
    for (run, y0) in runs.iter().zip(&starts) {
        for format in ["json", "csv"] {
            let mut args = base.to_vec();
            args.extend(run.iter());
            args.extend([y0.as_str(), "--format", format]);
            let o = stripes(&args, d.path());
            assert!(o.status.success(), "{args:?}: {}", text(&o));
            let out = String::from_utf8(o.stdout).unwrap();
            let rows: Vec<(String, Option<String>)> = if format == "json" {
                let v: serde_json::Value = serde_json::from_str(&out).unwrap();
                v.as_array()
                    .unwrap()
                    .iter()
                    .map(|r| {
                        (
                            r["status"].as_str().unwrap().to_string(),
                            r["reason"].as_str().map(String::from),
                        )
                    })
                    .collect()
            } else {
                // The `csv` crate refuses a row of another length than the header.
                let mut reader = csv::Reader::from_reader(out.as_bytes());
                let header = reader.headers().unwrap().clone();
                let at = header.iter().position(|h| h == "reason").unwrap();
                assert_eq!(&header[at - 1], "status");
                reader
                    .records()
                    .map(|r| {
                        let cells = r.unwrap_or_else(|e| panic!("{e}: {out}"));
                        let reason = cells[at].to_string();
                        (
                            cells[at - 1].to_string(),
                            (!reason.is_empty()).then_some(reason),
                        )
                    })
                    .collect()
            };
            for (status, reason) in rows {
                assert_eq!(
                    status == "ok",
                    reason.is_none(),
                    "{args:?}: {status} {reason:?}"
                );
                if let Some(r) = &reason {
                    assert!(r.len() > 15, "{r}");
                }
                seen.insert((status, reason));
            }
        }
    }
    let statuses: std::collections::BTreeSet<&str> = seen.iter().map(|s| s.0.as_str()).collect();
    assert!(statuses.len() >= 5, "{statuses:?}");
    let reason_of = |needle: &str| {
        seen.iter()
            .any(|(_, r)| r.as_ref().is_some_and(|r| r.contains(needle)))
    };
    assert!(reason_of("fan centre (A)"), "{seen:?}");
    assert!(reason_of("longer than t_max = 1"), "{seen:?}");
    assert!(reason_of("no loop closed by t_max = 1"), "{seen:?}");
}

/// A fenced block of the README that follows the example marker `name`.
fn readme_example(name: &str) -> String {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let at = readme
        .find(&format!("<!-- example: {name} "))
        .unwrap_or_else(|| panic!("no example {name}"));
    let rest = &readme[at..];
    let open = rest.find("```").unwrap();
    let body = &rest[open..];
    let start = body.find('\n').unwrap() + 1;
    let end = body[start..].find("```").unwrap();
    body[start..start + end].to_string()
}

/// The README's figure-15 example runs as it says, and its explicit starts are as it says.
#[test]
fn the_readme_figure_15_example_runs() {
    let d = tempfile::tempdir().unwrap();
    let scene = readme_example("fig15-mix");
    std::fs::write(d.path().join("fig15-70-30.json"), &scene).unwrap();
    let o = stripes(&["fig15-70-30.json", "--out", "mine"], d.path());
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(d.path().join("mine/fig15-70-30/loops.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 400);
    let status = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "status")
        .unwrap();
    assert!(
        csv.lines()
            .skip(1)
            .all(|l| l.split(',').nth(status) == Some("ok"))
    );
    // The domains it quotes are the wave's.
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .unwrap()
        .replace('\n', " ");
    let w = stripes::wave::Wave::solve(1.5, 1.85, 0.3).unwrap();
    let quoted = format!("`xi_a` = {:.4} and `xi_c` = {:.4}", w.xi_a, w.xi_c);
    assert!(readme.contains(&quoted), "README lacks {quoted:?}");
    assert!(readme.contains(&format!("i.e. {} < y0 < 1.85", w.xi_a)));
    for (y0, ok) in [("[0.4, 0.6, 0.8]", true), ("[0.2, 0.6]", false)] {
        let s = scene.replace("\"starts\": 400", &format!("\"y0\": {y0}"));
        std::fs::write(d.path().join("y0.json"), s).unwrap();
        let o = stripes(&["y0.json", "--out", "mine2"], d.path());
        assert_eq!(o.status.success(), ok, "{y0}: {}", text(&o));
        if !ok {
            assert!(
                text(&o).contains("loops.y0[0] = 0.2: large tracers start"),
                "{}",
                text(&o)
            );
        }
    }
}

/// The README's Python example reads one trajectory from a recording, when the Python
/// packages are there (as in tests/record.rs, their absence skips the check).
#[test]
fn the_readme_python_example_runs() {
    let have = Command::new("python3")
        .args(["-c", "import mcap, mcap_protobuf"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        eprintln!("skipped: python3 with mcap and mcap-protobuf-support is not installed");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    // The scene the example reads, smaller: 20 tracers, so that tracer 17 exists.
    let scene = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/fig13-paths-30-70.json"
    ))
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&scene).unwrap();
    let mut v = v;
    v["paths"]["tracers"] = 20.into();
    v["paths"]["figures"] = false.into();
    std::fs::write(d.path().join("s.json"), v.to_string()).unwrap();
    let o = stripes(&["s.json", "--out", "output"], d.path());
    assert!(o.status.success(), "{}", text(&o));
    std::fs::write(d.path().join("one.py"), readme_example("python-mcap")).unwrap();
    let o = Command::new("python3")
        .arg("one.py")
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.starts_with("small tracer 17: 1001 samples, at t = 20:"),
        "{out}"
    );
    let w = 1.85 + 0.6;
    assert!(
        out.contains(&format!(
            "{{'bulk': 0.0, 'small': {w}, 'large': {}}}",
            2.0 * w
        )),
        "{out}"
    );
}

/// The README's data-frame example reads the same trajectory from the table, when pyarrow is
/// there, and finds what the recording holds.
#[test]
fn the_readme_parquet_example_runs() {
    let have = Command::new("python3")
        .args(["-c", "import pyarrow"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        eprintln!("skipped: python3 with pyarrow is not installed");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let scene = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/fig13-paths-30-70.json"
    ))
    .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&scene).unwrap();
    v["paths"]["tracers"] = 20.into();
    v["paths"]["figures"] = false.into();
    std::fs::write(d.path().join("s.json"), v.to_string()).unwrap();
    let o = stripes(&["s.json", "--out", "output"], d.path());
    assert!(o.status.success(), "{}", text(&o));
    std::fs::write(d.path().join("one.py"), readme_example("python-parquet")).unwrap();
    let o = Command::new("python3")
        .arg("one.py")
        .current_dir(d.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    // The last sample of small tracer 17, from the library's own release of the same scene.
    let scene = stripes::scenario::Scene::from_json(&v.to_string()).unwrap();
    let release = scene.paths.as_ref().unwrap().release();
    let starts = stripes::tracer::Tracer::new(
        stripes::tracer::Species::Small,
        Some(stripes::wave::Wave::solve(1.5, 1.85, 0.7).unwrap()),
        stripes::flow::Flow {
            lambda: 1.5,
            width: 1.85,
            small_fraction: 0.7,
        }
        .cell(),
    )
    .even_starts(release.tracers);
    assert!(
        out.starts_with(&format!(
            "small tracer 17 from y = {:.4}: 1001 samples, at t = 20:",
            starts[17]
        )),
        "{out}"
    );
}
