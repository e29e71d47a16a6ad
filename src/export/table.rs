//! `tracers.parquet`: every sample of every tracer as one row, `species, id, t, x, y, z, phi`,
//! for a data frame (`pandas.read_parquet`, `polars.read_parquet`). A [`SampleSink`] like the
//! recording: each block of samples the stream hands it becomes one row group, written as it
//! comes, so what it holds is one block.
//!
//! Rows are time-major like the recording (sample time, then species in the scene's order,
//! then tracer in release order), and hold exactly the samples of the `/tracers/<species>`
//! channel: a tracer whose run failed has no rows past where it stopped. `t` is `k·dt` as in
//! the recording; `phi` is `φ^s` at the tracer, null without a wave (as the recording leaves
//! it out). Written with the `parquet` crate's low-level column writers (no Arrow): the
//! columns are plain vectors, and Arrow would add a dozen crates for nothing here.
//!
//! Encodings: `species`, `id` and `t` repeat within a row group and are dictionary-encoded;
//! `x, y, z, phi` are doubles that a dictionary would not shrink, written byte-stream-split,
//! which lets zstd find the exponent bytes that neighbouring tracers share. Pages are
//! compressed with zstd level 1.

use crate::paths::{Frames, PathsData, SampleSink, SinkError};
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::ColumnPath;
use std::io::{Seek, Write};
use std::sync::Arc;

/// The file's name in a scene's folder.
pub const FILE: &str = "tracers.parquet";

/// The table's schema, in Parquet's message syntax.
const SCHEMA: &str = "message tracers {
    required binary species (STRING);
    required int64 id;
    required double t;
    required double x;
    required double y;
    required double z;
    optional double phi;
}";

/// Bytes a row takes at most: the species (length and at most 5 bytes), the id and five
/// doubles, plain-encoded (a dictionary that does not pay falls back to plain), the definition
/// level of `phi` (a bit, rounded up to a byte), and one byte for zstd, whose frames grow
/// incompressible input by less than 1/128.
pub const ROW_BYTES: u64 = 4 + 5 + 8 + 5 * 8 + 1 + 1;

/// Bytes of a row group besides its rows' values, at most: seven column chunks' headers and
/// footer metadata with their statistics, and a page header with statistics per (at most)
/// 1 MiB page. The dictionaries come on top: at most the block's distinct ids and times.
const GROUP_BYTES: u64 = 4 << 10;
const PAGE_BYTES: u64 = 256;
/// The file's own: magic, schema, key-value metadata, footer length.
const FILE_BYTES: u64 = 4 << 10;

/// Why the table could not be written./// Why the table could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("writing Parquet")]
    Parquet(#[from] parquet::errors::ParquetError),
    #[error("the table was not begun before its samples")]
    NotBegun,
}

impl From<TableError> for SinkError {
    fn from(e: TableError) -> SinkError {
        SinkError(Box::new(e))
    }
}

/// What the table holds once written.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Written {
    pub bytes: u64,
    pub rows: u64,
    pub row_groups: u64,
    /// Wall time spent encoding and writing, seconds.
    pub seconds: f64,
}

/// The table's size at most for `species` species of `tracers` tracers each over `samples`
/// sample times, in blocks of [`crate::paths::BLOCK_SAMPLES`]; `None` when it overflows.
pub fn bytes_needed(species: u64, tracers: u64, samples: u64) -> Option<u64> {
    let block = crate::paths::BLOCK_SAMPLES as u64;
    let rows = species.checked_mul(tracers)?.checked_mul(samples)?;
    let groups = samples.div_ceil(block);
    let values = rows.checked_mul(ROW_BYTES)?;
    let pages = values / (1 << 20) + 7 * groups;
    let dictionaries = groups.checked_mul(8 * (tracers + block) + 16 * species)?;
    values
        .checked_add(groups.checked_mul(GROUP_BYTES)?)?
        .checked_add(pages.checked_mul(PAGE_BYTES)?)?
        .checked_add(dictionaries)?
        .checked_add(FILE_BYTES)
}

/// Visits every sample of the times `a..b` of block `f`, in row order, as `(k, species, id,
/// (x, y, z))`. Generic, so that each column's visit is compiled into its loop: as a `dyn`
/// closure the seven passes over a block were half the table's time.
#[inline]
fn each_sample(
    f: &Frames,
    (a, b): (usize, usize),
    mut visit: impl FnMut(usize, usize, usize, &[f64; 3]),
) {
    for k in a..b {
        for (s, block) in f.blocks.iter().enumerate() {
            for (id, p) in block.at(k) {
                visit(k, s, id, p);
            }
        }
    }
}

/// The rows of block `f`.
fn rows_in(f: &Frames) -> usize {
    (f.k0..f.k0 + f.len)
        .map(|k| f.blocks.iter().map(|b| b.count_at(k)).sum::<usize>())
        .sum()
}

/// Sample times whose rows are made and written at once, per column.
const TIMES_PER_BATCH: usize = 16;

/// The table being written: [`SampleSink::begin`] takes the wave and the names, every
/// [`SampleSink::frames`] writes a row group, [`Table::finish`] the footer.
pub struct Table<W: Write + Send> {
    w: SerializedFileWriter<W>,
    wave: Option<crate::wave::Wave>,
    rows: u64,
    groups: u64,
    seconds: f64,
    begun: bool,
}

impl<W: Write + Seek + Send> Table<W> {
    pub fn new(out: W) -> Result<Self, TableError> {
        let schema = Arc::new(parquet::schema::parser::parse_message_type(SCHEMA)?);
        let mut props = WriterProperties::builder()
            .set_compression(Compression::ZSTD(ZstdLevel::try_new(1)?))
            .set_created_by(format!("stripes {}", env!("CARGO_PKG_VERSION")))
            // One row group per block of the stream, whatever its size.
            .set_max_row_group_row_count(None);
        for col in ["x", "y", "z", "phi"] {
            let c = ColumnPath::from(col);
            props = props
                .set_column_dictionary_enabled(c.clone(), false)
                .set_column_encoding(c, Encoding::BYTE_STREAM_SPLIT);
        }
        Ok(Table {
            w: SerializedFileWriter::new(out, schema, Arc::new(props.build()))?,
            wave: None,
            rows: 0,
            groups: 0,
            seconds: 0.0,
            begun: false,
        })
    }

    fn write_block(&mut self, f: &Frames) -> Result<(), TableError> {
        let end = f.k0 + f.len;
        let rows = rows_in(f);
        if rows == 0 {
            return Ok(());
        }
        let names: Vec<ByteArray> = f
            .species
            .iter()
            .map(|s| ByteArray::from(s.name()))
            .collect();
        let wave = self.wave;
        let mut group = self.w.next_row_group()?;
        // Each column is made and written a few sample times at a time, so that what the table
        // holds is a batch of one column (and the column writer's pages), not the block.
        macro_rules! column {
            ($ty:ty, |$k:ident, $s:ident, $id:ident, $p:ident| $value:expr) => {{
                let mut c = group.next_column()?.ok_or(TableError::NotBegun)?;
                let w = c.typed::<$ty>();
                let mut values = Vec::new();
                for a in (f.k0..end).step_by(TIMES_PER_BATCH) {
                    values.clear();
                    each_sample(f, (a, (a + TIMES_PER_BATCH).min(end)), |$k, $s, $id, $p| {
                        values.push($value)
                    });
                    w.write_batch(&values, None, None)?;
                }
                c.close()?;
            }};
        }
        column!(ByteArrayType, |_k, s, _id, _p| names[s].clone());
        column!(Int64Type, |_k, _s, id, _p| id as i64);
        column!(DoubleType, |k, _s, _id, _p| k as f64 * f.dt);
        column!(DoubleType, |_k, _s, _id, p| p[0]);
        column!(DoubleType, |_k, _s, _id, p| p[1]);
        column!(DoubleType, |_k, _s, _id, p| p[2]);
        // `phi`: without a wave every row is null, level 0 and no value.
        {
            let mut c = group.next_column()?.ok_or(TableError::NotBegun)?;
            let w = c.typed::<DoubleType>();
            let (mut values, mut levels) = (Vec::new(), Vec::new());
            for a in (f.k0..end).step_by(TIMES_PER_BATCH) {
                values.clear();
                levels.clear();
                each_sample(f, (a, (a + TIMES_PER_BATCH).min(end)), |_, _, _, p| {
                    levels.push(i16::from(wave.is_some()));
                    if let Some(w) = &wave {
                        values.push(w.phi(p[1], p[2]));
                    }
                });
                w.write_batch(&values, Some(&levels), None)?;
            }
            c.close()?;
        }
        group.close()?;
        self.rows += rows as u64;
        self.groups += 1;
        Ok(())
    }

    /// Writes the footer and returns the writer and what the table holds.
    pub fn finish(self) -> Result<(W, Written), TableError> {
        if !self.begun {
            return Err(TableError::NotBegun);
        }
        let t0 = std::time::Instant::now();
        let (rows, row_groups, seconds) = (self.rows, self.groups, self.seconds);
        let mut out = self.w.into_inner()?;
        let bytes = out
            .stream_position()
            .map_err(parquet::errors::ParquetError::from)?;
        Ok((
            out,
            Written {
                bytes,
                rows,
                row_groups,
                seconds: seconds + t0.elapsed().as_secs_f64(),
            },
        ))
    }
}

impl<W: Write + Seek + Send> SampleSink for Table<W> {
    fn begin(&mut self, data: &PathsData) -> Result<(), SinkError> {
        self.wave = data.wave;
        self.begun = true;
        for (key, value) in [
            ("stripes.lambda", data.lambda.to_string()),
            ("stripes.width", data.width.to_string()),
            ("stripes.small_fraction", data.small_fraction.to_string()),
            ("stripes.dt", data.dt.to_string()),
            ("stripes.t_end", data.t_end.to_string()),
            (
                "stripes.units",
                "t in rotation units 1/Omega; y, z in units of the depth H; x in units u*/Omega; phi is phi^s at the tracer".to_string(),
            ),
        ] {
            self.w
                .append_key_value_metadata(parquet::file::metadata::KeyValue::new(
                    key.to_string(),
                    value,
                ));
        }
        Ok(())
    }

    fn frames(&mut self, frames: &Frames) -> Result<(), SinkError> {
        if !self.begun {
            return Err(TableError::NotBegun.into());
        }
        let t0 = std::time::Instant::now();
        let r = self.write_block(frames);
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(r?)
    }
}
