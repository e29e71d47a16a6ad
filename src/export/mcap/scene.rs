//! The `/scene` channel: the release line, the highlighted paths, the end-time line and the
//! swept surface of each species, as Foxglove scene entities that stay for the whole recording.

use crate::export::palette::{END_LINE, HIGHLIGHT, RELEASE, phi_colour, unit_rgb};
use crate::paths::{PathsData, SpeciesPaths};
use foxglove::messages::{
    Color, Duration, KeyValuePair, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, Timestamp, TriangleListPrimitive, Vector3, line_primitive,
};

pub(super) fn stamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn color(c: [f64; 3], a: f64) -> Color {
    Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a,
    }
}

fn point(p: &[f64; 3]) -> Point3 {
    Point3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Species side by side in the 3-D view: this far apart in `y`.
pub fn y_offset(width: f64, index: usize) -> f64 {
    index as f64 * (width + 0.6)
}

pub(super) fn pose(y_offset: f64) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: 0.0,
            y: y_offset,
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn strip(points: Vec<Point3>, c: [f64; 3], thickness: f64, y_offset: f64) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose(y_offset)),
        thickness,
        scale_invariant: false,
        points,
        color: Some(color(c, 1.0)),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The most rows of a recorded mesh.
pub const MESH_ROWS: usize = 2000;

/// The swept surface of one species as one indexed triangle list, coloured by depth `z̃` as in
/// figures 13 and 16: the refined surface's rows, merged where they stay within
/// `MESH_GAP·W` of each other at every time (no face is wider than the refined mesh allows).
pub fn surface_mesh(sp: &SpeciesPaths, width: f64, y_offset: f64) -> TriangleListPrimitive {
    let s = &sp.surface;
    let mut gap = crate::paths::MESH_GAP * width;
    let mut rows = s.merged_rows(gap);
    // A surface refined far (thousands of windings round a fan centre) is coarsened until its
    // message stays within MESH_ROWS rows (about 25 MiB).
    while rows.len() > MESH_ROWS {
        gap *= 1.5;
        rows = s.merged_rows(gap);
    }
    let vertices = || rows.iter().flat_map(|&r| &s.points[r]);
    let points = vertices().map(point).collect();
    let lut = depth_lut();
    let colors = vertices()
        .map(|p| {
            let c = lut[(p[2].clamp(0.0, 1.0) * 255.0) as usize];
            color(unit_rgb(plotters::style::RGBColor(c[0], c[1], c[2])), 0.85)
        })
        .collect();
    let indices = s
        .triangles_over(rows.len())
        .into_iter()
        .flatten()
        .map(|i| i as u32)
        .collect();
    TriangleListPrimitive {
        pose: Some(pose(y_offset)),
        points,
        color: Some(color([0.5, 0.5, 0.5], 0.85)),
        colors,
        indices,
    }
}

/// The `/scene` messages, one per species (so that no one message holds every mesh): the
/// release line and the five highlighted paths, the end-time line and the swept surface, each
/// an entity that stays for the whole recording.
pub fn scene_updates(data: &PathsData) -> Vec<SceneUpdate> {
    data.species
        .iter()
        .enumerate()
        .map(|(si, sp)| {
            let off = y_offset(data.width, si);
            let name = sp.species.name();
            let entity = |id: String| SceneEntity {
                timestamp: Some(stamp(0)),
                frame_id: "cell".into(),
                id,
                lifetime: Some(Duration::new(0, 0)),
                frame_locked: false,
                metadata: vec![
                    KeyValuePair {
                        key: "species".into(),
                        value: name.into(),
                    },
                    KeyValuePair {
                        key: "y_offset".into(),
                        value: off.to_string(),
                    },
                ],
                ..SceneEntity::default()
            };
            let mut lines: Vec<LinePrimitive> = sp
                .highlight_paths
                .iter()
                .enumerate()
                .map(|(h, path)| {
                    strip(
                        path.iter().map(point).collect(),
                        unit_rgb(HIGHLIGHT[h]),
                        0.02,
                        off,
                    )
                })
                .collect();
            lines.push(strip(
                sp.starts.iter().map(|&y| point(&[0.0, y, 0.5])).collect(),
                unit_rgb(RELEASE),
                0.02,
                off,
            ));
            let end = strip(
                data.end_line(sp).iter().map(point).collect(),
                unit_rgb(END_LINE),
                0.02,
                off,
            );
            let entities = [
                SceneEntity {
                    lines,
                    ..entity(format!("paths/{name}"))
                },
                SceneEntity {
                    lines: vec![end],
                    ..entity(format!("paths/{name}/end-line"))
                },
                SceneEntity {
                    triangles: vec![surface_mesh(sp, data.width, off)],
                    ..entity(format!("paths/{name}/surface"))
                },
            ];
            SceneUpdate {
                deletions: Vec::new(),
                entities: entities.into(),
            }
        })
        .collect()
}

/// The depth colours of [`phi_colour`] in 256 steps of `z̃`, for the mesh and the point clouds.
pub(super) fn depth_lut() -> &'static [[u8; 3]; 256] {
    static LUT: std::sync::OnceLock<[[u8; 3]; 256]> = std::sync::OnceLock::new();
    LUT.get_or_init(|| {
        std::array::from_fn(|i| {
            let c = phi_colour(i as f64 / 255.0);
            [c.0, c.1, c.2]
        })
    })
}
