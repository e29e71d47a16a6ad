//! A VTK XML time series for ParaView (and `pyvista`, VTK's own readers): `paths.pvd`, a
//! collection that ParaView opens as one animated dataset, over PolyData files in `vtk/`:
//! - `vtk/tracers-KKKKKK.vtp` at every `paths.vtk_every`-th sample time (and the last): every
//!   tracer of every species as a vertex, with point data `species` (0 bulk, 1 small, 2
//!   large), `id` (release order), `time` and `phi` (`φ^s` there; left out without a wave);
//! - `vtk/surface-<species>.vtp`: the swept surface as triangles, point data `depth` (`z̃`), the
//!   mesh the recording's `/scene` carries, in single precision (it is for looking at);
//! - `vtk/lines-<species>.vtp`: the five highlighted paths, the release line and the end-time
//!   line as polylines, cell data `kind` (0-4 the highlighted paths in the paper's colour order,
//!   5 the release line, 6 the end-time line).
//!
//! The collection lists the surface and the lines at every time step as parts 1 and 2, so that
//! they stay on screen while the tracers play.
//!
//! Written by hand rather than with `vtkio`: its XML writer keeps a whole dataset as a value
//! tree, and its appended data is base64; here every file is a header, then its arrays as raw
//! appended binary (`header_type="UInt64"`, little-endian), written straight from the block of
//! samples, a file per sample time, in parallel across a block's times. Coordinates are the
//! cell's, as in the samples (`x` downslope in `u*/Ω`); species overlap in space (filter by
//! `species`, ParaView's Threshold).

use crate::paths::{Frames, PathsData, SampleSink, SinkError};
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The collection's name in a scene's folder, and the folder of its datasets.
pub const FILE: &str = "paths.pvd";
pub const DIR: &str = "vtk";

/// The default stride between the sample times written: 101 files for the figure scenes.
pub const DEFAULT_EVERY: usize = 10;

/// Why the series could not be written.
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        error: std::io::Error,
    },
    #[error("the VTK series was not begun before its samples")]
    NotBegun,
}

impl From<VtkError> for SinkError {
    fn from(e: VtkError) -> SinkError {
        SinkError(Box::new(e))
    }
}

/// What the series holds once written.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Written {
    pub bytes: u64,
    /// Files written: the collection, the static datasets and one per sample time written.
    pub files: u64,
    pub times: u64,
    pub seconds: f64,
}

/// One array of a dataset: its XML attributes and its bytes.
struct Array {
    name: &'static str,
    ty: &'static str,
    components: usize,
    bytes: Vec<u8>,
}

fn f64s(name: &'static str, components: usize, v: impl Iterator<Item = f64>) -> Array {
    Array {
        name,
        ty: "Float64",
        components,
        bytes: v.flat_map(f64::to_le_bytes).collect(),
    }
}

/// For display only (the surface): single precision, half the bytes.
fn f32s(name: &'static str, components: usize, v: impl Iterator<Item = f64>) -> Array {
    Array {
        name,
        ty: "Float32",
        components,
        bytes: v.flat_map(|x| (x as f32).to_le_bytes()).collect(),
    }
}

fn i64s(name: &'static str, v: impl Iterator<Item = i64>) -> Array {
    Array {
        name,
        ty: "Int64",
        components: 1,
        bytes: v.flat_map(i64::to_le_bytes).collect(),
    }
}

fn i32s(name: &'static str, v: impl Iterator<Item = i32>) -> Array {
    Array {
        name,
        ty: "Int32",
        components: 1,
        bytes: v.flat_map(i32::to_le_bytes).collect(),
    }
}

/// A PolyData piece: points, point data, cell data, and its cells (`Verts`, `Lines` or
/// `Polys`) as connectivity and offsets.
struct Piece {
    points: Array,
    point_data: Vec<Array>,
    cell_data: Vec<Array>,
    cells: &'static str,
    connectivity: Vec<i32>,
    offsets: Vec<i32>,
}

/// Writes `piece` to `path` as a `.vtp` with raw appended data, synced; returns its bytes.
fn write_vtp(path: &Path, piece: Piece) -> Result<u64, VtkError> {
    let io = |error| VtkError::Io {
        path: path.to_path_buf(),
        error,
    };
    let width = if piece.points.ty == "Float32" { 4 } else { 8 };
    let n_points = piece.points.bytes.len() / (width * 3);
    let n_cells = piece.offsets.len();
    let (mut verts, mut lines, mut polys) = (0, 0, 0);
    match piece.cells {
        "Verts" => verts = n_cells,
        "Lines" => lines = n_cells,
        _ => polys = n_cells,
    }
    // Int32 cells: a dataset here has far fewer than 2^31 points, and they take half the bytes.
    let connectivity = i32s("connectivity", piece.connectivity.into_iter());
    let offsets = i32s("offsets", piece.offsets.into_iter());
    let mut xml = String::new();
    let mut data: Vec<&Array> = Vec::new();
    let mut offset = 0usize;
    let push = |xml: &mut String, a: &Array, offset: &mut usize| {
        xml.push_str(&format!(
            "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
            a.ty, a.name, a.components, offset
        ));
        *offset += 8 + a.bytes.len();
    };
    xml.push_str(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n",
    );
    xml.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n_points}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"{lines}\" NumberOfStrips=\"0\" NumberOfPolys=\"{polys}\">\n"
    ));
    xml.push_str("      <PointData>\n");
    for a in &piece.point_data {
        push(&mut xml, a, &mut offset);
        data.push(a);
    }
    xml.push_str("      </PointData>\n      <CellData>\n");
    for a in &piece.cell_data {
        push(&mut xml, a, &mut offset);
        data.push(a);
    }
    xml.push_str("      </CellData>\n      <Points>\n");
    push(&mut xml, &piece.points, &mut offset);
    data.push(&piece.points);
    xml.push_str(&format!("      </Points>\n      <{}>\n", piece.cells));
    push(&mut xml, &connectivity, &mut offset);
    push(&mut xml, &offsets, &mut offset);
    data.push(&connectivity);
    data.push(&offsets);
    xml.push_str(&format!(
        "      </{}>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _",
        piece.cells
    ));
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    w.write_all(xml.as_bytes()).map_err(io)?;
    for a in data {
        w.write_all(&(a.bytes.len() as u64).to_le_bytes())
            .map_err(io)?;
        w.write_all(&a.bytes).map_err(io)?;
    }
    w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
        .map_err(io)?;
    let file = w.into_inner().map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    Ok(file.metadata().map_err(io)?.len())
}

/// The `species` point data: 0 bulk, 1 small, 2 large.
pub fn species_code(s: crate::tracer::Species) -> i32 {
    match s {
        crate::tracer::Species::Bulk => 0,
        crate::tracer::Species::Small => 1,
        crate::tracer::Species::Large => 2,
    }
}

/// The VTK series being written into a scene's staging folder.
pub struct Series {
    dir: PathBuf,
    every: usize,
    last: usize,
    wave: Option<crate::wave::Wave>,
    species: Vec<String>,
    /// Sample times written, in order.
    times: Vec<(usize, f64)>,
    bytes: u64,
    files: u64,
    seconds: f64,
    begun: bool,
}

impl Series {
    /// A series into `dir` (the scene's staging folder), a dataset every `every` samples.
    pub fn new(dir: &Path, every: usize) -> Result<Series, VtkError> {
        let sub = dir.join(DIR);
        std::fs::create_dir_all(&sub).map_err(|error| VtkError::Io {
            path: sub.clone(),
            error,
        })?;
        Ok(Series {
            dir: dir.to_path_buf(),
            every: every.max(1),
            last: 0,
            wave: None,
            species: Vec::new(),
            times: Vec::new(),
            bytes: 0,
            files: 0,
            seconds: 0.0,
            begun: false,
        })
    }

    fn tracers(&self, f: &Frames, k: usize) -> Piece {
        let mut pts = Vec::new();
        let (mut species, mut ids) = (Vec::new(), Vec::new());
        for (s, block) in f.blocks.iter().enumerate() {
            for (id, p) in block.at(k) {
                pts.push(*p);
                species.push(species_code(f.species[s]));
                ids.push(id as i64);
            }
        }
        let n = pts.len();
        let t = k as f64 * f.dt;
        let mut point_data = vec![
            i32s("species", species.into_iter()),
            i64s("id", ids.into_iter()),
            f64s("time", 1, std::iter::repeat_n(t, n)),
        ];
        if let Some(w) = &self.wave {
            point_data.push(f64s("phi", 1, pts.iter().map(|p| w.phi(p[1], p[2]))));
        }
        Piece {
            points: f64s("Points", 3, pts.iter().flatten().copied()),
            point_data,
            cell_data: Vec::new(),
            cells: "Verts",
            connectivity: (0..n as i32).collect(),
            offsets: (1..=n as i32).collect(),
        }
    }

    fn write_static(&mut self, data: &PathsData) -> Result<(), VtkError> {
        for sp in &data.species {
            let name = sp.species.name();
            // The surface: the recording's mesh (rows merged while within MESH_GAP·W).
            let s = &sp.surface;
            let mut gap = crate::paths::MESH_GAP * data.width;
            let mut rows = s.merged_rows(gap);
            while rows.len() > crate::export::mcap::MESH_ROWS {
                gap *= 1.5;
                rows = s.merged_rows(gap);
            }
            let pts: Vec<[f64; 3]> = rows.iter().flat_map(|&r| s.points[r].clone()).collect();
            let tris = s.triangles_over(rows.len());
            let surface = Piece {
                points: f32s("Points", 3, pts.iter().flatten().copied()),
                point_data: vec![f32s("depth", 1, pts.iter().map(|p| p[2]))],
                cell_data: Vec::new(),
                cells: "Polys",
                connectivity: tris.iter().flatten().map(|&i| i as i32).collect(),
                offsets: (1..=tris.len() as i32).map(|i| 3 * i).collect(),
            };
            self.bytes += write_vtp(
                &self.dir.join(DIR).join(format!("surface-{name}.vtp")),
                surface,
            )?;
            // The lines: highlighted paths, the release line, the end-time line.
            let release: Vec<[f64; 3]> = sp.starts.iter().map(|&y| [0.0, y, 0.5]).collect();
            let mut polylines: Vec<(i32, &[[f64; 3]])> = sp
                .highlight_paths
                .iter()
                .enumerate()
                .map(|(h, p)| (h as i32, p.as_slice()))
                .collect();
            polylines.push((5, &release));
            polylines.push((6, &sp.end_line));
            polylines.retain(|(_, p)| !p.is_empty());
            let mut offsets = Vec::new();
            let mut end = 0i32;
            for (_, p) in &polylines {
                end += p.len() as i32;
                offsets.push(end);
            }
            let lines = Piece {
                points: f64s(
                    "Points",
                    3,
                    polylines
                        .iter()
                        .flat_map(|(_, p)| p.iter().flatten().copied()),
                ),
                point_data: Vec::new(),
                cell_data: vec![i32s("kind", polylines.iter().map(|(k, _)| *k))],
                cells: "Lines",
                connectivity: (0..end).collect(),
                offsets,
            };
            self.bytes += write_vtp(&self.dir.join(DIR).join(format!("lines-{name}.vtp")), lines)?;
            self.files += 2;
        }
        Ok(())
    }

    /// Writes the collection, syncs the folder, and returns what the series holds.
    pub fn finish(self) -> Result<Written, VtkError> {
        if !self.begun {
            return Err(VtkError::NotBegun);
        }
        let t0 = std::time::Instant::now();
        let path = self.dir.join(FILE);
        let io = |error| VtkError::Io {
            path: path.clone(),
            error,
        };
        let mut xml = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <Collection>\n",
        );
        for &(k, t) in &self.times {
            xml.push_str(&format!(
                "    <DataSet timestep=\"{t}\" part=\"0\" file=\"{DIR}/tracers-{k:06}.vtp\" name=\"tracers\"/>\n"
            ));
            for (i, s) in self.species.iter().enumerate() {
                xml.push_str(&format!(
                    "    <DataSet timestep=\"{t}\" part=\"{}\" file=\"{DIR}/surface-{s}.vtp\" name=\"surface-{s}\"/>\n    <DataSet timestep=\"{t}\" part=\"{}\" file=\"{DIR}/lines-{s}.vtp\" name=\"lines-{s}\"/>\n",
                    1 + 2 * i,
                    2 + 2 * i
                ));
            }
        }
        xml.push_str("  </Collection>\n</VTKFile>\n");
        crate::export::folder::FileWriter::write(
            &mut crate::export::folder::Synced,
            &path,
            xml.as_bytes(),
        )
        .map_err(io)?;
        let sub = self.dir.join(DIR);
        std::fs::File::open(&sub)
            .and_then(|d| d.sync_all())
            .map_err(|error| VtkError::Io { path: sub, error })?;
        Ok(Written {
            bytes: self.bytes + xml.len() as u64,
            files: self.files + 1,
            times: self.times.len() as u64,
            seconds: self.seconds + t0.elapsed().as_secs_f64(),
        })
    }
}

/// The bytes of the series at most, before its surface: the collection's lines and, per
/// sample time written, each tracer's point (24), species (4), id (8), time (8), `phi` (8),
/// vertex (8), and a header of 2 KiB.
pub fn bytes_needed(species: u64, tracers: u64, samples: u64, every: u64) -> Option<u64> {
    let times = (samples.saturating_sub(1)) / every.max(1) + 2;
    let per_time = species
        .checked_mul(tracers)?
        .checked_mul(24 + 4 + 8 + 8 + 8 + 8)?;
    times
        .checked_mul(per_time.checked_add(2048 + species * 256)?)?
        .checked_add(4096)
}

impl SampleSink for Series {
    fn begin(&mut self, data: &PathsData) -> Result<(), SinkError> {
        let t0 = std::time::Instant::now();
        self.wave = data.wave;
        self.last = data.samples.saturating_sub(1);
        self.species = data
            .species
            .iter()
            .map(|s| s.species.name().to_string())
            .collect();
        self.write_static(data)?;
        self.begun = true;
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn frames(&mut self, f: &Frames) -> Result<(), SinkError> {
        if !self.begun {
            return Err(VtkError::NotBegun.into());
        }
        let t0 = std::time::Instant::now();
        let ks: Vec<usize> = (f.k0..f.k0 + f.len)
            .filter(|&k| k % self.every == 0 || k == self.last)
            .collect();
        let bytes: Vec<u64> = ks
            .par_iter()
            .map(|&k| {
                write_vtp(
                    &self.dir.join(DIR).join(format!("tracers-{k:06}.vtp")),
                    self.tracers(f, k),
                )
            })
            .collect::<Result<_, _>>()?;
        self.bytes += bytes.iter().sum::<u64>();
        self.files += ks.len() as u64;
        self.times.extend(ks.iter().map(|&k| (k, k as f64 * f.dt)));
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(())
    }
}
