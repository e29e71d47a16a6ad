//! MCAP recordings read back with the `mcap` crate, and the sampled paths they hold.

mod common;
use common::{FLOW_30_70, release};
use std::collections::HashMap;
use stripes::export::mcap::write_mcap;
use stripes::observe::Silent;

const W: f64 = 1.85;

/// Every key a schema object lists as required is present in the value, recursively through
/// object properties and array items.
fn check_required(schema: &serde_json::Value, value: &serde_json::Value, at: &str) {
    if let Some(req) = schema.get("required").and_then(|r| r.as_array()) {
        for k in req {
            let k = k.as_str().unwrap();
            assert!(value.get(k).is_some(), "{at}: missing required field {k}");
        }
    }
    if let (Some(props), Some(obj)) = (
        schema.get("properties").and_then(|p| p.as_object()),
        value.as_object(),
    ) {
        for (k, sub) in props {
            if let Some(v) = obj.get(k) {
                check_required(sub, v, &format!("{at}.{k}"));
            }
        }
    }
    if let (Some(items), Some(arr)) = (schema.get("items"), value.as_array()) {
        for (i, v) in arr.iter().enumerate() {
            check_required(items, v, &format!("{at}[{i}]"));
        }
    }
}

/// Foxglove Studio's own JSON-Schema parser drops a channel whose schema has an object without
/// `properties` (even an array's item object that stays empty) or a `type` that is not one
/// string (`["number", "null"]`). Every message must also leave absent fields out, not `null`.
fn check_foxglove_rules(schema: &serde_json::Value, at: &str) {
    if let Some(t) = schema.get("type") {
        assert!(t.is_string(), "{at}: type {t} is not one string");
        if t == "object" {
            assert!(
                schema.get("properties").is_some_and(|p| p.is_object()),
                "{at}: an object schema without properties"
            );
        }
    }
    if let Some(props) = schema.get("properties").and_then(|p| p.as_object()) {
        for (k, sub) in props {
            check_foxglove_rules(sub, &format!("{at}.{k}"));
        }
    }
    if let Some(items) = schema.get("items") {
        check_foxglove_rules(items, &format!("{at}[]"));
    }
}

fn no_nulls(v: &serde_json::Value, at: &str) {
    match v {
        serde_json::Value::Null => panic!("{at}: null (leave the field out instead)"),
        serde_json::Value::Array(a) => a.iter().for_each(|x| no_nulls(x, at)),
        serde_json::Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| no_nulls(x, &format!("{at}.{k}"))),
        _ => {}
    }
}

#[test]
fn the_recording_reads_back_with_its_schemas_channels_and_messages() {
    let data = release(12, 3.0, 0.05)
        .run(&FLOW_30_70, 1 << 34, &Silent)
        .unwrap();
    let (bytes, rec) = write_mcap(&data, "{\"name\":\"t\"}", "30:70").unwrap();
    assert_eq!(rec.bytes as usize, bytes.len());
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let schemas: HashMap<String, String> = summary
        .schemas
        .values()
        .map(|s| (s.name.clone(), s.encoding.clone()))
        .collect();
    assert_eq!(
        schemas.get("foxglove.SceneUpdate").map(String::as_str),
        Some("jsonschema")
    );
    assert_eq!(
        schemas.get("stripes.TracerSamples").map(String::as_str),
        Some("jsonschema")
    );
    let mut topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    assert_eq!(
        topics,
        [
            "/paths",
            "/tracers/bulk",
            "/tracers/large",
            "/tracers/small"
        ]
    );
    assert!(
        summary
            .channels
            .values()
            .all(|c| c.message_encoding == "json")
    );
    let samples = data.samples;
    assert_eq!(samples, 61);
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, 1 + 3 * samples as u64);
    assert!(!summary.chunk_indexes.is_empty(), "chunked, with indexes");
    for (id, count) in &stats.channel_message_counts {
        let topic = &summary.channels[id].topic;
        assert_eq!(
            *count,
            if topic == "/paths" { 1 } else { samples as u64 },
            "{topic}"
        );
    }
    // Messages: time order, valid JSON with every required field, samples inside the cell, bulk
    // tracers on their streamlines.
    let wave = data.wave.unwrap();
    let bulk_starts = &data.species[0].starts;
    let mut last = 0u64;
    let mut seen = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time >= last, "log times must not go back");
        last = m.log_time;
        let schema: serde_json::Value =
            serde_json::from_slice(&m.channel.schema.as_ref().unwrap().data).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        check_required(&schema, &v, &m.channel.topic);
        check_foxglove_rules(&schema, &m.channel.topic);
        no_nulls(&v, &m.channel.topic);
        seen += 1;
        if m.channel.topic == "/paths" {
            let entities = v["entities"].as_array().unwrap();
            assert_eq!(entities.len(), 6);
            for e in entities {
                let lines = e["lines"].as_array().unwrap();
                assert!(
                    lines
                        .iter()
                        .all(|l| l["type"] == 0 && !l["points"].as_array().unwrap().is_empty())
                );
                let id = e["id"].as_str().unwrap();
                if id.ends_with("end-line") {
                    // The end-time line, refined: neighbours at most 0.01 W apart in (ỹ, z̃).
                    assert_eq!(lines.len(), 1);
                    let pts = lines[0]["points"].as_array().unwrap();
                    assert!(pts.len() >= 12, "{id}: {}", pts.len());
                    for p in pts.windows(2) {
                        let d = (p[0]["y"].as_f64().unwrap() - p[1]["y"].as_f64().unwrap())
                            .hypot(p[0]["z"].as_f64().unwrap() - p[1]["z"].as_f64().unwrap());
                        assert!(d <= 0.01 * W + 1e-12, "{id}: a gap of {d}");
                    }
                } else {
                    // every tracer, five highlighted paths and the release line
                    assert_eq!(lines.len(), 12 + 5 + 1, "{id}");
                }
            }
            continue;
        }
        let t = v["t"].as_f64().unwrap();
        assert_eq!(m.log_time, (t * 1e9).round() as u64);
        let species = v["species"].as_str().unwrap();
        assert_eq!(m.channel.topic, format!("/tracers/{species}"));
        let tracers = v["tracers"].as_array().unwrap();
        assert_eq!(tracers.len(), 12);
        for tr in tracers {
            let (x, y, z) = (
                tr["x"].as_f64().unwrap(),
                tr["y"].as_f64().unwrap(),
                tr["z"].as_f64().unwrap(),
            );
            assert!(
                (0.0..=W).contains(&y) && (0.0..=1.0).contains(&z) && x >= 0.0,
                "{species} at t={t}: ({x},{y},{z})"
            );
            let phi = tr["phi"].as_f64().unwrap();
            assert_eq!(phi, wave.phi(y, z));
            if species == "bulk" {
                let y0 = bulk_starts[tr["id"].as_u64().unwrap() as usize];
                let drift = wave.cell.psi(y, z) - wave.cell.psi_mid(y0);
                assert!(
                    drift.abs() < 1e-9,
                    "bulk tracer off its streamline by {drift:e} at t={t}"
                );
            }
        }
    }
    assert_eq!(seen, stats.message_count);
    // The metadata record and the scene attachment.
    assert_eq!(summary.metadata_indexes.len(), 1);
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(meta.name, "stripes.wave");
    assert_eq!(meta.metadata["y_a"].parse::<f64>().unwrap(), wave.xi_a);
    assert_eq!(
        meta.metadata["phi_eye"].parse::<f64>().unwrap(),
        wave.phi_eye
    );
    assert!(meta.metadata["time_scale"].contains("1e9"));
    assert_eq!(summary.attachment_indexes.len(), 1);
    let att = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(
        (att.name.as_str(), att.media_type.as_str()),
        ("scene.json", "application/json")
    );
    assert_eq!(&att.data[..], b"{\"name\":\"t\"}");
}
