//! The `/playback/<species>` channel: a point cloud at every sample time, every tracer where it
//! is then with a trail of its recent path, so that playback in the 3D panel moves.

use super::scene::{depth_lut, pose, stamp, y_offset};
use crate::paths::Frames;
use foxglove::messages::{PackedElementField, PointCloud, packed_element_field};

/// Points of a playback trail behind each tracer.
pub const TRAIL_POINTS: usize = 3;
/// The trail spans about this much `t̃` (less when `dt` is so small that this is more than
/// [`crate::paths::HISTORY_SAMPLES`] samples).
pub const TRAIL_SPAN: f64 = 0.3;

/// The point cloud of one species at sample `k`: every tracer's position, then its trail, as
/// `x, y, z` (f32) and `red, green, blue, alpha` (u8), 16 bytes a point, coloured by depth.
pub(super) fn cloud(
    frames: &Frames,
    s: usize,
    k: usize,
    ns: u64,
    (trail_stride, width): (usize, f64),
) -> PointCloud {
    let base = frames.k0 - frames.lead;
    let rows = &frames.rows[s];
    let lut = depth_lut();
    let mut points: Vec<(&[f64; 3], u8)> = Vec::with_capacity(rows.len() * (TRAIL_POINTS + 1));
    points.extend(
        rows.iter()
            .filter_map(|row| row.get(k - base).map(|p| (p, 255))),
    );
    for j in 1..=TRAIL_POINTS {
        let Some(back) = k.checked_sub(j * trail_stride).filter(|&b| b >= base) else {
            break;
        };
        // Fading from 200 to 60 along the trail.
        let alpha = (200 - 140 * (j - 1) / (TRAIL_POINTS - 1).max(1)) as u8;
        points.extend(
            rows.iter()
                .filter(|row| row.len() > k - base)
                .filter_map(|row| row.get(back - base).map(|p| (p, alpha))),
        );
    }
    let mut data = vec![0u8; points.len() * 16];
    for (chunk, (p, alpha)) in data.chunks_exact_mut(16).zip(&points) {
        chunk[0..4].copy_from_slice(&(p[0] as f32).to_le_bytes());
        chunk[4..8].copy_from_slice(&(p[1] as f32).to_le_bytes());
        chunk[8..12].copy_from_slice(&(p[2] as f32).to_le_bytes());
        let rgb = lut[(p[2].clamp(0.0, 1.0) * 255.0) as usize];
        chunk[12..16].copy_from_slice(&[rgb[0], rgb[1], rgb[2], *alpha]);
    }
    PointCloud {
        data: data.into(),
        ..cloud_header(ns, s, width)
    }
}

/// A point cloud of species `s` at log time `ns` without its points: what every cloud carries
/// besides them (the recording's size is counted from it).
pub(super) fn cloud_header(ns: u64, s: usize, width: f64) -> PointCloud {
    let field =
        |name: &str, offset: u32, t: packed_element_field::NumericType| PackedElementField {
            name: name.into(),
            offset,
            r#type: t as i32,
        };
    use packed_element_field::NumericType::{Float32, Uint8};
    PointCloud {
        timestamp: Some(stamp(ns)),
        frame_id: "cell".into(),
        pose: Some(pose(y_offset(width, s))),
        point_stride: 16,
        fields: vec![
            field("x", 0, Float32),
            field("y", 4, Float32),
            field("z", 8, Float32),
            field("red", 12, Uint8),
            field("green", 13, Uint8),
            field("blue", 14, Uint8),
            field("alpha", 15, Uint8),
        ],
        data: Vec::new().into(),
    }
}
