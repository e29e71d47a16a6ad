//! The surface swept out by a release line: a mesh of tracers × times, refined with added
//! tracers until neighbours stay close at every mesh time; its last column is the end-time line.

use super::{Row, in_cell, xyz};
use crate::integrate::{Goal, Settings, Stats, Status, Traced, trace, trace_sampled};
use crate::tracer::Tracer;
use rayon::prelude::*;
use serde::Serialize;

/// Columns (times) of the swept-surface mesh, at most, besides `t = 0`.
pub const MESH_COLUMNS: usize = 100;

/// The largest gap allowed between neighbouring rows of the surface at the end time (so between
/// points of the end-time line), as a share of W, at the default resolution.
pub const END_LINE_GAP: f64 = 0.01;
/// The largest gap allowed between neighbouring rows of the surface before the end time, as a
/// share of W, by default: faces of the mesh are at most this wide.
pub const MESH_GAP: f64 = 0.04;
/// The most tracers added to refine one species' surface.
pub const END_LINE_CAP: usize = 20_000;

/// The surface swept out by a species' release line: `points[r][c]` is where the tracer
/// released at `starts[r]` is at `t = times[c]`, as `(x, y, z)`. Rows are in release order and
/// hold the tracers asked for and those added to refine it; only tracers that reached the end
/// time are rows.
#[derive(Debug, Clone, Serialize)]
pub struct Surface {
    pub times: Vec<f64>,
    pub starts: Vec<f64>,
    pub points: Vec<Vec<[f64; 3]>>,
}

impl Surface {
    /// Rows that keep every face within `gap` in `(y, z)`: from the first, each next kept row
    /// is the farthest one still within `gap` of it at every time (the rows between lie in
    /// the face). The last row is always kept. With `gap >= MESH_GAP·W` the refined surface
    /// loses no row a face would need.
    pub fn merged_rows(&self, gap: f64) -> Vec<usize> {
        let n = self.points.len();
        let close = |a: usize, b: usize| {
            self.points[a]
                .iter()
                .zip(&self.points[b])
                .all(|(p, q)| self::gap(p, q) <= gap)
        };
        let mut rows = Vec::new();
        let mut r = 0;
        while r < n {
            rows.push(r);
            let mut next = r + 1;
            while next + 1 < n && close(r, next + 1) {
                next += 1;
            }
            r = next;
        }
        if n > 0 && rows.last() != Some(&(n - 1)) {
            rows.push(n - 1);
        }
        rows
    }

    /// Triangles over the rows `rows` (indices into [`Surface::points`]), as index triples into
    /// the vertices of those rows, row-major: two per quad between neighbouring kept rows and
    /// columns.
    pub fn triangles_over(&self, rows: usize) -> Vec<[usize; 3]> {
        let n = self.times.len();
        let mut t = Vec::with_capacity(2 * rows.saturating_sub(1) * n);
        for r in 1..rows {
            for c in 1..n {
                let (a, b) = ((r - 1) * n + c - 1, r * n + c - 1);
                t.push([a, b, b + 1]);
                t.push([a, b + 1, a + 1]);
            }
        }
        t
    }
}

fn gap(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (a[1] - b[1]).hypot(a[2] - b[2])
}

/// One tracer's surface row: where it is at every mesh time (the run's marks, then its end),
/// or `None` if its run failed.
fn surface_row(traced: &Traced<3>, stride: usize, last: usize, width: f64) -> Option<Row> {
    if traced.run.status != Status::Ok {
        return None;
    }
    let mut row: Vec<[f64; 3]> = traced
        .marks()
        .iter()
        .enumerate()
        .filter(|(j, _)| j * stride < last)
        .map(|(_, s)| xyz(s))
        .collect();
    row.push(xyz(&traced.run.state));
    row.iter().all(|p| in_cell(p, width)).then_some(row)
}

/// Runs a tracer to the end time with marks at the mesh times (every `stride` samples), and
/// its surface row. A run that ended well but whose path left the cell is `left-cell`.
pub(super) fn mesh_row(
    tracer: &Tracer,
    settings: &Settings,
    y0: f64,
    (t_end, dt): (f64, f64),
    (stride, last): (usize, usize),
    one_pass: bool,
) -> (Traced<3>, Option<Row>) {
    let mut t = if one_pass {
        trace_sampled::<3, 4>(tracer, y0, settings, Goal::Until(t_end), (dt, stride))
    } else {
        trace::<3, 4>(
            tracer,
            y0,
            settings,
            Goal::Until(t_end),
            Some(dt * stride as f64),
        )
    };
    let row = surface_row(&t, stride, last, tracer.cell().width);
    if row.is_none() && t.run.status == Status::Ok {
        t.run.status = Status::LeftCell;
    }
    (t, row)
}

/// Mesh columns: grid indices `0, stride, 2·stride, …` below `last`, then `last`.
pub(super) fn mesh_columns(last: usize) -> (usize, Vec<usize>) {
    let stride = last.div_ceil(MESH_COLUMNS).max(1);
    let mut cols: Vec<usize> = (0..last).step_by(stride).collect();
    cols.push(last);
    (stride, cols)
}

/// A refined surface: its rows, whether the cap stopped it, its work, the gaps it could not
/// close (neighbours whose release points are a rounding apart: the flow map jumps there) and
/// the added tracers whose runs failed.
pub(super) struct Refined {
    pub rows: Vec<(f64, Option<Row>)>,
    pub capped: bool,
    pub stats: Stats,
    pub gaps: usize,
    pub failed: usize,
}

/// Refines `rows` (release point, surface row or `None` for a failed run) by adding a tracer
/// midway between neighbours more than `end_gap·W` apart at the end time (or `gap·W` before
/// it), until none are or `cap` (at most [`END_LINE_CAP`]) tracers were added. The added
/// tracers are not sampled otherwise.
pub(super) fn refine(
    tracer: &Tracer,
    settings: &Settings,
    (t_end, dt): (f64, f64),
    (stride, last): (usize, usize),
    mut rows: Vec<(f64, Option<Row>)>,
    (cap, mesh_gap, end_gap): (usize, f64, f64),
) -> Refined {
    let limit = end_gap * tracer.cell().width;
    // The end-time line within `end_gap·W`, every earlier column within `gap·W`.
    let mesh = mesh_gap * tracer.cell().width;
    let far = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        let n = a.len().min(b.len());
        n > 0
            && (gap(&a[n - 1], &b[n - 1]) > limit
                || a[..n - 1].iter().zip(b).any(|(p, q)| gap(p, q) > mesh))
    };
    let mut added = 0;
    let mut stats = Stats::default();
    let mut failed = 0;
    let finish = |rows: Vec<(f64, Option<Row>)>, capped, stats, failed| {
        let gaps = rows
            .windows(2)
            .filter(|w| matches!((&w[0].1, &w[1].1), (Some(a), Some(b)) if far(a, b)))
            .count();
        Refined {
            rows,
            capped,
            stats,
            gaps,
            failed,
        }
    };
    loop {
        let mids: Vec<f64> = rows
            .windows(2)
            .filter_map(|w| match (&w[0], &w[1]) {
                ((y0, Some(a)), (y1, Some(b))) if far(a, b) => {
                    let m = 0.5 * (y0 + y1);
                    (m > *y0 && m < *y1).then_some(m)
                }
                _ => None,
            })
            .collect();
        if mids.is_empty() {
            return finish(rows, false, stats, failed);
        }
        // A pass larger than what the cap leaves is thinned evenly to fit, so that the budget
        // is spent (a whole pass refused left up to half of it unused).
        let room = cap.min(END_LINE_CAP) - added;
        if room == 0 {
            return finish(rows, true, stats, failed);
        }
        let capped = mids.len() > room;
        let mids: Vec<f64> = if capped {
            mids.iter()
                .step_by(mids.len().div_ceil(room))
                .copied()
                .collect()
        } else {
            mids
        };
        added += mids.len();
        let new: Vec<(f64, Option<Row>, Stats)> = mids
            .par_iter()
            .map(|&y0| {
                let (t, row) = mesh_row(tracer, settings, y0, (t_end, dt), (stride, last), false);
                (y0, row, t.run.stats)
            })
            .collect();
        for n in &new {
            stats += n.2;
        }
        failed += new.iter().filter(|n| n.1.is_none()).count();
        rows.extend(new.into_iter().map(|(y, r, _)| (y, r)));
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        if capped {
            return finish(rows, true, stats, failed);
        }
    }
}
