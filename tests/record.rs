//! MCAP recordings read back with the `mcap` crate, every message decoded from the protobuf
//! descriptor set embedded in the file (with `prost-reflect`, as Foxglove and the official
//! `mcap-protobuf-support` decoder do), and the paths, playback frames, mesh and lines they hold.

mod common;
use common::{FLOW_30_70, release};
use prost_reflect::{DescriptorPool, DynamicMessage, MessageDescriptor, Value};
use std::collections::HashMap;
use std::io::Cursor;
use stripes::export::mcap::{Compression, Recorder};
use stripes::observe::Silent;
use stripes::paths::PathsData;

const W: f64 = 1.85;

fn record(tracers: usize, t_end: f64, dt: f64, compression: Compression) -> (PathsData, Vec<u8>) {
    let mut rec = Recorder::new(Cursor::new(Vec::new()), compression).unwrap();
    let data = release(tracers, t_end, dt)
        .run(&FLOW_30_70, 1 << 34, &Silent, &mut rec)
        .unwrap();
    let (out, r) = rec.finish(&data, "{\"name\":\"t\"}", "30:70").unwrap();
    let bytes = out.into_inner();
    assert_eq!(r.bytes as usize, bytes.len());
    (data, bytes)
}

/// The message type a schema names, from the descriptor set the schema carries.
fn descriptor(schema: &mcap::Schema) -> MessageDescriptor {
    assert_eq!(schema.encoding, "protobuf", "{}", schema.name);
    let pool = DescriptorPool::decode(&schema.data[..])
        .unwrap_or_else(|e| panic!("{}: descriptor set does not decode: {e}", schema.name));
    pool.get_message_by_name(&schema.name)
        .unwrap_or_else(|| panic!("{}: not in its own descriptor set", schema.name))
}

/// The descriptor of `T`'s schema as the SDK derives it.
fn sdk_descriptor<T: foxglove::Encode>() -> MessageDescriptor {
    let schema = T::get_schema().unwrap();
    descriptor(&mcap::Schema {
        id: 1,
        name: schema.name.clone(),
        encoding: schema.encoding.clone(),
        data: std::borrow::Cow::Owned(schema.data.to_vec()),
    })
}

fn field<'a>(m: &'a DynamicMessage, name: &str) -> std::borrow::Cow<'a, Value> {
    assert!(
        prost_reflect::ReflectMessage::descriptor(m)
            .get_field_by_name(name)
            .is_some(),
        "{} has no field {name}",
        prost_reflect::ReflectMessage::descriptor(m).full_name()
    );
    m.get_field_by_name(name).unwrap()
}

fn list(m: &DynamicMessage, name: &str) -> Vec<Value> {
    field(m, name).as_list().unwrap().to_vec()
}

fn num(m: &DynamicMessage, name: &str) -> f64 {
    match &*field(m, name) {
        Value::F64(v) => *v,
        Value::U32(v) => *v as f64,
        Value::I32(v) => *v as f64,
        Value::I64(v) => *v as f64,
        Value::U64(v) => *v as f64,
        v => panic!("{name}: {v:?}"),
    }
}

fn msg(v: &Value) -> &DynamicMessage {
    v.as_message().unwrap()
}

fn xyz(p: &DynamicMessage) -> [f64; 3] {
    [num(p, "x"), num(p, "y"), num(p, "z")]
}

/// Point `i` of a `foxglove.PointCloud` as `(x, y, z)` and its alpha.
fn cloud_point(data: &[u8], i: usize) -> ([f32; 3], u8) {
    let p = &data[16 * i..16 * i + 16];
    let f = |o: usize| f32::from_le_bytes(p[o..o + 4].try_into().unwrap());
    ([f(0), f(4), f(8)], p[15])
}

#[test]
fn every_message_decodes_from_the_descriptors_in_the_file_and_holds_the_paths() {
    let (data, bytes) = record(12, 3.0, 0.05, Compression::None);
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let schemas: HashMap<String, String> = summary
        .schemas
        .values()
        .map(|s| (s.name.clone(), s.encoding.clone()))
        .collect();
    for name in [
        "foxglove.SceneUpdate",
        "foxglove.PointCloud",
        "tracersamples.TracerSamples",
        "linemeasures.LineMeasures",
    ] {
        assert_eq!(
            schemas.get(name).map(String::as_str),
            Some("protobuf"),
            "{name}"
        );
    }
    let mut topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    assert_eq!(
        topics,
        [
            "/line/bulk",
            "/line/large",
            "/line/small",
            "/playback/bulk",
            "/playback/large",
            "/playback/small",
            "/scene",
            "/tracers/bulk",
            "/tracers/large",
            "/tracers/small"
        ]
    );
    assert!(
        summary
            .channels
            .values()
            .all(|c| c.message_encoding == "protobuf")
    );
    let samples = data.samples;
    assert_eq!(samples, 61);
    let stats = summary.stats.expect("statistics");
    // one line message per species and mesh time
    let line_times: Vec<usize> = data.line.iter().map(|l| l.times.len()).collect();
    assert_eq!(line_times, [samples; 3], "61 samples are all mesh times");
    assert_eq!(stats.message_count, 3 + 9 * samples as u64);
    for (id, count) in &stats.channel_message_counts {
        let topic = &summary.channels[id].topic;
        // one scene message per species
        let want = if topic == "/scene" { 3 } else { samples as u64 };
        assert_eq!(*count, want, "{topic}");
    }
    let wave = data.wave.unwrap();
    let bulk_starts = &data.species[0].starts;
    let mut last = 0u64;
    let mut seen = 0;
    // The first tracer's playback position at each sample time, per species.
    let mut first_point: HashMap<String, Vec<[f32; 3]>> = HashMap::new();
    let mut tracer_positions: HashMap<(String, u64), Vec<[f64; 3]>> = HashMap::new();
    let mut scene_ids = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time >= last, "log times must not go back");
        last = m.log_time;
        let desc = descriptor(m.channel.schema.as_ref().unwrap());
        let v = DynamicMessage::decode(desc, &m.data[..]).unwrap();
        seen += 1;
        let topic = m.channel.topic.clone();
        if topic == "/scene" {
            assert_eq!(m.log_time, 0);
            let entities = list(&v, "entities");
            assert_eq!(entities.len(), 3);
            for e in &entities {
                scene_ids.push(field(msg(e), "id").as_str().unwrap().to_string());
            }
            for e in &entities {
                let e = msg(e);
                let id = field(e, "id").as_str().unwrap().to_string();
                let lines = list(e, "lines");
                if id.ends_with("end-line") {
                    // The end-time line, refined: neighbours at most 0.01 W apart in (ỹ, z̃).
                    assert_eq!(lines.len(), 1);
                    let pts = list(msg(&lines[0]), "points");
                    assert!(pts.len() >= 12, "{id}: {}", pts.len());
                    for p in pts.windows(2) {
                        let (a, b) = (xyz(msg(&p[0])), xyz(msg(&p[1])));
                        let d = (a[1] - b[1]).hypot(a[2] - b[2]);
                        assert!(d <= 0.01 * W + 1e-12, "{id}: a gap of {d}");
                    }
                } else if id.ends_with("surface") {
                    // An indexed triangle list over tracers × times, every index a vertex,
                    // every vertex coloured, and no face wider than the mesh allows.
                    let tri = list(e, "triangles");
                    assert_eq!(tri.len(), 1, "{id}");
                    let t = msg(&tri[0]);
                    let pts: Vec<[f64; 3]> =
                        list(t, "points").iter().map(|p| xyz(msg(p))).collect();
                    assert!(pts.len() >= 300, "{id}: {} points", pts.len());
                    assert_eq!(list(t, "colors").len(), pts.len());
                    let idx: Vec<usize> = list(t, "indices")
                        .iter()
                        .map(|i| i.as_u32().unwrap() as usize)
                        .collect();
                    assert!(!idx.is_empty() && idx.len().is_multiple_of(3));
                    assert!(idx.iter().all(|&i| i < pts.len()));
                    for f in idx.chunks(3) {
                        for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                            let (p, q) = (pts[a], pts[b]);
                            let d = (p[1] - q[1]).hypot(p[2] - q[2]);
                            // a diagonal of a face between rows at most 0.02 W apart and one
                            // time step of the mesh
                            assert!(d < 0.2 * W, "{id}: an edge of {d}");
                        }
                    }
                } else {
                    // the highlighted paths (each once) and the release line
                    let species = id.trim_start_matches("paths/");
                    let sp = data
                        .species
                        .iter()
                        .find(|s| s.species.name() == species)
                        .unwrap();
                    assert_eq!(lines.len(), sp.highlight_paths.len() + 1, "{id}");
                    for l in &lines {
                        assert_eq!(field(msg(l), "type").as_enum_number(), Some(0));
                        assert!(!list(msg(l), "points").is_empty());
                    }
                }
            }
            continue;
        }
        let species = topic.rsplit('/').next().unwrap().to_string();
        if topic.starts_with("/line/") {
            // The line's measures at this time, as the library computed them.
            let s = data
                .line
                .iter()
                .position(|l| l.species.name() == species)
                .unwrap();
            let l = &data.line[s];
            let t = num(&v, "t");
            assert_eq!(m.log_time, (t * 1e9).round() as u64);
            let at = l.times.iter().find(|x| x.t == t).expect("a mesh time");
            assert_eq!(num(&v, "length_2d"), at.length_2d);
            assert_eq!(num(&v, "x_std"), at.x_std);
            assert_eq!(num(&v, "layers") as usize, at.layers);
            assert_eq!(num(&v, "unresolved") as usize, at.unresolved);
            assert_eq!(num(&v, "ballistic_limit"), l.ballistic_limit.unwrap());
            continue;
        }
        if topic.starts_with("/playback/") {
            assert_eq!(num(&v, "point_stride"), 16.0);
            let names: Vec<String> = list(&v, "fields")
                .iter()
                .map(|f| field(msg(f), "name").as_str().unwrap().to_string())
                .collect();
            assert_eq!(names, ["x", "y", "z", "red", "green", "blue", "alpha"]);
            let cloud = field(&v, "data").as_bytes().unwrap().to_vec();
            assert_eq!(cloud.len() % 16, 0);
            let n = cloud.len() / 16;
            // every tracer now, then at most three trail points each
            assert!((12..=12 * 4).contains(&n), "{topic}: {n} points");
            assert_eq!(cloud_point(&cloud, 0).1, 255);
            let stamp = msg(&field(&v, "timestamp")).clone();
            // google.protobuf.Timestamp, as the SDK writes it
            let ns = num(&stamp, "seconds") as u64 * 1_000_000_000 + num(&stamp, "nanos") as u64;
            assert_eq!(ns, m.log_time);
            first_point
                .entry(species.clone())
                .or_default()
                .push(cloud_point(&cloud, 0).0);
            continue;
        }
        assert!(topic.starts_with("/tracers/"), "{topic}");
        let t = num(&v, "t");
        assert_eq!(m.log_time, (t * 1e9).round() as u64);
        assert_eq!(field(&v, "species").as_str().unwrap(), species);
        let tracers = list(&v, "tracers");
        assert_eq!(tracers.len(), 12);
        let mut here = Vec::new();
        for tr in &tracers {
            let tr = msg(tr);
            let [x, y, z] = xyz(tr);
            assert!(
                (0.0..=W).contains(&y) && (0.0..=1.0).contains(&z) && x >= 0.0,
                "{species} at t={t}: ({x},{y},{z})"
            );
            assert_eq!(num(tr, "phi"), wave.phi(y, z));
            if species == "bulk" {
                let y0 = bulk_starts[num(tr, "id") as usize];
                let drift = wave.cell.psi(y, z) - wave.cell.psi_mid(y0);
                assert!(
                    drift.abs() < 1e-9,
                    "bulk tracer off its streamline by {drift:e} at t={t}"
                );
            }
            here.push([x, y, z]);
        }
        tracer_positions.insert((species, m.log_time), here);
    }
    assert_eq!(seen, stats.message_count);
    scene_ids.sort();
    let mut want: Vec<String> = ["bulk", "small", "large"]
        .iter()
        .flat_map(|s| {
            [
                format!("paths/{s}"),
                format!("paths/{s}/end-line"),
                format!("paths/{s}/surface"),
            ]
        })
        .collect();
    want.sort();
    assert_eq!(scene_ids, want);
    // Playback shows where the samples say the tracers are, and it moves.
    for (species, pts) in &first_point {
        assert_eq!(pts.len(), samples);
        for (k, p) in pts.iter().enumerate() {
            let ns = (k as f64 * data.dt * 1e9).round() as u64;
            let want = tracer_positions[&(species.clone(), ns)][0];
            for c in 0..3 {
                assert!((p[c] as f64 - want[c]).abs() < 1e-6, "{species} frame {k}");
            }
        }
        let moved = pts.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(moved >= samples - 2, "{species}: still frames");
    }
    // The metadata record and the scene attachment.
    assert_eq!(summary.metadata_indexes.len(), 1);
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(meta.name, "stripes.wave");
    assert_eq!(meta.metadata["xi_a"].parse::<f64>().unwrap(), wave.xi_a);
    assert_eq!(
        meta.metadata["phi_eye"].parse::<f64>().unwrap(),
        wave.phi_eye
    );
    assert!(meta.metadata["time_scale"].contains("Unix epoch"));
    assert_eq!(summary.attachment_indexes.len(), 1);
    let att = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(
        (att.name.as_str(), att.media_type.as_str()),
        ("scene.json", "application/json")
    );
    assert_eq!(&att.data[..], b"{\"name\":\"t\"}");
}

#[test]
fn compressed_recordings_hold_the_same_messages() {
    let (_, plain) = record(6, 1.0, 0.1, Compression::None);
    for c in [Compression::Zstd, Compression::Lz4] {
        let (_, packed) = record(6, 1.0, 0.1, c);
        let read = |b: &[u8]| -> Vec<(String, u64, Vec<u8>)> {
            mcap::MessageStream::new(b)
                .unwrap()
                .map(|m| {
                    let m = m.unwrap();
                    (m.channel.topic.clone(), m.log_time, m.data.to_vec())
                })
                .collect()
        };
        assert_eq!(read(&plain), read(&packed), "{c:?}");
    }
}

/// The samples are written by hand for speed; decoded with the schema the SDK derives, they must
/// be the message the SDK's own encoder writes, for every case: a wave or none, tracers that
/// stopped early, ids past one varint byte.
#[test]
fn hand_encoded_samples_decode_as_the_sdk_encoded_message() {
    use foxglove::Encode;
    use stripes::export::mcap::{TracerSamples, encode_samples, samples_message};
    use stripes::tracer::Species;
    let desc = sdk_descriptor::<TracerSamples>();
    let wave = stripes::wave::Wave::solve(1.5, W, 0.7).unwrap();
    let mut rng = common::Rng(0x9e37_79b9_7f4a_7c15);
    let rows: Vec<Vec<[f64; 3]>> = (0..300)
        .map(|i| {
            let len = if i % 7 == 3 { 2 } else { 5 };
            (0..len)
                .map(|_| [rng.range(0.0, 30.0), rng.range(0.0, W), rng.range(0.0, 1.0)])
                .collect()
        })
        .collect();
    let block = stripes::paths::ByTime::from_rows(0, &rows);
    for (k, wave) in [(0, Some(&wave)), (4, Some(&wave)), (4, None)] {
        for sp in Species::ALL {
            let ours = encode_samples(&block, k, 0.05, sp, wave);
            let msg = samples_message(&block, k, 0.05, sp, wave);
            let mut sdk = Vec::new();
            msg.encode(&mut sdk).unwrap();
            let a = DynamicMessage::decode(desc.clone(), &ours[..]).unwrap();
            let b = DynamicMessage::decode(desc.clone(), &sdk[..]).unwrap();
            assert_eq!(a, b, "{sp:?} k={k} wave={}", wave.is_some());
            assert_eq!(
                list(&a, "tracers").len(),
                if k == 0 { 300 } else { 300 - 43 }
            );
        }
    }
}

/// Rows of random samples, one per tracer, some of them stopped early (a failed run), with
/// ids past one varint byte.
fn ragged_rows(n: usize, len: usize) -> Vec<Vec<[f64; 3]>> {
    let mut rng = common::Rng(0x2545_f491_4f6c_dd1d);
    (0..n)
        .map(|i| {
            let len = if i % 7 == 3 { len / 3 } else { len };
            (0..len)
                .map(|_| [rng.range(0.0, 30.0), rng.range(0.0, W), rng.range(0.0, 1.0)])
                .collect()
        })
        .collect()
}

/// The block by time holds exactly the rows' samples: each tracer at each time it reached, in
/// release order, and nothing where a run stopped or before the block.
#[test]
fn a_block_by_time_holds_each_row_s_samples() {
    let rows = ragged_rows(300, 40);
    let base = 1000;
    let block = stripes::paths::ByTime::from_rows(base, &rows);
    assert_eq!(
        (block.tracers(), block.times(), block.base()),
        (300, 40, base)
    );
    for k in base - 2..base + 42 {
        let want: Vec<(usize, [f64; 3])> = rows
            .iter()
            .enumerate()
            .filter_map(|(i, r)| k.checked_sub(base).and_then(|j| r.get(j)).map(|p| (i, *p)))
            .collect();
        let got: Vec<(usize, [f64; 3])> = block.at(k).map(|(i, p)| (i, *p)).collect();
        assert_eq!(got, want, "k = {k}");
        assert_eq!(block.count_at(k), want.len(), "k = {k}");
        for (i, r) in rows.iter().enumerate() {
            let row = k.checked_sub(base).and_then(|j| r.get(j));
            assert_eq!(block.get(i, k), row, "tracer {i}, k = {k}");
        }
    }
}

/// The playback clouds are written by hand for speed: they must be the bytes the SDK writes for
/// the cloud built with its types, with and without the trail, where runs stopped early and
/// where every tracer has stopped (no points: the SDK leaves the field out, and so must they,
/// or a recording grows past the SDK's and its counted size); and the points are every tracer
/// that reaches `k`, then each trail point behind it.
#[test]
fn hand_encoded_clouds_decode_as_the_sdk_encoded_message() {
    use foxglove::Encode;
    use foxglove::messages::PointCloud;
    use stripes::export::mcap::playback::{TRAIL_POINTS, cloud, encode_cloud};
    let desc = sdk_descriptor::<PointCloud>();
    let rows = ragged_rows(300, 40);
    let base = 64;
    let block = stripes::paths::ByTime::from_rows(base, &rows);
    let stride = 4;
    for k in [base, base + 5, base + 13, base + 20, base + 39, base + 45] {
        for s in 0..2 {
            let ns = k as u64 * 1_000_000;
            let ours = encode_cloud(&block, s, k, ns, (stride, W)).unwrap();
            let mut sdk = Vec::new();
            cloud(&block, s, k, ns, (stride, W))
                .encode(&mut sdk)
                .unwrap();
            assert_eq!(ours, sdk, "k = {k}, species {s}");
            let a = DynamicMessage::decode(desc.clone(), &ours[..]).unwrap();
            let b = DynamicMessage::decode(desc.clone(), &sdk[..]).unwrap();
            assert_eq!(a, b, "k = {k}, species {s}");
            // The points themselves, from the rows.
            let data = field(&a, "data").as_bytes().unwrap().to_vec();
            let j = k - base;
            let reach: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].len() > j).collect();
            let trail = (1..=TRAIL_POINTS).take_while(|t| t * stride <= j).count();
            assert_eq!(data.len(), 16 * reach.len() * (1 + trail), "k = {k}");
            let xyz = |n: usize| -> [f32; 3] {
                std::array::from_fn(|c| {
                    f32::from_le_bytes(data[16 * n + 4 * c..16 * n + 4 * c + 4].try_into().unwrap())
                })
            };
            for level in 0..=trail {
                for (n, &i) in reach.iter().enumerate() {
                    let p = rows[i][j - level * stride];
                    let want = [p[0] as f32, p[1] as f32, p[2] as f32];
                    assert_eq!(xyz(level * reach.len() + n), want, "k = {k}, trail {level}");
                }
            }
        }
    }
}

/// A release of `species` recorded with `compression`, and its size bound counted once its
/// scene messages are encoded, as the recorder counts it before streaming.
fn sized(
    species: &[stripes::tracer::Species],
    (tracers, t_end, dt): (usize, f64, f64),
    compression: Compression,
    disk_free: Option<u64>,
) -> Result<(u64, u64), stripes::paths::ReleaseError> {
    use foxglove::Encode;
    let mut rec = Recorder::new(Cursor::new(Vec::new()), compression)
        .unwrap()
        .with_disk_free(disk_free);
    let release = stripes::paths::Release {
        species: species.to_vec(),
        ..release(tracers, t_end, dt)
    };
    let data = release.run(&FLOW_30_70, 1 << 34, &Silent, &mut rec)?;
    let scene: Vec<Vec<u8>> = stripes::export::mcap::scene_updates(&data)
        .iter()
        .map(|u| {
            let mut b = Vec::new();
            u.encode(&mut b).unwrap();
            b
        })
        .collect();
    let scene_bytes = scene.iter().map(|b| b.len() as u64).sum();
    let bound = data.file_needed(scene_bytes, scene.len() as u64).unwrap();
    let (out, r) = rec.finish(&data, "{\"name\":\"t\"}", "30:70").unwrap();
    assert_eq!(r.bytes, out.into_inner().len() as u64);
    Ok((bound, r.bytes))
}

/// The disk a recording is checked against is an upper bound on what it writes, and a close
/// one: within 5 % uncompressed (the layouts are counted, not averaged), within 1.6× compressed
/// (zstd took a third off the 150-tracer case, 1.55×, once the playback clouds came at a
/// display's rate; 1.47× when every sample had one),
/// for one tracer with many samples (where the per-message costs dominate), a few tracers (where
/// the fixed parts do), many tracers, and a bulk-only release without `φ^s`.
#[test]
fn the_recording_size_bound_holds_and_stays_close() {
    use stripes::tracer::Species::{Bulk, Large, Small};
    let all = [Bulk, Small, Large];
    let cases: [(&[_], (usize, f64, f64), Compression); 6] = [
        (&[Small], (1, 50.0, 0.01), Compression::None),
        (&all, (8, 2.0, 0.1), Compression::None),
        (&all, (150, 2.0, 0.01), Compression::None),
        (&[Bulk], (40, 5.0, 0.01), Compression::None),
        (&all, (150, 2.0, 0.01), Compression::Zstd),
        (&[Small, Large], (300, 1.0, 0.01), Compression::Lz4),
    ];
    for (species, size, c) in cases {
        let (bound, real) = sized(species, size, c, None).unwrap();
        let ratio = bound as f64 / real as f64;
        let most = if c == Compression::None { 1.05 } else { 1.6 };
        assert!(
            (1.0..=most).contains(&ratio),
            "{species:?} {size:?} {c:?}: bound {bound} for {real} bytes ({ratio:.3}×)"
        );
    }
}

/// A disk too small for the refined surface and the stream is found before the stream starts,
/// with the size and the surface's share; one just large enough takes the recording.
#[test]
fn a_recording_that_does_not_fit_is_refused_once_its_surface_is_known() {
    use stripes::tracer::Species::Small;
    let size = (20, 2.0, 0.1);
    let (bound, real) = sized(&[Small], size, Compression::None, None).unwrap();
    let e = sized(&[Small], size, Compression::None, Some(real / 2)).unwrap_err();
    let text = format!("{e:#}");
    let chain: Vec<String> =
        std::iter::successors(Some(&e as &dyn std::error::Error), |e| e.source())
            .map(|e| e.to_string())
            .collect();
    let all = chain.join(": ");
    assert!(
        all.contains("paths.dt") && all.contains("of it the surface") && all.contains("free"),
        "{text} / {all}"
    );
    assert!(sized(&[Small], size, Compression::None, Some(bound)).is_ok());
}

/// Playback clouds come at most `MAX_FRAME_RATE` a second of log time (a display's rate), and
/// at the last sample, while the samples keep every sample time: at `dt = 0.01` a cloud every
/// second sample. Each cloud's tracers are the samples at its own time.
#[test]
fn playback_clouds_come_at_a_display_s_rate_and_hold_the_samples_of_their_time() {
    use stripes::export::mcap::playback::{MAX_FRAME_RATE, frame_count, frame_stride, is_frame};
    assert_eq!(frame_stride(0.01), 2);
    assert_eq!(frame_stride(0.02), 1);
    assert_eq!(frame_stride(1.0 / MAX_FRAME_RATE), 1);
    assert_eq!(frame_stride(0.001), 17);
    assert_eq!(frame_count(26, 2), 14);
    assert_eq!(frame_count(25, 2), 13);
    assert_eq!(frame_count(1, 5), 1);
    let (data, bytes) = record(4, 0.25, 0.01, Compression::None);
    let samples = data.samples;
    assert_eq!(samples, 26);
    // Tracer 0's sample and cloud point by species and log time.
    let mut sample: HashMap<(String, u64), [f32; 3]> = HashMap::new();
    let mut clouds: HashMap<String, Vec<(u64, [f32; 3])>> = HashMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let desc = descriptor(m.channel.schema.as_ref().unwrap());
        let v = DynamicMessage::decode(desc, &m.data[..]).unwrap();
        let topic = m.channel.topic.clone();
        if let Some(s) = topic.strip_prefix("/playback/") {
            let cloud = field(&v, "data").as_bytes().unwrap().to_vec();
            clouds
                .entry(s.to_string())
                .or_default()
                .push((m.log_time, cloud_point(&cloud, 0).0));
        } else if let Some(s) = topic.strip_prefix("/tracers/") {
            let first = list(&v, "tracers")
                .iter()
                .map(|t| msg(t).clone())
                .find(|t| num(t, "id") == 0.0)
                .expect("tracer 0");
            sample.insert((s.to_string(), m.log_time), xyz(&first).map(|c| c as f32));
        }
    }
    let want: Vec<u64> = (0..samples)
        .filter(|&k| is_frame(k, 2, samples - 1))
        .map(|k| stripes::export::mcap::log_time(k as f64 * 0.01))
        .collect();
    assert_eq!(want.len(), 14);
    assert_eq!(clouds.len(), 3);
    for (s, frames) in &clouds {
        let times: Vec<u64> = frames.iter().map(|f| f.0).collect();
        assert_eq!(times, want, "{s}");
        for (t, p) in frames {
            assert_eq!(Some(p), sample.get(&(s.clone(), *t)), "{s} at {t}");
        }
    }
    assert_eq!(sample.len(), 3 * samples);
}
