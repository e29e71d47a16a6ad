//! Recording 3-D paths to MCAP for external viewers (Foxglove, the `mcap` readers): JSON
//! messages with JSON schemas, one channel per species with every tracer at every sample time,
//! and a `foxglove.SceneUpdate` channel that draws the paths as line strips in a 3-D panel.
//!
//! Log times are `t̃ × 10⁹` nanoseconds from `t̃ = 0`: one unit of `t̃` (the rotation time `1/Ω`)
//! plays as one second. Messages are written in time order, with the crate's defaults (zstd
//! chunks, message and chunk indexes, summary, CRCs), and `finish()` is checked.

use super::palette::{END_LINE, HIGHLIGHT, RELEASE, phi_colour, unit_rgb};
use super::{Artefact, Block, Context, ExportError, Exported, Exporter};
use crate::paths::{PathsData, SpeciesPaths, human_bytes, thinned};
use crate::tracer::Species;
use rayon::prelude::*;
use serde::Serialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::io::Cursor;

/// Nanoseconds of log time per unit of `t̃`.
pub const NANOS_PER_TIME_UNIT: f64 = 1e9;

/// zstd level of the chunks.
const ZSTD_LEVEL: u32 = 1;

/// The schema name Foxglove recognises for 3-D scenes.
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";
/// The schema of the per-species sample messages.
pub const TRACER_SAMPLES: &str = "stripes.TracerSamples";

/// JSON schema of the per-species messages.
pub fn tracer_schema() -> serde_json::Value {
    json!({
        "title": TRACER_SAMPLES,
        "description": "Every tracer of one species at one sample time",
        "type": "object",
        "properties": {
            "t": {"type": "number", "description": "time t̃ in rotation units 1/Ω"},
            "species": {"type": "string", "enum": ["bulk", "small", "large"]},
            "tracers": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "id": {"type": "integer", "minimum": 0},
                        "x": {"type": "number", "description": "downslope, in units u*/Ω"},
                        "y": {"type": "number", "description": "cross-slope, 0 <= y <= W"},
                        "z": {"type": "number", "description": "normal to the slope, 0 <= z <= 1"},
                        "phi": {"type": "number", "description": "φ^s at the tracer; absent without a wave"}
                    },
                    "required": ["id", "x", "y", "z"]
                }
            }
        },
        "required": ["t", "species", "tracers"]
    })
}

fn time_schema(title: &str) -> serde_json::Value {
    json!({"type": "object", "title": title, "properties": {
        "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
    }, "required": ["sec", "nsec"]})
}

fn vec3_schema(title: &str) -> serde_json::Value {
    json!({"type": "object", "title": title, "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}
    }, "required": ["x", "y", "z"]})
}

fn color_schema() -> serde_json::Value {
    json!({"type": "object", "title": "foxglove.Color", "properties": {
        "r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}
    }, "required": ["r", "g", "b", "a"]})
}

/// JSON schema of `foxglove.SceneUpdate`, with the `LinePrimitive` spelled out; the other
/// primitive lists are emitted empty.
pub fn scene_update_schema() -> serde_json::Value {
    let pose = json!({"type": "object", "title": "foxglove.Pose", "properties": {
        "position": vec3_schema("foxglove.Vector3"),
        "orientation": {"type": "object", "title": "foxglove.Quaternion", "properties": {
            "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}
        }, "required": ["x", "y", "z", "w"]}
    }, "required": ["position", "orientation"]});
    let line = json!({
        "title": "foxglove.LinePrimitive",
        "type": "object",
        "properties": {
            "type": {"title": "foxglove.LineType", "oneOf": [
                {"title": "LINE_STRIP", "const": 0}, {"title": "LINE_LOOP", "const": 1}, {"title": "LINE_LIST", "const": 2}
            ]},
            "pose": pose,
            "thickness": {"type": "number"},
            "scale_invariant": {"type": "boolean"},
            "points": {"type": "array", "items": vec3_schema("foxglove.Point3")},
            "color": color_schema(),
            "colors": {"type": "array", "items": color_schema()},
            "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}
        },
        "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"]
    });
    // Foxglove's own schema parser needs `properties` on every object schema, also for the
    // primitive lists that stay empty here.
    let list = json!({"type": "array", "items": {"type": "object", "properties": {}}});
    json!({
        "title": SCENE_UPDATE,
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": {"type": "array", "items": {"title": "foxglove.SceneEntityDeletion", "type": "object", "properties": {
                "timestamp": time_schema("time"),
                "type": {"title": "foxglove.SceneEntityDeletionType", "oneOf": [{"title": "MATCHING_ID", "const": 0}, {"title": "ALL", "const": 1}]},
                "id": {"type": "string"}
            }, "required": ["timestamp", "type", "id"]}},
            "entities": {"type": "array", "items": {
                "title": "foxglove.SceneEntity",
                "type": "object",
                "properties": {
                    "timestamp": time_schema("time"),
                    "frame_id": {"type": "string"},
                    "id": {"type": "string"},
                    "lifetime": time_schema("duration"),
                    "frame_locked": {"type": "boolean"},
                    "metadata": {"type": "array", "items": {"title": "foxglove.KeyValuePair", "type": "object", "properties": {
                        "key": {"type": "string"}, "value": {"type": "string"}
                    }, "required": ["key", "value"]}},
                    "arrows": list, "cubes": list, "spheres": list, "cylinders": list,
                    "lines": {"type": "array", "items": line},
                    "triangles": list, "texts": list, "models": list
                },
                "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows",
                    "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"]
            }}
        },
        "required": ["deletions", "entities"]
    })
}

#[derive(Serialize)]
struct Tracer {
    id: usize,
    x: f64,
    y: f64,
    z: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    phi: Option<f64>,
}

#[derive(Serialize)]
struct Samples<'a> {
    t: f64,
    species: &'a str,
    tracers: &'a [Tracer],
}

fn color(c: [f64; 3], a: f64) -> serde_json::Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": a})
}

fn line(
    points: Vec<serde_json::Value>,
    colors: Vec<serde_json::Value>,
    c: [f64; 3],
    thickness: f64,
    y_offset: f64,
) -> serde_json::Value {
    json!({
        "type": 0,
        "pose": {"position": {"x": 0.0, "y": y_offset, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
        "thickness": thickness,
        "scale_invariant": false,
        "points": points,
        "color": color(c, 1.0),
        "colors": colors,
        "indices": []
    })
}

fn point(p: &[f64; 3]) -> serde_json::Value {
    json!({"x": p[0], "y": p[1], "z": p[2]})
}

/// Species side by side in the 3-D view: this far apart in `y`.
pub fn y_offset(data: &PathsData, index: usize) -> f64 {
    index as f64 * (data.width + 0.6)
}

/// The `foxglove.SceneUpdate` message: per species, every tracer's path as a line strip
/// (thinned to at most `max_points` points, coloured by depth), the five highlighted paths,
/// the release line and the line at the end time.
pub fn scene_update(data: &PathsData, max_points: usize) -> serde_json::Value {
    let entities: Vec<serde_json::Value> = data
        .species
        .iter()
        .enumerate()
        .flat_map(|(si, sp)| {
            let off = y_offset(data, si);
            let stride = data.samples.div_ceil(max_points.max(2)).max(1);
            let mut lines = Vec::new();
            for path in &sp.samples {
                let idx = thinned(path.len(), stride);
                let pts = idx.iter().map(|&k| point(&path[k])).collect();
                let cols = idx
                    .iter()
                    .map(|&k| color(unit_rgb(phi_colour(path[k][2])), 0.6))
                    .collect();
                lines.push(line(pts, cols, [0.5, 0.5, 0.5], 0.004, off));
            }
            for (h, &i) in data.highlighted(sp).iter().enumerate() {
                let path = &sp.samples[i];
                let pts = thinned(path.len(), stride.div_ceil(4))
                    .into_iter()
                    .map(|k| point(&path[k]))
                    .collect();
                lines.push(line(pts, vec![], unit_rgb(HIGHLIGHT[h]), 0.02, off));
            }
            let release = sp.starts.iter().map(|&y| point(&[0.0, y, 0.5])).collect();
            lines.push(line(release, vec![], unit_rgb(RELEASE), 0.02, off));
            let end = data.end_line(sp).iter().map(point).collect();
            let end_line = vec![line(end, vec![], unit_rgb(END_LINE), 0.02, off)];
            let entity = |id: String, lines: Vec<serde_json::Value>| {
                json!({
                    "timestamp": {"sec": 0, "nsec": 0},
                    "frame_id": "cell",
                    "id": id,
                    "lifetime": {"sec": 0, "nsec": 0},
                    "frame_locked": false,
                    "metadata": [
                        {"key": "species", "value": sp.species.name()},
                        {"key": "y_offset", "value": off.to_string()}
                    ],
                    "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
                    "lines": lines,
                    "triangles": [], "texts": [], "models": []
                })
            };
            let name = sp.species.name();
            [
                entity(format!("paths/{name}"), lines),
                entity(format!("paths/{name}/end-line"), end_line),
            ]
        })
        .collect();
    json!({"deletions": [], "entities": entities})
}

/// Key facts of the run, for the file's metadata record.
pub fn metadata(data: &PathsData, mix: &str) -> BTreeMap<String, String> {
    let mut m = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    put("lambda", data.lambda.to_string());
    put("width", data.width.to_string());
    put("mix", mix.to_string());
    put("small_fraction", data.small_fraction.to_string());
    if let Some(w) = &data.wave {
        put("y_a", w.xi_a.to_string());
        put("y_b", w.xi_b.to_string());
        put("y_c", w.xi_c.to_string());
        put("y_d", w.xi_d.to_string());
        put("psi_a", w.psi_a.to_string());
        put("psi_c", w.psi_c.to_string());
        put("phi_eye", w.phi_eye.to_string());
    }
    put("dt", data.dt.to_string());
    put("t_end", data.t_end.to_string());
    put("method", data.settings.method.name().to_string());
    put("rtol", data.settings.rtol.to_string());
    put(
        "time_scale",
        "log_time_ns = t * 1e9, with t in rotation units 1/Omega (one unit plays as one second)"
            .into(),
    );
    put(
        "x_units",
        "x in units u*/Omega, Lambda times the u* H/q of (7.3b)".into(),
    );
    put("frame", "x downslope, y cross-slope, z normal to the slope; species side by side in y (see each entity's y_offset)".into());
    m
}

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("writing MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("encoding a message: {0}")]
    Json(#[from] serde_json::Error),
}

/// What a recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Recording {
    pub bytes: u64,
    pub messages: u64,
    pub seconds: f64,
}

/// Writes the whole recording into memory and returns its bytes.
pub fn write_mcap(
    data: &PathsData,
    scene_json: &str,
    mix: &str,
) -> Result<(Vec<u8>, Recording), RecordError> {
    let start = std::time::Instant::now();
    // The crate's defaults (zstd, 1 MiB chunks, indexes, summary, CRCs) but zstd level 1, which
    // on these messages both compresses better and runs 35 % faster than the default (measured:
    // 1,000 tracers × 2,001 samples, 60.6 MiB in 2.0 s against 69.4 MiB in 2.7 s).
    let mut w = mcap::WriteOptions::new()
        .compression_level(ZSTD_LEVEL)
        .create(Cursor::new(Vec::new()))?;
    let no_meta = BTreeMap::new();
    let tracer_schema = w.add_schema(
        TRACER_SAMPLES,
        "jsonschema",
        tracer_schema().to_string().as_bytes(),
    )?;
    let scene_schema = w.add_schema(
        SCENE_UPDATE,
        "jsonschema",
        scene_update_schema().to_string().as_bytes(),
    )?;
    let scene_channel = w.add_channel(scene_schema, "/paths", "json", &no_meta)?;
    let channels: Vec<(u16, Species)> = data
        .species
        .iter()
        .map(|sp| {
            let mut m = BTreeMap::new();
            m.insert("species".to_string(), sp.species.name().to_string());
            w.add_channel(
                tracer_schema,
                &format!("/tracers/{}", sp.species.name()),
                "json",
                &m,
            )
            .map(|id| (id, sp.species))
        })
        .collect::<Result<_, _>>()?;
    let mut messages = 0u64;
    let scene = serde_json::to_vec(&scene_update(data, 200))?;
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: scene_channel,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        },
        &scene,
    )?;
    messages += 1;
    // Messages are encoded in parallel a batch of sample times at a time, then written in time
    // order.
    let encode = |k: usize, sp: &SpeciesPaths| -> Result<Vec<u8>, serde_json::Error> {
        let t = data.time(k);
        let tracers: Vec<Tracer> = sp
            .samples
            .iter()
            .enumerate()
            .filter_map(|(id, path)| {
                path.get(k).map(|p| Tracer {
                    id,
                    x: p[0],
                    y: p[1],
                    z: p[2],
                    phi: data.wave.as_ref().map(|w| w.phi(p[1], p[2])),
                })
            })
            .collect();
        serde_json::to_vec(&Samples {
            t,
            species: sp.species.name(),
            tracers: &tracers,
        })
    };
    let batch = 64;
    for first in (0..data.samples).step_by(batch) {
        let ks: Vec<usize> = (first..(first + batch).min(data.samples)).collect();
        let encoded: Vec<Vec<Vec<u8>>> = ks
            .par_iter()
            .map(|&k| {
                data.species
                    .iter()
                    .map(|sp| encode(k, sp))
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()?;
        for (&k, per_species) in ks.iter().zip(&encoded) {
            let log_time = (data.time(k) * NANOS_PER_TIME_UNIT).round() as u64;
            for (bytes, &(channel_id, _)) in per_species.iter().zip(&channels) {
                w.write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id,
                        sequence: k as u32,
                        log_time,
                        publish_time: log_time,
                    },
                    bytes,
                )?;
                messages += 1;
            }
        }
    }
    w.write_metadata(&mcap::records::Metadata {
        name: "stripes.wave".into(),
        metadata: metadata(data, mix),
    })?;
    w.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: "scene.json".into(),
        media_type: "application/json".into(),
        data: std::borrow::Cow::Borrowed(scene_json.as_bytes()),
    })?;
    w.finish()?;
    let bytes = w.into_inner().into_inner();
    let rec = Recording {
        bytes: bytes.len() as u64,
        messages,
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok((bytes, rec))
}

/// `paths.mcap` and `paths-summary.json`, with a line on what was recorded.
pub struct Mcap;

impl Exporter for Mcap {
    fn export(&self, block: &Block, ctx: &Context) -> Result<Exported, ExportError> {
        let Block::Paths(data) = block else {
            return Ok(Exported::default());
        };
        let scene_json = serde_json::to_string_pretty(ctx.scene)?;
        let (bytes, rec) = write_mcap(data, &scene_json, &ctx.scene.flow.mix)?;
        let failed = |sp: &SpeciesPaths| {
            sp.status
                .iter()
                .filter(|st| **st != crate::integrate::Status::Ok)
                .count()
        };
        let tracers: usize = data.species.iter().map(|s| s.samples.len()).sum();
        let all_failed: usize = data.species.iter().map(failed).sum();
        let per_species = data.species.first().map_or(0, |s| s.samples.len());
        let note = format!(
            "paths.mcap: {}, {} species × {per_species} tracers × {} samples ({tracers} tracers, {all_failed} failed); \
             integration {:.2} s, recording {:.2} s ({}/s)",
            human_bytes(rec.bytes),
            data.species.len(),
            data.samples,
            data.seconds,
            rec.seconds,
            human_bytes((rec.bytes as f64 / rec.seconds.max(1e-9)) as u64)
        );
        let summary = Artefact::json_pretty(
            "paths-summary.json",
            &json!({
                "recording": rec,
                "integration_seconds": data.seconds,
                "samples_per_tracer": data.samples,
                "dt": data.dt,
                "t_end": data.t_end,
                "species": data.species.iter().map(|s| json!({
                    "species": s.species,
                    "tracers": s.samples.len(),
                    "stats": s.stats,
                    "failed": failed(s),
                })).collect::<Vec<_>>(),
            }),
        )?;
        Ok(Exported {
            artefacts: vec![
                Artefact {
                    name: "paths.mcap".into(),
                    bytes,
                },
                summary,
            ],
            notes: std::iter::once(note)
                .chain(data.species.iter().filter(|s| s.end_line_capped).map(|s| {
                    format!(
                        "{}: the end-time line kept gaps over {} W after {} added tracers (the cap)",
                        s.species.name(),
                        crate::paths::END_LINE_GAP,
                        crate::paths::END_LINE_CAP
                    )
                }))
                .collect(),
        })
    }
}
