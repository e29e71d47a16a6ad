//! The README's numbers, checked: every passage between `<!-- checked: NAME -->` and
//! `<!-- end NAME -->` is written again here from the committed outputs in `output/` (which
//! `cargo run --release` regenerates) and must match the README to the last digit. A failure
//! prints the passage as it should read.

use std::collections::BTreeMap;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A CSV file as rows of named cells, read by the `csv` crate (RFC 4180, every row as long as
/// the header).
fn csv(path: &str) -> Vec<BTreeMap<String, String>> {
    let mut reader = csv::Reader::from_path(format!("{ROOT}/{path}")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap_or_else(|e| panic!("{path}: {e}"));
            header
                .iter()
                .cloned()
                .zip(r.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(row: &BTreeMap<String, String>, k: &str) -> f64 {
    row[k]
        .parse()
        .unwrap_or_else(|_| panic!("{k} = {:?}", row[k]))
}

/// `x` to two significant digits in exponent form, as the run prints: `7.1e-13`.
fn e2(x: f64) -> String {
    format!("{x:.1e}")
}

/// A whole number with thousands separated: `2,162`.
fn count(x: f64) -> String {
    let s = format!("{:.0}", x);
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The passage of the README between the markers of `name`.
fn passage(readme: &str, name: &str) -> String {
    let open = format!("<!-- checked: {name} -->\n");
    let close = format!("<!-- end {name} -->");
    let a = readme
        .find(&open)
        .unwrap_or_else(|| panic!("README has no {open:?}"))
        + open.len();
    let b = a + readme[a..].find(&close).expect("closing marker");
    readme[a..b].to_string()
}

fn check(readme: &str, name: &str, expected: &str) {
    let got = passage(readme, name);
    assert_eq!(
        got.trim_end(),
        expected.trim_end(),
        "README passage {name} drifted; it should read:\n{expected}"
    );
}

const MIXES: [&str; 2] = ["30-70", "50-50"];
const SPECIES: [&str; 3] = ["bulk", "small", "large"];

/// The study's row of `(species, method, tolerance)`.
fn study_row<'a>(
    rows: &'a [BTreeMap<String, String>],
    species: &str,
    method: &str,
    tolerance: &str,
) -> &'a BTreeMap<String, String> {
    rows.iter()
        .find(|r| r["species"] == species && r["method"] == method && r["tolerance"] == tolerance)
        .unwrap_or_else(|| panic!("{species} {method} {tolerance}"))
}

#[test]
fn figure_15_evaluations_and_closure() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let stats = |mix: &str| {
        let rows = csv(&format!("output/fig15{mix}/loops.csv"));
        SPECIES.map(|sp| {
            let rs: Vec<_> = rows.iter().filter(|r| r["species"] == sp).collect();
            assert!(rs.iter().all(|r| r["status"] == "ok"), "{mix} {sp}");
            let evals = rs.iter().map(|r| num(r, "rhs_evals")).sum::<f64>() / rs.len() as f64;
            let closure = rs
                .iter()
                .map(|r| num(r, "closure_error"))
                .fold(0.0, f64::max);
            (rs.len(), evals, closure)
        })
    };
    let a = stats("a-30-70");
    let b = stats("b-50-50");
    let mut t = String::from("| | bulk | small | large |\n|---|---|---|---|\n");
    t += &format!(
        "| RHS evaluations per loop, mean over the {}-start sweep | {:.0} | {:.0} | {:.0} |\n",
        a[0].0, a[0].1, a[1].1, a[2].1
    );
    t += &format!(
        "| ratio to bulk (mean) | 1 | {:.2} | {:.2} |\n",
        a[1].1 / a[0].1,
        a[2].1 / a[0].1
    );
    t += &format!(
        "| largest closure error `|y_return - y0|` over the sweep | {} | {} | {} |\n",
        e2(a[0].2),
        e2(a[1].2),
        e2(a[2].2)
    );
    check(&readme, "fig15-table", &t);
    check(
        &readme,
        "fig15-50-50",
        &format!(
            "For 50:50 the means are {:.0}, {:.0} and {:.0}.",
            b[0].1, b[1].1, b[2].1
        ),
    );
}

#[test]
fn study_bars_and_findings() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let study = MIXES.map(|m| csv(&format!("output/accuracy-{m}/study.csv")));
    let at12 = |k: usize, sp: &str, m: &str| study_row(&study[k], sp, m, "1e-12");
    let both = |f: &dyn Fn(usize) -> String| format!("{} | {}", f(0), f(1));
    // The bars, as `stripes run` prints them.
    let err = |sp: &'static str, key: &'static str| {
        both(&move |k| e2(num(at12(k, sp, "dop853-regions"), key)))
    };
    let ratio = |sp: &'static str| {
        both(&move |k| {
            format!(
                "{:.2}",
                num(at12(k, sp, "dop853-regions"), "mean_rhs_evals")
                    / num(at12(k, "bulk", "dop853-regions"), "mean_rhs_evals")
            )
        })
    };
    let plain = |sp: &'static str| {
        both(&move |k| {
            let (p, r) = (at12(k, sp, "dop853"), at12(k, sp, "dop853-regions"));
            format!(
                "{} and {} against {} and {}",
                count(num(p, "mean_rhs_evals")),
                e2(num(p, "max_rel_error_regular")),
                count(num(r, "mean_rhs_evals")),
                e2(num(r, "max_rel_error_regular"))
            )
        })
    };
    let bars = format!(
        "- `dop853-regions` maximum relative error away from singular points (1e-3 margin): bulk {}, small {}, large {} (bar 1e-10).\n\
         - RHS evaluations per loop over bulk's: small {}, large {} (bar 1.5).\n\
         - Plain `dop853` against `dop853-regions` (evaluations per loop and largest error): small {}; large {}.\n",
        err("bulk", "max_rel_error_regular"),
        err("small", "max_rel_error_regular"),
        err("large", "max_rel_error_regular"),
        ratio("small"),
        ratio("large"),
        plain("small"),
        plain("large"),
    );
    check(&readme, "bars", &bars);
    let all = |k: usize| {
        SPECIES
            .map(|sp| e2(num(at12(k, sp, "dop853-regions"), "max_rel_error")))
            .join(", ")
    };
    check(
        &readme,
        "all-starts",
        &format!(
            "Over all starts (the margin dropped), `dop853-regions` at rtol 1e-12 errs at most {} (30:70)\n\
             and {} (50:50) for bulk, small, large.",
            all(0),
            all(1)
        ),
    );
    // Plain dop853 against the region method at rtol 1e-12, small and large, both mixes.
    let mut evals = Vec::new();
    let mut errors = Vec::new();
    for k in 0..2 {
        for sp in ["small", "large"] {
            let (p, r) = (at12(k, sp, "dop853"), at12(k, sp, "dop853-regions"));
            evals.push(num(p, "mean_rhs_evals") / num(r, "mean_rhs_evals"));
            errors.push(num(p, "max_rel_error_regular") / num(r, "max_rel_error_regular"));
        }
    }
    let span = |v: &[f64], digits: usize| {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(0.0, f64::max);
        format!("{lo:.digits$}-{hi:.digits$}")
    };
    let dopri5_large: Vec<_> = study[0]
        .iter()
        .filter(|r| r["species"] == "large" && r["method"] == "dopri5")
        .collect();
    let missed: f64 = dopri5_large.iter().map(|r| num(r, "failures")).sum();
    let runs: f64 = dopri5_large.iter().map(|r| num(r, "starts")).sum();
    check(
        &readme,
        "blind-steps",
        &format!(
            "- Stepping blindly over the shocks costs plain `dop853` {} times the evaluations of\n  \
             `dop853-regions` at rtol 1e-12 and {} times its largest error (small and large grains,\n  \
             both mixes), and plain `dopri5` fails (not `ok`, or off by over 100 × rtol) at {} of the\n  \
             {} large-tracer runs for 30:70 (`stability.svg`).",
            span(&evals, 1),
            span(&errors, 0),
            count(missed),
            count(runs)
        ),
    );
    let median = |k: usize, sp: &str, h: &str| {
        e2(num(study_row(&study[k], sp, "rk4", h), "median_rel_error"))
    };
    check(
        &readme,
        "rk4",
        &format!(
            "- Fixed-step `rk4` keeps fourth order on bulk loops (median error {} at h = 0.01, {} at\n  \
             0.001) but drops to first order on small and large loops, which cross jumps ({} at 0.01,\n  \
             {} at 0.001 for 30:70 small grains).",
            median(0, "bulk", "1e-2"),
            median(0, "bulk", "1e-3"),
            median(0, "small", "1e-2"),
            median(0, "small", "1e-3")
        ),
    );
    // Where `dop853-regions` is the cheapest way to a median error: from each species' largest
    // median error at which another method costs less (above the rounding floor, where every
    // method's median stalls near 4e-14), down.
    let floor = 1e-12;
    // The configurations cheaper than every `dop853-regions` run that reaches a median error,
    // for each median error reached above the floor: (median error, method, tolerance).
    let losses = |k: usize, sp: &str| -> Vec<(f64, String, f64)> {
        let rs: Vec<_> = study[k]
            .iter()
            .filter(|r| r["species"] == sp && !r["median_rel_error"].is_empty())
            .collect();
        let cheapest = |e: f64, only: Option<&str>| {
            rs.iter()
                .filter(|r| {
                    num(r, "median_rel_error") <= e && only.is_none_or(|m| r["method"] == m)
                })
                .min_by(|a, b| num(a, "mean_rhs_evals").total_cmp(&num(b, "mean_rhs_evals")))
                .copied()
        };
        rs.iter()
            .map(|r| num(r, "median_rel_error"))
            .filter(|&e| e > floor)
            .filter_map(|e| {
                let best = cheapest(e, None)?;
                let own = cheapest(e, Some("dop853-regions"))
                    .map_or(f64::INFINITY, |r| num(r, "mean_rhs_evals"));
                (own > num(best, "mean_rhs_evals"))
                    .then(|| (e, best["method"].clone(), num(best, "tolerance")))
            })
            .collect()
    };
    let crossover = |k: usize, sp: &str| {
        losses(k, sp)
            .iter()
            .map(|l| l.0)
            .fold(f64::INFINITY, f64::min)
    };
    // Who wins above the crossover, down to 1e-4.
    let mut winners = std::collections::BTreeSet::new();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for k in 0..2 {
        for sp in ["small", "large"] {
            for (e, m, tol) in losses(k, sp) {
                if e <= 1e-4 {
                    winners.insert(m);
                    lo = lo.min(tol);
                    hi = hi.max(tol);
                }
            }
        }
    }
    let winners: Vec<String> = winners.iter().map(|m| format!("`{m}`")).collect();
    let per = |f: &dyn Fn(usize, &str) -> f64| {
        ["small", "large"]
            .map(|sp| format!("{sp} {}", both(&|k| e2(f(k, sp)))))
            .join(", ")
    };
    check(
        &readme,
        "work-precision",
        &format!(
            "- Work against precision (`work-precision-evals.svg`, `work-precision-time.svg`, median \
             errors of `study.csv`): for small and large grains `dop853-regions` is the cheapest way to \
             every median error below {} (30:70 | 50:50) down to 1e-12 (below which every method's \
             median stalls near 4e-14); between that and 1e-4, {} at rtol {:.0e} ... {:.0e} reaches \
             some median errors with fewer evaluations. On bulk tracers the plain and region methods are the same run (bulk paths \
             meet no boundary).",
            per(&crossover),
            winners.join(", "),
            lo,
            hi,
        ),
    );
}

#[test]
fn approach_shares_and_silent_errors() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let approach = MIXES.map(|m| csv(&format!("output/accuracy-{m}/approach.csv")));
    let share = |k: usize, m: &str, silent: bool| {
        let rs: Vec<_> = approach[k].iter().filter(|r| r["method"] == m).collect();
        let n = rs
            .iter()
            .filter(|r| {
                if silent {
                    r["silently_wrong"] == "true"
                } else {
                    r["status"] != "ok"
                }
            })
            .count();
        format!("{:.1} %", 100.0 * n as f64 / rs.len() as f64)
    };
    let mut t = String::from("| method | silently wrong | flagged |\n|---|---|---|\n");
    for m in [
        "rk4",
        "dopri5",
        "dop853",
        "dopri5-regions",
        "dop853-regions",
    ] {
        t += &format!(
            "| `{m}` | {} \\| {} | {} \\| {} |\n",
            share(0, m, true),
            share(1, m, true),
            share(0, m, false),
            share(1, m, false)
        );
    }
    check(&readme, "approach-table", &t);
    // Where dop853-regions is silently wrong: by mix, tolerance and distance, the points.
    // (mix, tolerance, distance) -> (points, largest error, smallest allowance)
    type Group = (Vec<String>, f64, f64);
    let mut groups: BTreeMap<(usize, String, String), Group> = BTreeMap::new();
    for (k, rows) in approach.iter().enumerate() {
        for r in rows
            .iter()
            .filter(|r| r["method"] == "dop853-regions" && r["silently_wrong"] == "true")
        {
            let g = groups
                .entry((k, r["tolerance"].clone(), r["distance"].clone()))
                .or_insert((Vec::new(), 0.0, f64::INFINITY));
            let point = r["point"].replace('-', " - ");
            if !g.0.contains(&point) {
                g.0.push(point);
            }
            g.1 = g.1.max(num(r, "rel_error"));
            g.2 = g.2.min(num(r, "allowed"));
        }
    }
    let said: Vec<String> = groups
        .iter()
        .map(|((k, tol, d), (points, err, allowed))| {
            let points: Vec<String> = points.iter().map(|p| format!("`{p}`")).collect();
            format!(
                "rtol {tol} at {d} from {} in the {} cell (errors up to {} against {} allowed)",
                points.join(", "),
                ["30:70", "50:50"][*k],
                e2(*err),
                e2(*allowed)
            )
        })
        .collect();
    let passage = if said.is_empty() {
        "Nor is it at any other tolerance of the study (rtol 1e-3 ... 1e-13, both mixes).".into()
    } else {
        format!(
            "Its remaining silently wrong results are at looser tolerance: {}.",
            said.join("; ")
        )
    };
    check(&readme, "silent", &passage);
}

/// The blind-stepping example, computed afresh.
#[test]
fn one_small_loop_three_ways() {
    use stripes::integrate::{Method, Settings};
    use stripes::tracer::{Species, Tracer};
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let w = stripes::wave::Wave::solve(1.5, 1.85, 0.7).unwrap();
    let tracer = Tracer::new(Species::Small, Some(w), w.cell);
    let run = |method| {
        let r = stripes::loops::measure(
            &tracer,
            0.3,
            &Settings {
                method,
                ..Default::default()
            },
        );
        assert_eq!(r.status, stripes::integrate::Status::Ok);
        (
            count(r.rhs_evals as f64),
            format!("{:.0e}", r.closure_error.unwrap()),
        )
    };
    let (p8, p5, r8) = (
        run(Method::Dop853),
        run(Method::Dopri5),
        run(Method::Dop853Regions),
    );
    check(
        &readme,
        "small-loop",
        &format!(
            "the small loop from y0 = 0.3 takes {} evaluations with plain `dop853` (closure error {}) \
             and {} with plain `dopri5` ({}), against {} with `dop853-regions` ({}).",
            p8.0, p8.1, p5.0, p5.1, r8.0, r8.1
        ),
    );
}

/// The grazing starts of the findings, computed afresh against the exact reference.
#[test]
fn grazing_starts() {
    use stripes::integrate::{Method, Settings};
    use stripes::tracer::{Species, Tracer};
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let error = |sp, (lambda, width, f): (f64, f64, f64), y0: f64, settings: Settings| {
        let w = stripes::wave::Wave::solve(lambda, width, f).unwrap();
        let tracer = Tracer::new(sp, Some(w), w.cell);
        let r = stripes::loops::measure(&tracer, y0, &settings);
        assert_eq!(r.status, stripes::integrate::Status::Ok, "{y0}");
        let exact = stripes::loops::exact(&tracer, y0, stripes::loops::Measure::Period);
        (r.period.unwrap() - exact.period.unwrap()).abs() / exact.period.unwrap()
    };
    let d = Settings {
        method: Method::Dop853Regions,
        ..Default::default()
    };
    let paper = (1.5, 1.85, 0.7);
    let loose = error(Species::Small, paper, 0.845, Settings { rtol: 1e-3, ..d });
    let looser = error(
        Species::Small,
        paper,
        0.845,
        Settings {
            rtol: 1e-4,
            atol: 1e-6,
            ..d
        },
    );
    let worst = [
        error(Species::Small, (1.5, 3.0, 0.7), 0.85249, d),
        error(Species::Large, (1.5, 3.0, 0.7), 1.8062, d),
        error(Species::Large, (2.0, 1.85, 0.1), 0.2854, d),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    check(
        &readme,
        "grazing",
        &format!(
            "- The region methods do not step over the thin sliver of wave next to A: the 30:70 small \
             start just outside the core (y0 = 0.845) errs {} at rtol 1e-3 and {} at rtol 1e-4 (atol \
             1e-6); other grazing starts (small 0.85249 and large 1.8062 in a 30:70 cell of W = 3, \
             large 0.2854 in a 90:10 cell at Λ = 2) come out within {} of the exact reference at the \
             default tolerance.",
            e2(loose),
            e2(looser),
            e2(worst)
        ),
    );
}

/// The released line at `t = 20` on the two figure scenes.
#[test]
fn the_line_table_is_the_figure_scenes() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let mut t = String::from(
        "| mix | species | `L` outside the cores | inside | layers | `σ_x/t` | ballistic limit `σ_U` | turns, magenta to green |\n|---|---|---|---|---|---|---|---|\n",
    );
    for (scene, mix) in [
        ("fig13-paths-30-70", "30:70"),
        ("fig16-paths-50-50", "50:50"),
    ] {
        let text = std::fs::read_to_string(format!("{ROOT}/output/{scene}/line.json")).unwrap();
        let d: serde_json::Value = serde_json::from_str(&text).unwrap();
        for s in d["species"].as_array().unwrap() {
            let species = s["species"].as_str().unwrap();
            if mix == "50:50" && species == "bulk" {
                continue; // the bulk has no wave: the same as at 30:70
            }
            let last = s["times"].as_array().unwrap().last().unwrap();
            let f = |k: &str| last[k].as_f64().unwrap();
            let turns = |i: usize| s["highlighted"][i]["turns"].as_f64().unwrap();
            let core = if s["cores"].as_array().unwrap().is_empty() {
                "–".to_string()
            } else {
                format!("{:.2}", f("length_2d_core"))
            };
            t.push_str(&format!(
                "| {mix} | {species} | {:.2} ± {} | {core} | {} | {:.4} | {:.4} | {:.2} to {:.2} |\n",
                f("length_2d"),
                e2(f("length_2d_error")),
                f("layers"),
                f("x_std") / f("t"),
                s["ballistic_limit"].as_f64().unwrap(),
                turns(0),
                turns(4),
            ));
        }
    }
    check(&readme, "line-table", &t);
}

/// Each method's error bars in the accuracy scenes' `error-bars.csv`.
#[test]
fn the_error_bar_table_is_the_studys() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    let mut t = String::from(
        "| mix | method | `ok` results | outside their bar | median bar / error |\n|---|---|---|---|---|\n",
    );
    for (scene, mix) in [("accuracy-30-70", "30:70"), ("accuracy-50-50", "50:50")] {
        let rows = csv(&format!("output/{scene}/error-bars.csv"));
        for m in [
            "rk4",
            "dopri5",
            "dop853",
            "dopri5-regions",
            "dop853-regions",
        ] {
            let ok: Vec<_> = rows
                .iter()
                .filter(|r| r["method"] == m && r["status"] == "ok")
                .collect();
            let outside = ok.iter().filter(|r| r["outside"] == "true").count();
            let mut ratio: Vec<f64> = ok
                .iter()
                .map(|r| {
                    let floor = 100.0 * f64::EPSILON * num(r, "reference");
                    num(r, "period_error") / num(r, "error").max(floor)
                })
                .collect();
            ratio.sort_by(f64::total_cmp);
            let n = ratio.len();
            let median = if n % 2 == 1 {
                ratio[n / 2]
            } else {
                0.5 * (ratio[n / 2 - 1] + ratio[n / 2])
            };
            t.push_str(&format!(
                "| {mix} | {m} | {} | {outside} | {median:.1} |\n",
                count(ok.len() as f64)
            ));
        }
    }
    check(&readme, "error-bars", &t);
}

/// `1.5 MiB`, as the run prints sizes.
fn mib(bytes: f64) -> String {
    format!("{:.1} MiB", bytes / (1024.0 * 1024.0))
}

/// What each scene of the default run writes, from the committed outputs: the streamed files'
/// bytes as their scenes' `paths-summary.json` recorded them (the files themselves are not
/// committed), every other committed file as it is. The run stays within 250 MB.
#[test]
fn what_each_default_scene_writes_and_the_run_within_250_mb() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).unwrap();
    // Written by the run but not committed (git-ignored): the streamed files, counted from the
    // summaries, and the accuracy scenes' study-points.csv (about 4 MB each), allowed for below.
    let uncommitted = [
        "paths.mcap",
        "tracers.parquet",
        "paths.pvd",
        "vtk",
        "study-points.csv",
    ];
    let mut scenes: Vec<String> = std::fs::read_dir(format!("{ROOT}/scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    scenes.sort();
    let mut t = String::from(
        "| scene | samples (species × tracers × times) | `paths.mcap` | `tracers.parquet` | `paths.pvd`, `vtk/` | other files |\n|---|---|---|---|---|---|\n",
    );
    let (mut streamed, mut others) = (0.0, 0.0);
    let (mut rest, mut plain) = (0.0, 0);
    for name in &scenes {
        let dir = format!("{ROOT}/output/{name}");
        let other: u64 = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| !uncommitted.contains(&e.file_name().to_string_lossy().as_ref()))
            .map(|e| e.metadata().unwrap().len())
            .sum();
        others += other as f64;
        let summary = std::path::Path::new(&dir).join("paths-summary.json");
        if !summary.exists() {
            rest += other as f64;
            plain += 1;
            continue;
        }
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
        let scene: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(format!("{dir}/scene.json")).unwrap())
                .unwrap();
        let formats: Vec<&str> = scene["paths"]["formats"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap())
            .collect();
        let species = s["species"].as_array().unwrap();
        let tracers = species[0]["tracers"].as_u64().unwrap();
        let times = s["samples_per_tracer"].as_u64().unwrap();
        let file = |key: &str, format: &str| -> (f64, String) {
            assert_eq!(
                formats.contains(&format),
                !s[key].is_null(),
                "{name}: {key} against formats {formats:?}"
            );
            match s[key]["bytes"].as_f64() {
                Some(b) => (b, mib(b)),
                None => (0.0, "–".to_string()),
            }
        };
        let (m, m_text) = file("recording", "mcap");
        let (p, p_text) = file("table", "parquet");
        let (v, v_text) = file("vtk", "vtk");
        if p > 0.0 {
            // The table's bound before the run holds for what was written.
            let bound = stripes::export::table::bytes_needed(species.len() as u64, tracers, times);
            assert!(p <= bound.unwrap() as f64, "{name}: {p} > {bound:?}");
            assert_eq!(
                s["table"]["rows"].as_u64().unwrap(),
                species.len() as u64 * tracers * times
            );
        }
        let zstd = if scene["paths"]["compression"] == "zstd" && m > 0.0 {
            " (zstd)"
        } else {
            ""
        };
        streamed += m + p + v;
        t.push_str(&format!(
            "| `{name}` | {} × {} × {} | {m_text}{zstd} | {p_text} | {v_text} | {} |\n",
            species.len(),
            count(tracers as f64),
            count(times as f64),
            mib(other as f64)
        ));
    }
    let total = streamed + others;
    t.push_str(&format!(
        "| the {plain} other scenes | | | | | {} |\n| **the default run**, but for `study-points.csv` | | | | | **{} ({:.0} MB)** |\n",
        mib(rest),
        mib(total),
        total / 1e6
    ));
    check(&readme, "scene-sizes", &t);
    // With the uncommitted study points (2 × about 4 MB) allowed for.
    assert!(
        total + 10e6 <= 250e6,
        "the default run writes {total} bytes"
    );
}
