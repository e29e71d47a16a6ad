//! `tracers.parquet` read back with the `parquet` crate's own reader, row by row, against the
//! samples of the recording written from the same stream (decoded from the descriptors in the
//! MCAP file) and against the release's own numbers.

mod common;
use common::{FLOW_30_70, release};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use prost_reflect::{DescriptorPool, DynamicMessage, Value};
use std::io::Cursor;
use stripes::export::mcap::{Compression, Recorder};
use stripes::export::table::Table;
use stripes::observe::Silent;
use stripes::paths::{PathsData, SampleSink, Tee};
use stripes::tracer::Species;

/// One row: species, id, t, x, y, z, phi.
type Row = (String, i64, f64, [f64; 3], Option<f64>);

/// A release of `species` streamed to both a recording and a table at once.
fn both(
    species: &[Species],
    flow: &stripes::flow::Flow,
    (tracers, t_end, dt): (usize, f64, f64),
) -> (
    PathsData,
    Vec<u8>,
    std::fs::File,
    stripes::export::table::Written,
) {
    let mut rec = Recorder::new(Cursor::new(Vec::new()), Compression::None).unwrap();
    let file = tempfile::tempfile().unwrap();
    let mut table = Table::new(file).unwrap();
    let release = stripes::paths::Release {
        species: species.to_vec(),
        ..release(tracers, t_end, dt)
    };
    let data = {
        let sinks: Vec<&mut (dyn SampleSink + Send)> = vec![&mut rec, &mut table];
        release
            .run(flow, 1 << 34, &Silent, &mut Tee(sinks))
            .unwrap()
    };
    let (out, _) = rec.finish(&data, "{}", "30:70").unwrap();
    let (file, written) = table.finish().unwrap();
    (data, out.into_inner(), file, written)
}

/// Every sample of the recording's `/tracers/<species>` channels, in the order written.
fn recorded(bytes: &[u8]) -> Vec<Row> {
    let mut rows = Vec::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        if !m.channel.topic.starts_with("/tracers/") {
            continue;
        }
        let schema = m.channel.schema.as_ref().unwrap();
        let pool = DescriptorPool::decode(&schema.data[..]).unwrap();
        let desc = pool.get_message_by_name(&schema.name).unwrap();
        let msg = DynamicMessage::decode(desc, &m.data[..]).unwrap();
        let get = |m: &DynamicMessage, k: &str| m.get_field_by_name(k).unwrap().into_owned();
        let t = get(&msg, "t").as_f64().unwrap();
        let species = get(&msg, "species").as_str().unwrap().to_string();
        for s in get(&msg, "tracers").as_list().unwrap() {
            let s = s.as_message().unwrap();
            let f = |k: &str| get(s, k).as_f64().unwrap();
            let phi = s.has_field_by_name("phi").then(|| f("phi"));
            let id = match get(s, "id") {
                Value::U32(v) => i64::from(v),
                v => panic!("id {v:?}"),
            };
            rows.push((species.clone(), id, t, [f("x"), f("y"), f("z")], phi));
        }
    }
    rows
}

/// Every row of the table, in file order, and the rows of each row group.
fn table_rows(file: std::fs::File) -> (Vec<Row>, Vec<i64>) {
    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata();
    let names: Vec<&str> = meta
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name())
        .collect();
    assert_eq!(names, ["species", "id", "t", "x", "y", "z", "phi"]);
    let groups = meta.row_groups().iter().map(|g| g.num_rows()).collect();
    let mut rows = Vec::new();
    for row in reader.get_row_iter(None).unwrap() {
        let row = row.unwrap();
        let cols: Vec<&Field> = row.get_column_iter().map(|(_, f)| f).collect();
        let d = |i: usize| match cols[i] {
            Field::Double(v) => *v,
            f => panic!("column {i}: {f:?}"),
        };
        let species = match cols[0] {
            Field::Str(s) => s.clone(),
            f => panic!("species: {f:?}"),
        };
        let id = match cols[1] {
            Field::Long(v) => *v,
            f => panic!("id: {f:?}"),
        };
        let phi = match cols[6] {
            Field::Double(v) => Some(*v),
            Field::Null => None,
            f => panic!("phi: {f:?}"),
        };
        rows.push((species, id, d(2), [d(3), d(4), d(5)], phi));
    }
    (rows, groups)
}

#[test]
fn the_table_holds_exactly_the_recordings_samples_a_row_group_per_block() {
    // 601 samples: three blocks of 256, the last one short.
    let (data, mcap, file, written) = both(&Species::ALL, &FLOW_30_70, (7, 6.0, 0.01));
    assert_eq!(data.samples, 601);
    let want = recorded(&mcap);
    let (rows, groups) = table_rows(file);
    assert_eq!(rows.len(), 3 * 7 * 601);
    assert_eq!(written.rows as usize, rows.len());
    assert_eq!(groups, [3 * 7 * 256, 3 * 7 * 256, 3 * 7 * 89]);
    assert_eq!(written.row_groups, 3);
    // The same numbers to the last bit, in the same order.
    assert_eq!(rows.len(), want.len());
    for (i, (r, w)) in rows.iter().zip(&want).enumerate() {
        assert_eq!(r, w, "row {i}");
    }
    // And they are the release's: time-major, species in the scene's order, ids in release
    // order, `t = k·dt`, `phi` the field at the sample, samples inside the cell.
    let wave = data.wave.unwrap();
    for (i, (sp, id, t, p, phi)) in rows.iter().enumerate() {
        let k = i / 21;
        assert_eq!(*t, k as f64 * 0.01);
        assert_eq!(sp, Species::ALL[(i / 7) % 3].name());
        assert_eq!(*id as usize, i % 7);
        assert_eq!(*phi, Some(wave.phi(p[1], p[2])));
        assert!(
            stripes::paths::in_cell(p, FLOW_30_70.width),
            "row {i}: {p:?}"
        );
    }
    // The first row of each tracer is its release point (to the rounding of the sampler's
    // interpolant at the start of its step).
    for (s, sp) in data.species.iter().enumerate() {
        for (id, &y0) in sp.starts.iter().enumerate() {
            let p = rows[s * 7 + id].3;
            let d = (p[0].abs(), (p[1] - y0).abs(), (p[2] - 0.5).abs());
            assert!(
                d.0 <= 1e-15 && d.1 <= 1e-15 && d.2 <= 1e-15,
                "{p:?} from {y0}"
            );
        }
    }
}

#[test]
fn without_a_wave_phi_is_null() {
    // A bulk-only release never builds the wave: the recording leaves `phi` out, the table
    // writes nulls.
    let (data, mcap, file, _) = both(&[Species::Bulk], &FLOW_30_70, (5, 1.0, 0.1));
    assert!(data.wave.is_none());
    let want = recorded(&mcap);
    let (rows, groups) = table_rows(file);
    assert_eq!(groups, [5 * 11]);
    assert_eq!(rows, want);
    assert!(rows.iter().all(|r| r.4.is_none()));
}

#[test]
fn the_size_bound_holds_and_the_table_is_compressed() {
    let (data, _, file, written) = both(&Species::ALL, &FLOW_30_70, (40, 6.0, 0.01));
    let bound = stripes::export::table::bytes_needed(3, 40, data.samples as u64).unwrap();
    let len = file.metadata().unwrap().len();
    assert_eq!(written.bytes, len);
    assert!(len <= bound, "{len} > {bound}");
    // Plain doubles alone would take 40 bytes a row (t, x, y, z, phi).
    let rows = 3 * 40 * data.samples as u64;
    assert!(
        len < rows * 40,
        "{len} bytes for {rows} rows: not compressed"
    );
}

#[test]
fn formats_are_checked_like_every_field_and_default_to_the_recording() {
    let scene = |formats: &str| {
        let paths = if formats.is_empty() {
            String::new()
        } else {
            format!(r#""formats": {formats}"#)
        };
        stripes::scenario::Scene::from_json(&format!(
            r#"{{"name":"x","flow":{{"lambda":1.5,"width":1.85,"mix":"30:70"}},"paths":{{{paths}}}}}"#
        ))
        .and_then(|s| s.validate().map(|_| s))
    };
    use stripes::export::Format;
    let d = scene("").unwrap();
    assert_eq!(d.paths.as_ref().unwrap().formats, [Format::Mcap]);
    // scene.json says what was taken.
    let run = serde_json::to_value(d.as_run()).unwrap();
    assert_eq!(run["paths"]["formats"], serde_json::json!(["mcap"]));
    let both = scene(r#"["parquet", "mcap"]"#).unwrap();
    assert_eq!(both.paths.unwrap().formats, [Format::Parquet, Format::Mcap]);
    assert!(scene("[]").unwrap().paths.unwrap().formats.is_empty());
    let e = scene(r#"["mcap", "vtkx"]"#).unwrap_err().to_string();
    assert!(
        e.contains("paths.formats[1]") && e.contains("vtkx") && e.contains("`parquet`"),
        "{e}"
    );
    let e = scene(r#"["parquet", "parquet"]"#).unwrap_err().to_string();
    assert!(
        e.contains("paths.formats[1]") && e.contains("\"parquet\"") && e.contains("repeat"),
        "{e}"
    );
}
