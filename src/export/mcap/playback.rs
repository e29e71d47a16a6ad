//! The `/playback/<species>` channel: a point cloud at every sample time, every tracer where it
//! is then with a trail of its recent path, so that playback in the 3D panel moves.

use super::scene::{depth_lut, pose, stamp, y_offset};
use crate::paths::ByTime;
use foxglove::messages::{PackedElementField, PointCloud, packed_element_field};

/// Points of a playback trail behind each tracer.
pub const TRAIL_POINTS: usize = 3;
/// The trail spans about this much `t̃` (less when `dt` is so small that this is more than
/// [`crate::paths::HISTORY_SAMPLES`] samples).
pub const TRAIL_SPAN: f64 = 0.3;

/// The most playback clouds a second of log time (one `t̃`): a display's rate. At 1× a viewer
/// draws at most this many frames a second whatever the recording holds, so a cloud at every
/// sample of `dt = 0.01` (100 a second) was half of it never drawn, and the clouds were 58 %
/// of the 1,000-tracer recording. The samples themselves (`/tracers/<species>`) keep every
/// sample time.
pub const MAX_FRAME_RATE: f64 = 60.0;

/// Every how many samples of interval `dt` a playback cloud is written: the fewest that keep
/// the clouds at most [`MAX_FRAME_RATE`] a second of log time.
pub fn frame_stride(dt: f64) -> usize {
    let stride = (1.0 / (MAX_FRAME_RATE * dt) * (1.0 - 1e-12)).ceil();
    if stride.is_finite() && stride >= 1.0 {
        stride.min(usize::MAX as f64) as usize
    } else {
        1
    }
}

/// Whether sample `k` of a recording whose last sample is `last` gets a playback cloud: every
/// `stride`-th, and the last, so that playback ends where the samples do.
pub fn is_frame(k: usize, stride: usize, last: usize) -> bool {
    k.is_multiple_of(stride) || k == last
}

/// How many of `samples` sample times get a playback cloud ([`is_frame`]).
pub fn frame_count(samples: u64, stride: usize) -> u64 {
    if samples == 0 {
        return 0;
    }
    let stride = stride.max(1) as u64;
    let last = samples - 1;
    last / stride + 1 + u64::from(!last.is_multiple_of(stride))
}

/// The sample times of the trail behind sample `k`, newest first, as far as `block` holds them.
fn trail(block: &ByTime, k: usize, trail_stride: usize) -> Vec<usize> {
    (1..=TRAIL_POINTS)
        .map_while(|j| {
            k.checked_sub(j * trail_stride)
                .filter(|&b| b >= block.base())
        })
        .collect()
}

/// One point of a cloud: `x, y, z` (f32) and `red, green, blue, alpha` (u8), coloured by depth.
fn point(p: &[f64; 3], alpha: u8) -> [u8; 16] {
    let rgb = depth_lut()[(p[2].clamp(0.0, 1.0) * 255.0) as usize];
    let mut c = [0u8; 16];
    c[0..4].copy_from_slice(&(p[0] as f32).to_le_bytes());
    c[4..8].copy_from_slice(&(p[1] as f32).to_le_bytes());
    c[8..12].copy_from_slice(&(p[2] as f32).to_le_bytes());
    c[12..16].copy_from_slice(&[rgb[0], rgb[1], rgb[2], alpha]);
    c
}

/// The point cloud of species `s` at sample `k`: every tracer's position, then its trail
/// (of the tracers that reach `k`), 16 bytes a point. Built with the SDK's types, as the
/// reference for [`encode_cloud`].
pub fn cloud(
    block: &ByTime,
    s: usize,
    k: usize,
    ns: u64,
    (trail_stride, width): (usize, f64),
) -> PointCloud {
    let mut data: Vec<u8> = block.at(k).flat_map(|(_, p)| point(p, 255)).collect();
    // The reference reads each trail point by tracer, the encoder by column.
    for (j, back) in trail(block, k, trail_stride).into_iter().enumerate() {
        let alpha = trail_alpha(j + 1);
        for (i, _) in block.at(k) {
            if let Some(p) = block.get(i, back) {
                data.extend_from_slice(&point(p, alpha));
            }
        }
    }
    PointCloud {
        data: data.into(),
        ..cloud_header(ns, s, width)
    }
}

/// The protobuf bytes of [`cloud`], written straight from the block: the header (all but the
/// points) by the SDK, then the points as field 6 (`data`), which the header leaves out since
/// it is empty. Building the points as a message of their own first and copying them in took a
/// tenth of a recording's CPU. A test decodes both encodings with the SDK's schema and compares.
pub fn encode_cloud(
    block: &ByTime,
    s: usize,
    k: usize,
    ns: u64,
    (trail_stride, width): (usize, f64),
) -> Result<Vec<u8>, <PointCloud as foxglove::Encode>::Error> {
    use foxglove::Encode;
    let trail = trail(block, k, trail_stride);
    let data_len = block.count_at(k) * (1 + trail.len()) * 16;
    let header = cloud_header(ns, s, width);
    let mut buf = Vec::with_capacity(header.encoded_len().unwrap_or(256) + 11 + data_len);
    header.encode(&mut buf)?;
    // Field 6, length-delimited; left out when empty, as the SDK leaves it (once every tracer
    // of a species has failed: written, it made each such cloud 2 bytes longer than the SDK's).
    if data_len == 0 {
        return Ok(buf);
    }
    let mut key = super::samples::Record::default();
    key.varint(6 << 3 | 2);
    key.varint(data_len as u64);
    buf.extend_from_slice(key.bytes());
    for (_, p) in block.at(k) {
        buf.extend_from_slice(&point(p, 255));
    }
    for (j, &back) in trail.iter().enumerate() {
        let alpha = trail_alpha(j + 1);
        for p in block.behind(k, back) {
            buf.extend_from_slice(&point(p, alpha));
        }
    }
    Ok(buf)
}

/// The alpha of trail point `j` (1 is the newest), fading from 200 to 60 along the trail.
fn trail_alpha(j: usize) -> u8 {
    (200 - 140 * (j - 1) / (TRAIL_POINTS - 1).max(1)) as u8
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
