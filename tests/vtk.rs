//! The VTK series read back: each `.vtp`'s XML header parsed with roxmltree and its raw
//! appended arrays decoded by their offsets, against the samples the stream handed out (kept
//! by a sink of the test's own), the surface and the lines of the release.

mod common;
use common::{FLOW_30_70, release};
use std::collections::HashMap;
use stripes::export::vtk::Series;
use stripes::observe::Silent;
use stripes::paths::{Frames, PathsData, SampleSink, SinkError, Tee};
use stripes::tracer::Species;

/// Every sample handed to the sinks: `(k, species, id) -> (x, y, z)`.
#[derive(Default)]
struct Keep(HashMap<(usize, usize, usize), [f64; 3]>);

impl SampleSink for Keep {
    fn begin(&mut self, _: &PathsData) -> Result<(), SinkError> {
        Ok(())
    }
    fn frames(&mut self, f: &Frames) -> Result<(), SinkError> {
        for k in f.k0..f.k0 + f.len {
            for (s, block) in f.blocks.iter().enumerate() {
                for (id, p) in block.at(k) {
                    self.0.insert((k, s, id), *p);
                }
            }
        }
        Ok(())
    }
}

/// A `.vtp`'s piece attributes and its arrays by name, decoded.
struct Vtp {
    piece: HashMap<String, usize>,
    arrays: HashMap<String, (String, usize, Vec<f64>)>,
}

fn read_vtp(path: &std::path::Path) -> Vtp {
    let bytes = std::fs::read(path).unwrap();
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("raw appended data");
    let underscore = at + bytes[at..].iter().position(|&b| b == b'_').unwrap();
    let data = &bytes[underscore + 1..];
    assert!(bytes.ends_with(b"</AppendedData>\n</VTKFile>\n"));
    // The header is XML up to the appended data; closed here so that it parses on its own.
    let head = String::from_utf8(bytes[..at].to_vec()).unwrap() + "</VTKFile>";
    let doc = roxmltree::Document::parse(&head).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("type"), Some("PolyData"));
    assert_eq!(root.attribute("header_type"), Some("UInt64"));
    assert_eq!(root.attribute("byte_order"), Some("LittleEndian"));
    let piece = root
        .descendants()
        .find(|n| n.has_tag_name("Piece"))
        .unwrap();
    let piece_attrs = piece
        .attributes()
        .map(|a| (a.name().to_string(), a.value().parse().unwrap()))
        .collect();
    let mut arrays = HashMap::new();
    for a in root.descendants().filter(|n| n.has_tag_name("DataArray")) {
        let off: usize = a.attribute("offset").unwrap().parse().unwrap();
        let len = u64::from_le_bytes(data[off..off + 8].try_into().unwrap()) as usize;
        let raw = &data[off + 8..off + 8 + len];
        let ty = a.attribute("type").unwrap().to_string();
        let values: Vec<f64> = match ty.as_str() {
            "Float64" => raw
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect(),
            "Float32" => raw
                .chunks_exact(4)
                .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap())))
                .collect(),
            "Int64" => raw
                .chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
                .collect(),
            "Int32" => raw
                .chunks_exact(4)
                .map(|c| i32::from_le_bytes(c.try_into().unwrap()) as f64)
                .collect(),
            t => panic!("{t}"),
        };
        let components = a.attribute("NumberOfComponents").unwrap().parse().unwrap();
        let parent = a.parent_element().unwrap().tag_name().name().to_string();
        let key = format!("{parent}/{}", a.attribute("Name").unwrap());
        arrays.insert(key, (ty, components, values));
    }
    Vtp {
        piece: piece_attrs,
        arrays,
    }
}

#[test]
fn every_dataset_holds_the_streamed_samples_and_the_collection_lists_them() {
    let d = tempfile::tempdir().unwrap();
    let mut keep = Keep::default();
    let mut series = Series::new(d.path(), 7).unwrap();
    // 301 samples: sample times 0, 7, ..., 294 and the last, 300, across two blocks.
    let data = {
        let sinks: Vec<&mut (dyn SampleSink + Send)> = vec![&mut keep, &mut series];
        release(6, 3.0, 0.01)
            .run(&FLOW_30_70, 1 << 34, &Silent, &mut Tee(sinks))
            .unwrap()
    };
    let written = series.finish().unwrap();
    let ks: Vec<usize> = (0..301).step_by(7).chain([300]).collect();
    assert_eq!(written.times as usize, ks.len());
    assert_eq!(written.files as usize, ks.len() + 6 + 1);
    let wave = data.wave.unwrap();
    for &k in &ks {
        let v = read_vtp(&d.path().join(format!("vtk/tracers-{k:06}.vtp")));
        assert_eq!(v.piece["NumberOfPoints"], 18);
        assert_eq!(v.piece["NumberOfVerts"], 18);
        let pts = &v.arrays["Points/Points"];
        assert_eq!((pts.0.as_str(), pts.1), ("Float64", 3));
        let sp = &v.arrays["PointData/species"].2;
        let id = &v.arrays["PointData/id"].2;
        let time = &v.arrays["PointData/time"].2;
        let phi = &v.arrays["PointData/phi"].2;
        assert_eq!(
            v.arrays["Verts/connectivity"].2,
            (0..18).map(f64::from).collect::<Vec<_>>()
        );
        assert_eq!(
            v.arrays["Verts/offsets"].2,
            (1..=18).map(f64::from).collect::<Vec<_>>()
        );
        for j in 0..18 {
            let p = [pts.2[3 * j], pts.2[3 * j + 1], pts.2[3 * j + 2]];
            let (s, i) = (sp[j] as usize, id[j] as usize);
            assert_eq!(
                (s, i),
                (j / 6, j % 6),
                "species in the scene's order, ids in release order"
            );
            assert_eq!(p, keep.0[&(k, s, i)], "k {k}, point {j}");
            assert_eq!(time[j], k as f64 * 0.01);
            assert_eq!(phi[j], wave.phi(p[1], p[2]));
        }
    }
    // The surface: triangles over the recording's mesh, depth its z; the lines.
    for (s, sp) in data.species.iter().enumerate() {
        let name = Species::ALL[s].name();
        let v = read_vtp(&d.path().join(format!("vtk/surface-{name}.vtp")));
        let n = v.piece["NumberOfPoints"];
        let polys = v.piece["NumberOfPolys"];
        assert!(polys > 100, "{name}: {polys} triangles");
        let offsets = &v.arrays["Polys/offsets"].2;
        assert!(
            offsets
                .iter()
                .enumerate()
                .all(|(i, &o)| o == 3.0 * (i + 1) as f64)
        );
        assert!(
            v.arrays["Polys/connectivity"]
                .2
                .iter()
                .all(|&c| c < n as f64)
        );
        let pts = &v.arrays["Points/Points"].2;
        let depth = &v.arrays["PointData/depth"].2;
        assert!((0..n).all(|j| depth[j] == pts[3 * j + 2]));
        let mesh = stripes::export::mcap::surface_mesh(sp, data.width, 0.0);
        assert_eq!(n, mesh.points.len(), "{name}: the recording's mesh");
        assert_eq!(3 * polys, mesh.indices.len());
        // Each highlighted path once (a release of 6 tracers has fewer than five of them for
        // some species), then the release line (kind 5) and the end-time line (kind 6).
        let l = read_vtp(&d.path().join(format!("vtk/lines-{name}.vtp")));
        let h = sp.highlight_paths.len();
        assert!((1..=5).contains(&h), "{name}: {h} highlighted paths");
        assert_eq!(l.piece["NumberOfLines"], h + 2);
        assert_eq!(
            l.arrays["CellData/kind"].2,
            (0..h as i32)
                .chain([5, 6])
                .map(f64::from)
                .collect::<Vec<_>>()
        );
        let ends = &l.arrays["Lines/offsets"].2;
        let end_line = sp.end_line.len() as f64;
        assert_eq!(ends[h + 1] - ends[h], end_line, "{name}: the end-time line");
        assert_eq!(
            ends[h] - ends[h - 1],
            sp.starts.len() as f64,
            "{name}: the release line"
        );
    }
    // The collection: every time written, with the surface and lines beside it.
    let pvd = std::fs::read_to_string(d.path().join("paths.pvd")).unwrap();
    let doc = roxmltree::Document::parse(&pvd).unwrap();
    let sets: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .collect();
    assert_eq!(sets.len(), ks.len() * 7);
    for (i, &k) in ks.iter().enumerate() {
        let t: f64 = sets[7 * i].attribute("timestep").unwrap().parse().unwrap();
        assert_eq!(t, k as f64 * 0.01);
        let file = sets[7 * i].attribute("file").unwrap();
        assert_eq!(file, format!("vtk/tracers-{k:06}.vtp"));
        assert!(d.path().join(file).exists());
        for j in 1..7 {
            assert_eq!(
                sets[7 * i + j].attribute("part"),
                Some(j.to_string().as_str())
            );
            assert!(
                d.path()
                    .join(sets[7 * i + j].attribute("file").unwrap())
                    .exists()
            );
        }
    }
}

#[test]
fn the_vtk_stride_is_checked_and_keeps_the_file_count_sane() {
    let scene = |paths: &str| {
        stripes::scenario::Scene::from_json(&format!(
            r#"{{"name":"x","flow":{{"lambda":1.5,"width":1.85,"mix":"30:70"}},"paths":{{{paths}}}}}"#
        ))
        .and_then(|s| s.validate().map(|_| s))
    };
    assert_eq!(
        scene(r#""formats":["vtk"]"#)
            .unwrap()
            .paths
            .unwrap()
            .vtk_every,
        10
    );
    let e = scene(r#""formats":["vtk"],"vtk_every":0"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("paths.vtk_every = 0") && e.contains("1 to"),
        "{e}"
    );
    // 200,001 samples a tracer: every 10th is 20,001 files, over the limit; 21 is allowed.
    let e = scene(r#""formats":["vtk"],"dt":0.0001,"tracers":2,"species":["bulk"]"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("paths.vtk_every = 10")
            && e.contains("20001 VTK files")
            && e.contains("at least 21"),
        "{e}"
    );
    assert!(
        scene(r#""formats":["vtk"],"dt":0.0001,"tracers":2,"species":["bulk"],"vtk_every":21"#)
            .is_ok()
    );
    // Without the format the stride is not held against the samples.
    assert!(scene(r#""dt":0.0001,"tracers":2,"species":["bulk"]"#).is_ok());
}
