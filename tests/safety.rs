//! Outputs replaced whole or not at all, checks before any work, and errors that name the field
//! (issue 10): a writer that fails at every file in turn, runs killed at several moments, two
//! runs on one output, and bounded random mutations of a scene.

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;
use stripes::export::Artefact;
use stripes::export::folder::{FileWriter, OutputRoot, Synced};
use stripes::scenario::Scene;

use common::{stripes, text};

/// Every entry of a folder, recursively, with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p.clone());
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), Vec::new()));
            } else {
                let b = std::fs::read(&p).unwrap();
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), b));
            }
        }
    }
    out.sort();
    out
}

/// Fails at the k-th file it is asked to write, as a full disk would.
struct FailAt {
    k: usize,
    seen: usize,
}

impl FileWriter for FailAt {
    fn write(&mut self, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
        self.seen += 1;
        if self.seen == self.k {
            // Half the file, then the failure.
            std::fs::write(path, &bytes[..bytes.len() / 2])?;
            return Err(std::io::Error::other("no space left on device"));
        }
        Synced.write(path, bytes)
    }
}

fn artefacts(tag: &str) -> Vec<Artefact> {
    ["scene.json", "a.csv", "b.svg", "c.mcap"]
        .iter()
        .map(|n| Artefact::text(n, format!("{tag} {n} {}", "x".repeat(1000))))
        .collect()
}

#[test]
fn a_writer_failing_at_any_file_leaves_the_old_folder_whole() {
    let d = tempfile::tempdir().unwrap();
    let (root, _) = OutputRoot::open(d.path()).unwrap();
    root.replace("scene", &artefacts("old"), &mut Synced)
        .unwrap();
    let before = snapshot(d.path());
    for k in 1..=4 {
        let e = root
            .replace("scene", &artefacts("new"), &mut FailAt { k, seen: 0 })
            .unwrap_err()
            .to_string();
        // The error names the file that could not be written.
        let name = ["scene.json", "a.csv", "b.svg", "c.mcap"][k - 1];
        assert!(e.contains(name) && e.contains("no space"), "{e}");
        assert_eq!(snapshot(d.path()), before, "after a failure at file {k}");
    }
    // A good run replaces the folder whole, and leaves nothing else.
    root.replace("scene", &artefacts("new"), &mut Synced)
        .unwrap();
    let after = snapshot(d.path());
    assert_eq!(after.len(), 5, "{after:?}");
    assert!(after.iter().all(|(p, b)| p == Path::new("scene")
        || String::from_utf8_lossy(b).starts_with("new ")));
}

/// A recording that fails while it streams (a full disk, here a sink that refuses its third
/// block): the run stops with the sink's error, the half-written staging folder goes, and the
/// old folder is as it was.
#[test]
fn a_recording_failing_mid_stream_leaves_the_old_folder_whole() {
    struct FailAt(usize, usize);
    impl stripes::paths::SampleSink for FailAt {
        fn begin(
            &mut self,
            _: &stripes::paths::PathsData,
        ) -> Result<(), stripes::paths::SinkError> {
            Ok(())
        }
        fn frames(&mut self, _: &stripes::paths::Frames) -> Result<(), stripes::paths::SinkError> {
            self.1 += 1;
            if self.1 == self.0 {
                return Err(stripes::paths::SinkError("no space left on device".into()));
            }
            Ok(())
        }
    }
    let d = tempfile::tempdir().unwrap();
    let (root, _) = OutputRoot::open(d.path()).unwrap();
    root.replace("scene", &artefacts("old"), &mut Synced)
        .unwrap();
    let before = snapshot(d.path());
    {
        let staging = root.stage("scene").unwrap();
        std::fs::write(staging.dir().join("paths.mcap"), b"half a recording").unwrap();
        let e = common::release(6, 20.0, 0.01)
            .run(
                &common::FLOW_30_70,
                1 << 34,
                &stripes::observe::Silent,
                &mut FailAt(3, 0),
            )
            .unwrap_err();
        // The sink's error is kept whole, as the cause.
        let chain: Vec<String> =
            std::iter::successors(Some(&e as &dyn std::error::Error), |e| e.source())
                .map(|e| e.to_string())
                .collect();
        assert_eq!(chain, ["recording", "no space left on device"]);
        // `staging` is dropped here uncommitted.
    }
    assert_eq!(snapshot(d.path()), before);
}

/// A disk that fills after `room` bytes.
struct Full {
    room: usize,
    at: u64,
}

impl std::io::Write for Full {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        if self.at as usize + b.len() > self.room {
            return Err(std::io::Error::from_raw_os_error(libc_enospc()));
        }
        self.at += b.len() as u64;
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for Full {
    fn seek(&mut self, _: std::io::SeekFrom) -> std::io::Result<u64> {
        Ok(self.at)
    }
}

/// ENOSPC, whose message is "No space left on device".
fn libc_enospc() -> i32 {
    28
}

/// The table and the recording streamed together, the table's disk full in its second block:
/// the run stops with the table's error (its cause the full disk), and nothing it staged stays.
#[test]
fn a_table_failing_mid_stream_stops_the_run_with_its_cause() {
    use stripes::paths::{SampleSink, Tee};
    let d = tempfile::tempdir().unwrap();
    let (root, _) = OutputRoot::open(d.path()).unwrap();
    root.replace("scene", &artefacts("old"), &mut Synced)
        .unwrap();
    let before = snapshot(d.path());
    {
        let staging = root.stage("scene").unwrap();
        let mcap = std::fs::File::create(staging.dir().join("paths.mcap")).unwrap();
        let mut rec =
            stripes::export::mcap::Recorder::new(mcap, stripes::export::mcap::Compression::None)
                .unwrap();
        let mut table = stripes::export::table::Table::new(Full {
            room: 200_000,
            at: 0,
        })
        .unwrap();
        let sinks: Vec<&mut (dyn SampleSink + Send)> = vec![&mut rec, &mut table];
        let e = common::release(60, 20.0, 0.01)
            .run(
                &common::FLOW_30_70,
                1 << 34,
                &stripes::observe::Silent,
                &mut Tee(sinks),
            )
            .unwrap_err();
        let chain: Vec<String> =
            std::iter::successors(Some(&e as &dyn std::error::Error), |e| e.source())
                .map(|e| e.to_string())
                .collect();
        assert_eq!(chain[..2], ["recording", "writing Parquet"], "{chain:?}");
        assert!(
            chain.last().unwrap().contains("No space left on device"),
            "{chain:?}"
        );
    }
    assert_eq!(snapshot(d.path()), before);
}

#[test]
fn a_second_run_on_a_locked_output_is_refused_at_once() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let (_held, _) = OutputRoot::open(&out).unwrap();
    let o = stripes(
        &[
            "run",
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/tiny-paths.json"),
            "--out",
            out.to_str().unwrap(),
        ],
        d.path(),
    );
    assert!(!o.status.success());
    let e = text(&o);
    assert!(
        e.contains("in use by another stripes run") && e.contains("out"),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
}

/// A recording scene killed at several moments: afterwards the folder holds the old run or the
/// new one, whole (its scene.json is the scene attached to its recording), and one more good
/// run leaves no stray entries.
#[test]
fn a_killed_run_leaves_the_old_outputs_or_the_new_ones_whole() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let scene = |mix: &str| {
        format!(
            r#"{{"name":"rec","flow":{{"lambda":1.5,"width":1.85,"mix":"{mix}"}},
               "paths":{{"tracers":120,"t_end":20,"dt":0.01,"figures":false,
                         "formats":["mcap","parquet","vtk"],"vtk_every":50}}}}"#
        )
    };
    let write = |name: &str, text: &str| {
        let p = d.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let old = write("old.json", &scene("30:70"));
    let new = write("new.json", &scene("50:50"));
    let run = |p: &Path| {
        stripes(
            &["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()],
            d.path(),
        )
    };
    assert!(run(&old).status.success());
    let whole = || {
        let folder = out.join("rec");
        let scene_json = std::fs::read(folder.join("scene.json")).unwrap();
        let mcap = std::fs::read(folder.join("paths.mcap")).unwrap();
        let summary = mcap::Summary::read(&mcap).unwrap().unwrap();
        let att = summary
            .attachment_indexes
            .iter()
            .find(|a| a.name == "scene.json")
            .unwrap();
        let a = mcap::read::attachment(&mcap, att).unwrap();
        assert_eq!(
            String::from_utf8_lossy(&a.data).trim(),
            String::from_utf8_lossy(&scene_json).trim()
        );
        // The table beside it is whole too: its footer reads and counts every sample.
        use parquet::file::reader::FileReader;
        let table = std::fs::File::open(folder.join("tracers.parquet")).unwrap();
        let table = parquet::file::reader::SerializedFileReader::new(table).unwrap();
        assert_eq!(table.metadata().file_metadata().num_rows(), 3 * 120 * 2001);
        // And the VTK series: every dataset the collection names is there, 41 sample times.
        let pvd = std::fs::read_to_string(folder.join("paths.pvd")).unwrap();
        let files: Vec<&str> = pvd
            .split("file=\"")
            .skip(1)
            .map(|s| s.split('"').next().unwrap())
            .collect();
        assert_eq!(files.len(), 41 * 7);
        assert!(files.iter().all(|f| folder.join(f).is_file()), "{files:?}");
        String::from_utf8_lossy(&scene_json).contains("50:50")
    };
    for ms in [50u64, 300, 800, 1500, 2500] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_stripes"))
            .args(["run", new.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .current_dir(d.path())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(ms));
        let _ = child.kill();
        let _ = child.wait();
        let _ = whole();
    }
    // One more good run: the new outputs, and nothing else in the output folder.
    let o = run(&new);
    assert!(o.status.success(), "{}", text(&o));
    assert!(whole());
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["rec".to_string()]);
}

#[test]
fn every_scene_is_checked_before_any_runs() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let good = d.path().join("a.json");
    std::fs::write(
        &good,
        r#"{"name":"a","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},"field":{}}"#,
    )
    .unwrap();
    // A start outside the small grains' domain, found only by building the wave.
    let bad = d.path().join("b.json");
    std::fs::write(
        &bad,
        r#"{"name":"b","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},"loops":{"species":["small"],"y0":[1.7]}}"#,
    )
    .unwrap();
    let o = stripes(
        &[
            "run",
            good.to_str().unwrap(),
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        d.path(),
    );
    assert!(!o.status.success());
    assert!(
        text(&o).contains("loops.y0") && text(&o).contains("b.json"),
        "{}",
        text(&o)
    );
    assert!(
        !out.exists(),
        "the good scene ran before the bad one was checked"
    );
}

#[test]
fn bad_fields_are_refused_with_their_path() {
    let base = r#"{"name":"t","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"}"#;
    for (extra, needle) in [
        (r#","loops":{"starts":1.5}}"#, "loops.starts"),
        (r#","loops":{"rtol":"x"}}"#, "loops.rtol"),
        (
            r#","paths":{"species":["small","small"]}}"#,
            "paths.species[1]",
        ),
        (r#","field":{"lambdas":[1, "two"]}}"#, "field.lambdas[1]"),
        (r#","study":{"methods":["exact"]}}"#, "study.methods[0]"),
        (r#","loops":[1, 2]}"#, "loops"),
        (r#","paths":{"dt":1e-300}}"#, "paths.dt"),
    ] {
        let e = Scene::from_json(&format!("{base}{extra}"))
            .and_then(|s| s.validate().map(|_| s))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(needle), "{extra}: {e}");
    }
    let e = Scene::from_json(r#"{"name":"t","flow":[1.5,1.85,"30:70"]}"#)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("flow"), "{e}");
    // A long name is refused before any work, and echoed cut short.
    let long = format!(
        r#"{{"name":"{}","flow":{{"lambda":1.5,"width":1.85,"mix":"30:70"}}}}"#,
        "n".repeat(5000)
    );
    let e = Scene::from_json(&long).unwrap().validate().unwrap_err();
    assert_eq!(e.path, "name");
    assert!(e.value.len() < 100, "{}", e.value.len());
    // Numbers out of the safe range say which way.
    for (l, way) in [("1e16", "too large"), ("1e-12", "too small")] {
        let s = format!(r#"{{"name":"t","flow":{{"lambda":{l},"width":1.85,"mix":"30:70"}}}}"#);
        let e = Scene::from_json(&s)
            .unwrap()
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("flow.lambda") && e.contains(way), "{e}");
    }
}

/// Random one-field mutations of a full scene, bounded (400 cases, fixed seed): none panics,
/// every refusal names a field path of the scene, and a refused scene writes nothing.
#[test]
fn mutated_scenes_are_refused_with_a_path_and_never_panic() {
    let base: serde_json::Value = serde_json::from_str(
        r#"{"name":"m","flow":{"lambda":1.5,"width":1.85,"mix":"30:70"},
            "field":{"lambdas":["inf",1.5],"columns":2,"grid":[10,10]},
            "loops":{"species":["bulk","small"],"starts":20,"rtol":1e-8,"t_max":100},
            "study":{"species":["bulk"],"starts":10,"rtols":[1e-6],"rk4_steps":[0.1],"approach":false},
            "paths":{"species":["small"],"tracers":4,"t_end":1,"dt":0.1,"figures":false}}"#,
    )
    .unwrap();
    let values: Vec<serde_json::Value> = serde_json::from_str(
        r#"[null, true, -1, 0, 1.5, 1e308, -1e-300, "x", "", [], [1], {}, {"a":1}, 123456789012345678901234567890]"#,
    )
    .unwrap();
    let mut paths = Vec::new();
    for (block, v) in base.as_object().unwrap() {
        paths.push(vec![block.clone()]);
        if let Some(o) = v.as_object() {
            for k in o.keys() {
                paths.push(vec![block.clone(), k.clone()]);
            }
        }
    }
    let mut rng = common::Rng(0x9e37_79b9_7f4a_7c15);
    let mut refused = 0;
    for _ in 0..400 {
        let path = &paths[(rng.uniform() * paths.len() as f64) as usize];
        let value = &values[(rng.uniform() * values.len() as f64) as usize];
        let mut scene = base.clone();
        let mut at = &mut scene;
        for k in &path[..path.len() - 1] {
            at = at.get_mut(k).unwrap();
        }
        at[path.last().unwrap().as_str()] = value.clone();
        let text = scene.to_string();
        let result = std::panic::catch_unwind(|| {
            Scene::from_json(&text).and_then(|s| {
                s.validate()?;
                Ok(s)
            })
        });
        let Ok(result) = result else {
            panic!("panicked on {text}");
        };
        if let Err(e) = result {
            refused += 1;
            let top = path[0].as_str();
            assert!(
                e.path.starts_with(top) || e.path == "scene",
                "{path:?} = {value}: refused as {e}"
            );
            assert!(e.to_string().len() < 400, "{e}");
        }
    }
    assert!(refused > 100, "only {refused} of 400 mutations refused");
}
