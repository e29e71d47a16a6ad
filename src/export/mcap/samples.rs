//! The `/tracers/<species>` channel: every tracer's sample at one time, its schema derived by
//! the SDK from [`TracerSamples`], and the bytes of that message written straight from the rows.

use crate::paths::ByTime;
use crate::tracer::Species;

/// One tracer at one sample time (schema `tracersamples.TracerSample`, derived by the SDK).
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct TracerSample {
    /// Index of the tracer in release order.
    pub id: u32,
    /// Downslope, in units `u*/Ω`.
    pub x: f64,
    /// Cross-slope, `0 <= y <= W`.
    pub y: f64,
    /// Normal to the slope, `0 <= z <= 1`.
    pub z: f64,
    /// `φ^s` at the tracer; absent without a wave.
    pub phi: Option<f64>,
}

/// Every tracer of one species at one sample time (schema `tracersamples.TracerSamples`).
#[derive(Debug, Clone, PartialEq, foxglove::Encode)]
pub struct TracerSamples {
    /// Time `t̃` in rotation units `1/Ω`.
    pub t: f64,
    pub species: String,
    pub tracers: Vec<TracerSample>,
}

/// The samples of one species at sample `k`.
pub fn samples_message(
    block: &ByTime,
    k: usize,
    dt: f64,
    species: Species,
    wave: Option<&crate::wave::Wave>,
) -> TracerSamples {
    let tracers = (0..block.tracers())
        .filter_map(|id| {
            block.get(id, k).map(|p| TracerSample {
                id: id as u32,
                x: p[0],
                y: p[1],
                z: p[2],
                phi: wave.map(|w| w.phi(p[1], p[2])),
            })
        })
        .collect();
    TracerSamples {
        t: k as f64 * dt,
        species: species.name().to_string(),
        tracers,
    }
}

/// Bytes of a protobuf varint holding `v`.
pub(super) fn varint_len(v: u64) -> usize {
    (64 - (v | 1).leading_zeros() as usize).div_ceil(7)
}

/// The protobuf bytes of [`samples_message`], written straight from the rows: the SDK's derived
/// encoder builds every tracer as a message of its own first, which took a fifth of a
/// recording's time. The schema stays the derived one; a test decodes both encodings with it
/// and compares.
pub fn encode_samples(
    block: &ByTime,
    k: usize,
    dt: f64,
    species: Species,
    wave: Option<&crate::wave::Wave>,
) -> Vec<u8> {
    let name = species.name().as_bytes();
    let mut buf = Vec::with_capacity(16 + name.len() + block.count_at(k) * 48);
    let mut head = Record::default();
    head.double(1, k as f64 * dt);
    head.varint(2 << 3 | 2);
    head.varint(name.len() as u64);
    buf.extend_from_slice(head.bytes());
    buf.extend_from_slice(name);
    for (id, p) in block.at(k) {
        let phi = wave.map(|w| w.phi(p[1], p[2]));
        let len = 1 + varint_len(id as u64) + 27 + if phi.is_some() { 9 } else { 0 };
        // One tracer's record on the stack, then one copy: a push a byte took half the time.
        let mut r = Record::default();
        r.varint(3 << 3 | 2);
        r.varint(len as u64);
        r.varint(1 << 3);
        r.varint(id as u64);
        r.double(2, p[0]);
        r.double(3, p[1]);
        r.double(4, p[2]);
        if let Some(phi) = phi {
            r.double(5, phi);
        }
        buf.extend_from_slice(r.bytes());
    }
    buf
}

/// A few protobuf fields written on the stack, the one writer of the hand encoders: one
/// tracer's sample (its tag and length, at most 1 + 2, its id, at most 1 + 10, and four doubles
/// of 9), a message's head, or a field's key and length.
pub(super) struct Record {
    bytes: [u8; 64],
    len: usize,
}

impl Default for Record {
    fn default() -> Self {
        Record {
            bytes: [0; 64],
            len: 0,
        }
    }
}

impl Record {
    pub(super) fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.bytes[self.len] = (v as u8) | 0x80;
            self.len += 1;
            v >>= 7;
        }
        self.bytes[self.len] = v as u8;
        self.len += 1;
    }

    pub(super) fn double(&mut self, field: u64, v: f64) {
        self.varint(field << 3 | 1);
        self.bytes[self.len..self.len + 8].copy_from_slice(&v.to_le_bytes());
        self.len += 8;
    }

    pub(super) fn bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}
