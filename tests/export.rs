//! Outputs checked by format: the CSV and JSON files against hand-written expected text for
//! small hand-made data, and every SVG figure parsed by a real XML parser and searched for the
//! series it must draw.

use stripes::export::csv;
use stripes::export::svg::{LoopQuantity, loops_svg};
use stripes::integrate::{Method, Settings, Status};
use stripes::loops::{LoopResult, LoopsData, Solver};
use stripes::observe::Silent;
use stripes::scenario::Scene;
use stripes::study::{Point, Row, StudyData};
use stripes::tracer::Species;
use stripes::wave::Wave;
use stripes::zone::Regional;

fn result(species: Species, y0: f64, period: Option<f64>, status: Status) -> LoopResult {
    LoopResult {
        species,
        y0,
        period,
        period_error: period.map(|_| 3.5e-12),
        closure_error: period.map(|_| 2.5e-11),
        drift: None,
        drift_error: None,
        rhs_evals: 496,
        steps: 40,
        rejected: 1,
        events: 3,
        check_rhs_evals: 750,
        status,
        reason: status.reason().map(String::from),
        time_in: Regional {
            upper_half: period.map(|t| 0.5 * t),
            lower_half: period.map(|t| 0.5 * t),
            ..Regional::default()
        },
    }
}

#[test]
fn loops_csv_and_json_have_their_columns_and_values() {
    let rs = [
        result(Species::Bulk, 0.25, Some(5.5), Status::Ok),
        result(Species::Small, 1.0, None, Status::NoReturn),
    ];
    assert_eq!(
        csv::loops(&rs),
        "species,y0,period,period_error,drift,drift_error,closure_error,rhs_evals,steps,rejected,\
         events,check_rhs_evals,status,reason,\
         t_pure_small,t_pure_large,t_eye,t_fan_upper,t_fan_lower,t_upper_half,t_lower_half\n\
         bulk,2.5e-1,5.5e0,3.5e-12,,,2.5e-11,496,40,1,3,750,ok,,,,,,,2.75e0,2.75e0\n\
         small,1e0,,,,,,496,40,1,3,750,no-return,\"no loop closed by t_max, or the start is a stagnation point\",,,,,,,\n"
    );
    let data = LoopsData {
        lambda: 1.5,
        width: 1.85,
        small_fraction: 0.7,
        wave: None,
        solver: Solver::Exact { t_max: 500.0 },
        period_axis_max: 16.0,
        results: rs[..1].to_vec(),
    };
    assert_eq!(
        serde_json::to_string(&data).unwrap(),
        r#"{"lambda":1.5,"width":1.85,"small_fraction":0.7,"wave":null,"settings":"exact","period_axis_max":16.0,"results":[{"species":"bulk","y0":0.25,"period":5.5,"period_error":3.5e-12,"closure_error":2.5e-11,"drift":null,"drift_error":null,"rhs_evals":496,"steps":40,"rejected":1,"events":3,"check_rhs_evals":750,"status":"ok","reason":null,"time_in":{"pure_small":null,"pure_large":null,"eye":null,"fan_upper":null,"fan_lower":null,"upper_half":2.75,"lower_half":2.75}}]}"#
    );
    let s = serde_json::to_value(Solver::Integrate(Settings::default())).unwrap();
    assert_eq!(s["method"], "dop853-regions");
    assert_eq!(s["rtol"], 1e-10);
}

#[test]
fn study_csvs_have_one_row_per_configuration_and_per_start() {
    let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let point = |y0: f64, rel: Option<f64>, status| Point {
        y0,
        reference: 5.0,
        period: rel.map(|r| 5.0 * (1.0 + r)),
        rel_error: rel,
        status,
        reason: (status != Status::Ok).then(|| "a \"quoted\" reason".to_string()),
        rhs_evals: 600,
        micros: 12.5,
        failed: status != Status::Ok,
        near_singular: false,
    };
    let data = StudyData {
        lambda: 1.5,
        width: 1.85,
        small_fraction: 0.7,
        wave,
        singular_points: vec![],
        rows: vec![Row {
            species: Species::Small,
            method: Method::Dop853Regions,
            tolerance: 1e-8,
            failure_threshold: 1e-6,
            starts: 2,
            ok: 1,
            failures: 1,
            median_rel_error: Some(0.5),
            max_rel_error: Some(0.5),
            max_rel_error_regular: Some(0.5),
            mean_rhs_evals: 600.0,
            mean_micros: 12.5,
            points: vec![
                point(0.5, Some(0.5), Status::Ok),
                point(1.0, None, Status::MaxSteps),
            ],
        }],
        bars: None,
        approach: vec![],
        error_bars: vec![],
    };
    assert_eq!(
        csv::study_summary(&data),
        "species,method,tolerance,starts,ok,failures,median_rel_error,max_rel_error,max_rel_error_regular,mean_rhs_evals,mean_micros\n\
         small,dop853-regions,1e-8,2,1,1,5e-1,5e-1,5e-1,600.0,12.500\n"
    );
    assert_eq!(
        csv::study_points(&data),
        "species,method,tolerance,y0,reference,period,rel_error,status,reason,rhs_evals,micros,failed,near_singular\n\
         small,dop853-regions,1e-8,5e-1,5e0,7.5e0,5e-1,ok,,600,12.500,false,false\n\
         small,dop853-regions,1e-8,1e0,5e0,,,max-steps,\"a \"\"quoted\"\" reason\",600,12.500,true,false\n"
    );
}

/// The scene's files, made by every exporter from blocks computed by the library.
fn files(scene: &str) -> Vec<(String, Vec<u8>)> {
    let scene = Scene::from_json(scene).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = stripes::run::run_scene(&scene, 1 << 34, None, &Silent, dir.path()).unwrap();
    // What a run streams (the recording) is in the folder; the rest comes back to be written.
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect();
    files.extend(out.artefacts.into_iter().map(|a| (a.name, a.bytes)));
    files
}

/// The SVG parsed by a real XML parser; its elements' `stroke` and `fill` colours, and texts.
struct Svg {
    strokes: Vec<String>,
    fills: Vec<String>,
    texts: Vec<String>,
    polylines: usize,
    polygons: usize,
}

/// Drawing units per pixel of an SVG: its root's `viewBox` over its `width` and `height`, the
/// same both ways. Plotters puts every point on a whole drawing unit, so at 1:1 curves climb in
/// whole-pixel stairs; it must be at least 4, a whole number, and the size whole pixels.
fn scale(name: &str, root: roxmltree::Node) -> f64 {
    let size = |a: &str| -> f64 {
        let v = root
            .attribute(a)
            .unwrap_or_else(|| panic!("{name}: no {a}"));
        v.parse::<u32>()
            .unwrap_or_else(|_| panic!("{name}: {a} = {v:?}, not whole pixels")) as f64
    };
    let (w, h) = (size("width"), size("height"));
    assert!(w > 100.0 && h > 100.0, "{name}: {w} x {h}");
    let view: Vec<f64> = root
        .attribute("viewBox")
        .unwrap_or_else(|| panic!("{name}: no viewBox"))
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let s = view[2] / w;
    assert_eq!(
        view,
        [0.0, 0.0, s * w, s * h],
        "{name}: viewBox for {w} x {h}"
    );
    assert!(
        s >= 4.0 && s.fract() == 0.0,
        "{name}: {s} drawing units a pixel"
    );
    s
}

fn parse(name: &str, bytes: &[u8]) -> Svg {
    let text = std::str::from_utf8(bytes).unwrap();
    let doc = roxmltree::Document::parse(text).unwrap_or_else(|e| panic!("{name}: {e}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg", "{name}");
    let s = scale(name, root);
    let all: Vec<_> = doc.descendants().filter(|n| n.is_element()).collect();
    // Text stays readable: each font is one of the figures' sizes in pixels (9 to 20; plotters
    // writes `font-size` as the size over 1.24), scaled like the rest of the drawing.
    for t in all.iter().filter(|n| n.tag_name().name() == "text") {
        let size: f64 = t.attribute("font-size").unwrap().parse().unwrap();
        let pixels = size * 1.24 / s;
        assert!(
            (pixels - pixels.round()).abs() < 1e-9 && (9.0..=20.0).contains(&pixels),
            "{name}: {:?} in a font of {pixels} pixels",
            t.text()
        );
    }
    let attr = |k: &str| -> Vec<String> {
        all.iter()
            .filter_map(|n| n.attribute(k))
            .map(|s| s.to_ascii_uppercase())
            .collect()
    };
    Svg {
        strokes: attr("stroke"),
        fills: attr("fill"),
        texts: all
            .iter()
            .filter(|n| n.tag_name().name() == "text")
            .filter_map(|n| n.text())
            .map(|t| t.trim().to_string())
            .collect(),
        polylines: all
            .iter()
            .filter(|n| n.tag_name().name() == "polyline")
            .count(),
        polygons: all
            .iter()
            .filter(|n| n.tag_name().name() == "polygon")
            .count(),
    }
}

/// The points of each polyline stroked in `colour` (`#RRGGBB`), in pixels of the figure, but
/// for legend marks (two points).
fn curves(bytes: &[u8], colour: &str) -> Vec<Vec<(f64, f64)>> {
    let doc = roxmltree::Document::parse(std::str::from_utf8(bytes).unwrap()).unwrap();
    let s = scale("curves", doc.root_element());
    doc.descendants()
        .filter(|n| n.tag_name().name() == "polyline" && n.attribute("stroke") == Some(colour))
        .map(|n| {
            n.attribute("points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse::<f64>().unwrap() / s, y.parse::<f64>().unwrap() / s)
                })
                .collect::<Vec<_>>()
        })
        .filter(|c| c.len() > 2)
        .collect()
}

/// The share of the coordinates of `curves` that fall between whole pixels.
fn between_pixels(curves: &[Vec<(f64, f64)>]) -> f64 {
    let all: Vec<f64> = curves.iter().flatten().flat_map(|p| [p.0, p.1]).collect();
    all.iter().filter(|v| v.fract() != 0.0).count() as f64 / all.len() as f64
}

fn has(colours: &[String], hex: &str) -> bool {
    colours.iter().any(|c| c == hex)
}

#[test]
fn field_and_loop_figures_parse_and_draw_their_series() {
    let out = files(
        r#"{"name":"t","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},
            "field":{"lambdas":["inf",1.5],"grid":[8,6]},
            "loops":{"starts":12,"drift":true}}"#,
    );
    let names: Vec<&str> = out.iter().map(|f| f.0.as_str()).collect();
    for n in [
        "scene.json",
        "field.svg",
        "field.json",
        "loops.svg",
        "drift.svg",
        "loops.csv",
        "loops.json",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    for (name, bytes) in &out {
        match name.as_str() {
            "field.svg" => {
                let s = parse(name, bytes);
                // The wave panel: 3 regions and 2 × 48 fan bands; shocks red, leads turquoise.
                assert!(s.polygons >= 3 + 2 * 48, "{}", s.polygons);
                assert!(has(&s.strokes, "#DC1E28") && has(&s.strokes, "#00D7E6"));
                for p in ["A", "B", "C", "D", "Λ = ∞", "Λ = 3/2"] {
                    assert!(s.texts.iter().any(|t| t == p), "{p} in {:?}", s.texts);
                }
            }
            "loops.svg" | "drift.svg" => {
                let s = parse(name, bytes);
                // One curve per species: bulk blue, small black, large green.
                for c in ["#1F5ADC", "#000000", "#149628"] {
                    assert!(has(&s.strokes, c), "{name}: no {c}");
                }
                assert!(s.polylines >= 3);
                for p in ["ỹ_A", "ỹ_C", "bulk", "small", "large"] {
                    assert!(s.texts.iter().any(|t| t == p), "{name}: {p}");
                }
                // The curves are drawn between whole pixels, not on them.
                let share = between_pixels(&curves(bytes, "#1F5ADC"));
                assert!(
                    share > 0.5,
                    "{name}: {share} of the bulk curve between pixels"
                );
            }
            "loops.csv" => {
                let text = std::str::from_utf8(bytes).unwrap();
                assert_eq!(text.lines().count(), 1 + 3 * 12);
                assert!(text.lines().skip(1).all(|l| l.split(',').count() == 21));
            }
            _ => {}
        }
    }
}

#[test]
fn study_and_path_figures_parse_and_draw_their_series() {
    let out = files(
        r#"{"name":"t","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},
            "study":{"starts":10,"rk4_steps":[0.05],"rtols":[1e-4,1e-10],"approach":true},
            "paths":{"tracers":8,"t_end":2,"dt":0.1}}"#,
    );
    let svg = |n: &str| {
        let (_, b) = out
            .iter()
            .find(|f| f.0 == n)
            .unwrap_or_else(|| panic!("{n}"));
        parse(n, b)
    };
    // Every method in its colour: rk4, dopri5, dop853, dopri5-regions, dop853-regions.
    let methods = ["#E68200", "#64A0E6", "#D22828", "#1446BE", "#14823C"];
    for n in ["work-precision-evals.svg", "work-precision-time.svg"] {
        let s = svg(n);
        for c in methods {
            assert!(has(&s.strokes, c) || has(&s.fills, c), "{n}: no {c}");
        }
        for sp in ["bulk tracers", "small tracers", "large tracers"] {
            assert!(s.texts.iter().any(|t| t == sp), "{n}: {sp}");
        }
    }
    // The error bars against the true errors: every method's colour, the diagonal.
    let s = svg("error-bars.svg");
    for c in methods {
        assert!(
            has(&s.strokes, c) || has(&s.fills, c),
            "error-bars.svg: no {c}"
        );
    }
    assert!(s.texts.iter().any(|t| t == "bar = error"));
    let eb = std::str::from_utf8(&out.iter().find(|f| f.0 == "error-bars.csv").unwrap().1).unwrap();
    let header = eb.lines().next().unwrap();
    assert!(
        header.starts_with("species,method,starts,y0,reference,period,error,period_error,status")
    );
    assert!(eb.lines().count() > 1 + 5 * 10);
    let s = svg("cost-along-y.svg");
    for c in &methods[1..] {
        assert!(has(&s.strokes, c), "cost: no {c}");
    }
    let s = svg("approach.svg");
    for sp in [
        "bulk tracers: approach",
        "small tracers: approach",
        "large tracers: approach",
    ] {
        assert!(s.texts.iter().any(|t| t == sp), "approach: {sp}");
    }
    for label in ["rk4 h=0.05", "dop853-regions 1e-10"] {
        assert!(s.texts.iter().any(|t| t == label), "approach: {label}");
    }
    let text = std::str::from_utf8(&out.iter().find(|f| f.0 == "approach.csv").unwrap().1).unwrap();
    assert!(text.starts_with("species,method,tolerance,point,side,distance,"));
    assert!(text.lines().count() > 100, "{}", text.lines().count());
    let s = svg("stability.svg");
    for label in ["rk4 h=0.05", "dop853-regions 1e-10"] {
        assert!(s.texts.iter().any(|t| t == label), "stability: {label}");
    }
    for n in ["paths-3d.svg", "paths-axis.svg"] {
        let s = svg(n);
        // Release line orange, end line red, the five highlighted paths.
        for c in [
            "#FF8C00", "#E60F0F", "#FF00FF", "#FFEB00", "#00E6FF", "#FFFFFF", "#00C81E",
        ] {
            assert!(has(&s.strokes, c), "{n}: no {c}");
        }
    }
    // The swept surface is drawn as faces.
    assert!(svg("paths-3d.svg").polygons > 3 * 7 * 10);
    // The released line's charts: a series per species in its colour (bulk blue, small black,
    // large green), the limits and 3-D lengths dashed beside them, and their legends.
    for (n, per_species) in [
        ("dispersion.svg", 2),
        ("stretching.svg", 2),
        ("layers.svg", 1),
    ] {
        let s = svg(n);
        for c in ["#1F5ADC", "#000000", "#149628"] {
            assert!(has(&s.strokes, c), "{n}: no series in {c}");
        }
        assert!(
            s.polylines >= 3 * per_species,
            "{n}: {} polylines",
            s.polylines
        );
        for sp in ["bulk", "small", "large"] {
            assert!(
                s.texts.iter().any(|t| t.starts_with(sp)),
                "{n}: no legend for {sp}"
            );
        }
    }
    // line.csv: a row per species and mesh time (21 samples are all mesh times), every cell
    // of the header's columns.
    let csv = std::str::from_utf8(&out.iter().find(|f| f.0 == "line.csv").unwrap().1).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..13],
        [
            "t",
            "species",
            "x_mean",
            "x_std",
            "y_mean",
            "y_std",
            "z_mean",
            "z_std",
            "length_2d",
            "length_3d",
            "layers",
            "resolution",
            "unresolved"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3 * 21);
    assert!(
        rows.iter()
            .all(|r| r.len() == header.len() && r.iter().all(|c| !c.is_empty()))
    );
    let line: serde_json::Value =
        serde_json::from_slice(&out.iter().find(|f| f.0 == "line.json").unwrap().1).unwrap();
    for sp in line["species"].as_array().unwrap() {
        assert!(sp["ballistic_limit"].as_f64().unwrap() > 0.0, "{sp}");
        assert_eq!(sp["times"].as_array().unwrap().len(), 21);
    }
    let summary = &out.iter().find(|f| f.0 == "paths-summary.json").unwrap().1;
    let v: serde_json::Value = serde_json::from_slice(summary).unwrap();
    assert_eq!(v["samples_per_tracer"], 21);
}

#[test]
fn mixing_charts_parse_and_draw_every_species_region_and_family_member() {
    let out = files(
        r#"{"name":"m","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},
            "mixing":{"residence_starts":24,"rtd_samples":8,"rtd_bins":10,
                      "lambdas":["inf",1.5,3],"mixes":["40:60","30:70"]}}"#,
    );
    let get = |n: &str| {
        &out.iter()
            .find(|f| f.0 == n)
            .unwrap_or_else(|| panic!("{n} missing"))
            .1
    };
    let hex = |c: plotters::style::RGBColor| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
    let species: Vec<String> = Species::ALL
        .iter()
        .map(|&s| hex(stripes::export::palette::species_colour(s)))
        .collect();
    let rtd = parse("recirculation.svg", get("recirculation.svg"));
    for c in &species {
        assert!(has(&rtd.strokes, c), "recirculation.svg: no series in {c}");
    }
    // Density and cumulative for each species, τ_c dashed in each panel.
    assert!(rtd.polylines >= 6, "{}", rtd.polylines);
    assert!(rtd.texts.iter().any(|t| t.starts_with("large (τ = ")));
    let res = parse("residence.svg", get("residence.svg"));
    for k in stripes::zone::RegionKey::REGIONS {
        let c = hex(stripes::export::palette::region_colour(k));
        assert!(has(&res.strokes, &c), "residence.svg: no {k:?}");
    }
    for name in ["mixing-vs-lambda.svg", "mixing-vs-mix.svg"] {
        let s = parse(name, get(name));
        assert!(s.texts.iter().any(|t| t == "ΔU"), "{name}");
        assert!(s.texts.iter().any(|t| t == "intensity I"), "{name}");
        for c in &species {
            assert!(has(&s.strokes, c), "{name}: no series in {c}");
        }
        let text = std::str::from_utf8(get(name)).unwrap();
        assert!(!text.contains("NaN") && !text.contains("inf"), "{name}");
    }
    // The flat state is named in the Λ family's title, not plotted.
    let lam = parse("mixing-vs-lambda.svg", get("mixing-vs-lambda.svg"));
    assert!(lam.texts.iter().any(|t| t.contains("Λ = ∞, flat")));
    let csv = String::from_utf8(get("mixing.csv").clone()).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    // flow, Λ = 1.5 and 3 and the two mixes: three species each; Λ = ∞: one row.
    assert_eq!(rows.len(), 5 * 3 + 1, "{csv}");
    let width = csv.lines().next().unwrap().split(',').count();
    assert!(rows.iter().all(|r| r.split(',').count() == width));
    assert!(rows.iter().any(|r| r.starts_with("lambda,inf,")));
    let v: serde_json::Value = serde_json::from_slice(get("mixing.json")).unwrap();
    assert_eq!(v["lambda_family"].as_array().unwrap().len(), 3);
    assert_eq!(v["mix_family"][0]["mix"], "40:60");
    assert_eq!(v["residence"][1]["loops"].as_array().unwrap().len(), 24);
    assert!(
        v["species"]["small"]["rtd"]["density"]
            .as_array()
            .unwrap()
            .len()
            == 10
    );
}

/// `paths-summary.json` says, for the tracers that failed, which status and why.
#[test]
fn paths_summary_gives_each_failure_its_status_and_reason() {
    let out = files(
        r#"{"name":"p","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},
            "paths":{"tracers":8,"t_end":5,"dt":0.1,"method":"rk4","step":1,"figures":false}}"#,
    );
    let summary = &out.iter().find(|f| f.0 == "paths-summary.json").unwrap().1;
    let v: serde_json::Value = serde_json::from_slice(summary).unwrap();
    let mut failed = 0;
    for s in v["species"].as_array().unwrap() {
        let by_status = s["failures"].as_array().unwrap();
        let counted: u64 = by_status.iter().map(|f| f["count"].as_u64().unwrap()).sum();
        assert_eq!(counted, s["failed"].as_u64().unwrap(), "{s}");
        for f in by_status {
            assert_ne!(f["status"], "ok");
            assert!(f["reason"].as_str().is_some_and(|r| r.len() > 15), "{f}");
        }
        failed += counted;
    }
    // rk4 at step 1 leaves the cell: the check above is not empty.
    assert!(failed > 0, "{v}");
}

/// `scene.json` is the scene as run: every default written in (no `null`), and read back it
/// runs the same blocks as the scene it came from.
#[test]
fn scene_json_writes_the_values_used() {
    fn nulls(v: &serde_json::Value, at: &str, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Null => out.push(at.to_string()),
            serde_json::Value::Object(o) => o
                .iter()
                .for_each(|(k, v)| nulls(v, &format!("{at}.{k}"), out)),
            serde_json::Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, v)| nulls(v, &format!("{at}[{i}]"), out)),
            _ => {}
        }
    }
    let mut scenes: Vec<String> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios"))
            .unwrap()
            .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap())
            .collect();
    // Every block with nothing set, and the exact method, which takes no tolerances.
    scenes.push(
        r#"{"name":"bare","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},"field":{},"loops":{},
            "study":{},"paths":{},"mixing":{}}"#
            .into(),
    );
    scenes.push(
        r#"{"name":"exact","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},
            "loops":{"method":"exact","y0":[0.3]},"mixing":{"method":"dop853-regions"}}"#
            .into(),
    );
    for text in &scenes {
        let scene = Scene::from_json(text).unwrap();
        let run = scene.as_run();
        let json = serde_json::to_value(&run).unwrap();
        let mut found = Vec::new();
        nulls(&json, "scene", &mut found);
        assert!(found.is_empty(), "{}: null at {found:?}", scene.name);
        let back = Scene::from_json(&json.to_string()).unwrap();
        back.validate().unwrap();
        assert_eq!(serde_json::to_value(back.as_run()).unwrap(), json);
        let flow = 1.5;
        let same = |a: &Scene, b: &Scene| {
            assert_eq!(
                a.loops.as_ref().map(|l| l.sweep()),
                b.loops.as_ref().map(|l| l.sweep())
            );
            assert_eq!(
                a.study.as_ref().map(|s| s.plan()),
                b.study.as_ref().map(|s| s.plan())
            );
            assert_eq!(
                a.paths.as_ref().map(|p| p.release()),
                b.paths.as_ref().map(|p| p.release())
            );
            assert_eq!(
                a.mixing.as_ref().map(|m| m.plan()),
                b.mixing.as_ref().map(|m| m.plan())
            );
            assert_eq!(
                a.field.as_ref().map(|f| (
                    f.lambdas(flow),
                    f.grid(),
                    f.columns(f.lambdas(flow).len())
                )),
                b.field.as_ref().map(|f| (
                    f.lambdas(flow),
                    f.grid(),
                    f.columns(f.lambdas(flow).len())
                ))
            );
        };
        same(&scene, &back);
    }
    // And it is what a run writes.
    let text = r#"{"name":"t","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},"field":{"grid":[5,4]},"loops":{"starts":4}}"#;
    let written = &files(text)
        .into_iter()
        .find(|f| f.0 == "scene.json")
        .unwrap()
        .1;
    let v: serde_json::Value = serde_json::from_slice(written).unwrap();
    assert_eq!(
        v,
        serde_json::to_value(Scene::from_json(text).unwrap().as_run()).unwrap()
    );
    assert_eq!(v["loops"]["rtol"], 1e-10);
    assert_eq!(v["loops"]["t_max"], 500.0);
    assert_eq!(v["field"]["lambdas"][0], 1.5);
}

/// A text of an SVG: its content, where it is anchored (in pixels of the figure), how.
struct Placed {
    text: String,
    x: f64,
    y: f64,
    size: f64,
    anchor: String,
}

fn placed_texts(bytes: &[u8]) -> Vec<Placed> {
    let text = std::str::from_utf8(bytes).unwrap();
    let doc = roxmltree::Document::parse(text).unwrap();
    let s = scale("texts", doc.root_element());
    let num = |n: &roxmltree::Node, k: &str| {
        n.attribute(k)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
            / s
    };
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| Placed {
            text: n.text().unwrap_or("").trim().to_string(),
            x: num(&n, "x"),
            y: num(&n, "y"),
            size: num(&n, "font-size"),
            anchor: n.attribute("text-anchor").unwrap_or("start").to_string(),
        })
        .collect()
}

/// Each figure says what its marks, lines and units are, and its labels stay apart.
#[test]
fn figures_explain_themselves() {
    let out = files(
        r#"{"name":"t","flow":{"lambda":1.5,"width":1.85,"mix":"50:50"},
            "field":{"lambdas":[100,1.5],"grid":[8,6]},
            "loops":{"starts":12,"drift":true,"species":["small"]},
            "study":{"species":["small"],"starts":10,"rk4_steps":[0.05],"rtols":[1e-10],"approach":true},
            "paths":{"tracers":8,"t_end":2,"dt":0.1,"species":["small"]}}"#,
    );
    let file = |n: &str| {
        &out.iter()
            .find(|f| f.0 == n)
            .unwrap_or_else(|| panic!("{n}"))
            .1
    };
    let texts = |n: &str| placed_texts(file(n));
    let any = |n: &str, needle: &str| texts(n).iter().any(|t| t.text.contains(needle));
    // The field names its mix; A is labelled on its left, C on its right, in every panel.
    assert!(any("field.svg", "50:50 mix"));
    let f = texts("field.svg");
    let (a, c): (Vec<&Placed>, Vec<&Placed>) = (
        f.iter().filter(|t| t.text == "A").collect(),
        f.iter().filter(|t| t.text == "C").collect(),
    );
    assert_eq!((a.len(), c.len()), (2, 2));
    for (a, c) in a.iter().zip(&c) {
        assert_eq!((a.anchor.as_str(), c.anchor.as_str()), ("end", "start"));
        assert!(a.x < c.x, "A at {} and C at {}", a.x, c.x);
    }
    // Each panel's caption ends above the highest point of its wave (B, on the surface).
    let doc_text = std::str::from_utf8(file("field.svg")).unwrap();
    let doc = roxmltree::Document::parse(doc_text).unwrap();
    let s = scale("field.svg", doc.root_element());
    let circles: Vec<(f64, f64)> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "circle")
        .map(|n| {
            let g = |k| n.attribute(k).unwrap().parse::<f64>().unwrap() / s;
            (g("cx"), g("cy") - g("r"))
        })
        .collect();
    for caption in f.iter().filter(|t| t.text.starts_with("Λ = ")) {
        // Captions are hung from their top (dy 0.76em); the panel's points lie within its
        // half of the figure.
        let bottom = caption.y + caption.size;
        let top_point = circles
            .iter()
            .filter(|(x, _)| (x - caption.x).abs() < 280.0)
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min);
        assert!(
            bottom + 4.0 < top_point,
            "{}: caption to {bottom}, B at {top_point}",
            caption.text
        );
    }
    // The approach chart says what dots and crosses are.
    assert!(any("approach.svg", "ok, within its allowance"));
    assert!(any("approach.svg", "ok, beyond it: silently wrong"));
    // The paths figures name their lines, and the 3-D one its x̃ unit.
    for n in ["paths-axis.svg", "paths-3d.svg"] {
        assert!(any(n, "release line, x̃ = 0, z̃ = 1/2 at t̃ = 0"), "{n}");
        assert!(any(n, "the same tracers at t̃ = 2"), "{n}");
        assert!(any(n, "five highlighted paths"), "{n}");
    }
    assert!(any("paths-3d.svg", "x̃ downslope in u*/Ω"));
    assert!(any("drift.svg", "Δx̃/T̃ (units of u*"));
    // The stability chart's axis starts at 0: no line reaches left of the tick at 0.
    let s = texts("stability.svg");
    let zero = s.iter().find(|t| t.text == "0.0").expect("a tick at 0").x;
    let doc_text = std::str::from_utf8(file("stability.svg")).unwrap();
    let doc = roxmltree::Document::parse(doc_text).unwrap();
    let per_pixel = scale("stability.svg", doc.root_element());
    let left = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .flat_map(|n| {
            n.attribute("points")
                .unwrap()
                .split_whitespace()
                .map(|p| p.split(',').next().unwrap().parse::<f64>().unwrap() / per_pixel)
                .collect::<Vec<_>>()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        left >= zero - 1.0,
        "a line from x = {left}, the axis' 0 at {zero}"
    );
    // And every row label stands left of it.
    assert!(
        s.iter()
            .filter(|t| t.text.starts_with("rk4 h="))
            .all(|t| t.x < zero)
    );
}

/// Every figure the exporters write keeps its size in pixels, over a grid finer than them.
#[test]
fn every_figure_keeps_its_size_in_pixels() {
    let out = files(
        r#"{"name":"t","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},
            "field":{"lambdas":["inf",1.5],"grid":[8,6]},
            "loops":{"starts":12,"drift":true},
            "study":{"starts":10,"rk4_steps":[0.05],"rtols":[1e-4,1e-10],"approach":true},
            "paths":{"tracers":8,"t_end":2,"dt":0.1},
            "mixing":{"residence_starts":24,"rtd_samples":8,"rtd_bins":10,
                      "lambdas":["inf",1.5],"mixes":["40:60","30:70"]}}"#,
    );
    // The sizes the figure code asks for: three species, two field panels side by side, and
    // nine rows (rk4 at one step, four methods at two tolerances) to a stability panel.
    let stability = 3 * (9 * 9 + 90);
    let sizes: [(&str, (u32, u32)); 18] = [
        ("field.svg", (2 * 560 + 110, 340 + 34)),
        ("loops.svg", (900, 560)),
        ("drift.svg", (900, 560)),
        ("work-precision-evals.svg", (3 * 470, 470)),
        ("work-precision-time.svg", (3 * 470, 470)),
        ("stability.svg", (900, stability)),
        ("cost-along-y.svg", (3 * 470, 420)),
        ("approach.svg", (3 * 470, 470)),
        ("error-bars.svg", (3 * 470, 500)),
        ("recirculation.svg", (1200, 520)),
        ("residence.svg", (900, 3 * 300 + 40)),
        ("mixing-vs-lambda.svg", (1200, 900)),
        ("mixing-vs-mix.svg", (1200, 900)),
        ("dispersion.svg", (900, 560)),
        ("stretching.svg", (900, 560)),
        ("layers.svg", (900, 560)),
        ("paths-3d.svg", (3 * 560, 520)),
        ("paths-axis.svg", (3 * 520, 380)),
    ];
    let svgs: Vec<&(String, Vec<u8>)> = out.iter().filter(|f| f.0.ends_with(".svg")).collect();
    let mut names: Vec<&str> = svgs.iter().map(|f| f.0.as_str()).collect();
    let mut expected: Vec<&str> = sizes.iter().map(|s| s.0).collect();
    names.sort();
    expected.sort();
    assert_eq!(names, expected, "the figures written");
    for (name, bytes) in svgs {
        parse(name, bytes);
        let doc = roxmltree::Document::parse(std::str::from_utf8(bytes).unwrap()).unwrap();
        let root = doc.root_element();
        let size = |a| root.attribute(a).unwrap().parse::<u32>().unwrap();
        let intended = sizes.iter().find(|s| s.0 == name).unwrap().1;
        assert_eq!((size("width"), size("height")), intended, "{name}");
        assert_eq!(
            scale(name, root),
            f64::from(stripes::export::svg::SCALE),
            "{name}"
        );
    }
}

/// A smooth series is drawn where its values fall, between pixels: periods rising by a quarter
/// to a half pixel from one start to the next are drawn one above the other, none level with the
/// one before (on whole pixels they would climb in stairs, every other point level), and each
/// within a quarter pixel of the straight map of its value (on whole pixels, up to a half).
#[test]
fn curves_are_drawn_between_pixels_without_stairs() {
    let n = 300;
    let results: Vec<LoopResult> = (0..n)
        .map(|i| {
            let y0 = 0.05 + 1.75 * i as f64 / (n - 1) as f64;
            let period = 3.0 + 2.5 * y0 + 0.3 * (3.0 * y0).sin();
            result(Species::Bulk, y0, Some(period), Status::Ok)
        })
        .collect();
    let data = LoopsData {
        lambda: 1.5,
        width: 1.85,
        small_fraction: 0.7,
        wave: None,
        solver: Solver::Exact { t_max: 500.0 },
        period_axis_max: 16.0,
        results,
    };
    let svg = loops_svg(&data, "periods", LoopQuantity::Period).unwrap();
    let bulk = curves(svg.as_bytes(), "#1F5ADC");
    assert_eq!(bulk.len(), 1, "one bulk curve");
    let pts = &bulk[0];
    assert_eq!(pts.len(), n);
    let share = between_pixels(&bulk);
    assert!(share > 0.5, "{share} of the points between pixels");
    // The drawn height against the period: a straight line, fitted by least squares.
    let periods: Vec<f64> = data.results.iter().map(|r| r.period.unwrap()).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let (mp, my) = (mean(&periods), mean(&ys));
    let slope = periods
        .iter()
        .zip(&ys)
        .map(|(p, y)| (p - mp) * (y - my))
        .sum::<f64>()
        / periods.iter().map(|p| (p - mp).powi(2)).sum::<f64>();
    // The periods rise from one start to the next by less than a pixel (the y axis points
    // down), so that on whole pixels some would stay level.
    let rises: Vec<f64> = periods.windows(2).map(|w| -slope * (w[1] - w[0])).collect();
    let (lo, hi) = rises
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    assert!(lo > 0.25 && hi < 1.0, "rises of {lo} to {hi} pixels");
    let level = pts.windows(2).filter(|w| w[1].1 >= w[0].1).count();
    assert_eq!(level, 0, "{level} of {} steps drawn level", n - 1);
    let off = periods
        .iter()
        .zip(&ys)
        .map(|(p, y)| (y - my - slope * (p - mp)).abs())
        .fold(0.0, f64::max);
    assert!(
        off < 0.25,
        "a point {off} pixels from where its period falls"
    );
}
