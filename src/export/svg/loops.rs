//! Figure 15 and the drift beside it: a loop quantity against the start `ỹ`.

use super::{Legend, captioned, font, legend_mark, mesh, px, render};
use crate::export::palette::{GUIDE, species_colour};
use crate::export::svg::PlotError;
use crate::loops::LoopsData;
use crate::tracer::Species;
use plotters::prelude::*;

/// Splits a curve into runs that stay at or below `top`, ending each run where it leaves.
fn clipped_runs(points: &[(f64, Option<f64>)], top: f64) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for &(x, y) in points {
        match y {
            Some(y) if y <= top => {
                if let Some((px, py)) = prev
                    && run.is_empty()
                    && py > top
                {
                    run.push((px + (x - px) * (py - top) / (py - y), top));
                }
                run.push((x, y));
            }
            Some(y) => {
                if let (Some(&(px, py)), Some(_)) = (run.last(), prev) {
                    run.push((px + (x - px) * (top - py) / (y - py), top));
                }
                if !run.is_empty() {
                    runs.push(std::mem::take(&mut run));
                }
            }
            None => {
                if !run.is_empty() {
                    runs.push(std::mem::take(&mut run));
                }
            }
        }
        prev = y.map(|y| (x, y));
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// A vertical dot-dashed line from `y0` to `y1` at `x`, as short segments.
fn dot_dash(x: f64, y0: f64, y1: f64) -> Vec<Vec<(f64, f64)>> {
    // Shares of the line: a dash, a gap, a dot, a gap. The pattern is counted, not stepped,
    // so that the loop ends for any length (a share of a subnormal length rounds to 0).
    let (dash, gap, dot): (f64, f64, f64) = (0.04, 0.02, 0.008);
    let pattern = dash + gap + dot + gap;
    let at = |share: f64| (y0 + share * (y1 - y0)).min(y1);
    let mut out = Vec::new();
    for k in 0..(1.0 / pattern).ceil() as usize {
        let start = k as f64 * pattern;
        out.push(vec![(x, at(start)), (x, at(start + dash))]);
        let dot_at = start + dash + gap;
        if dot_at < 1.0 {
            out.push(vec![(x, at(dot_at)), (x, at(dot_at + dot))]);
        }
    }
    out
}

/// What a loop chart shows against the start `ỹ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopQuantity {
    /// Figure 15.
    Period,
    /// The mean downslope speed `Δx/T` of each loop.
    Drift,
}

/// Figure 15 (or the drift beside it): a loop quantity against start `ỹ` for each species,
/// `ỹ_A` and `ỹ_C` dashed, the cell centre dot-dashed.
pub fn loops_svg(
    data: &LoopsData,
    title: &str,
    quantity: LoopQuantity,
) -> Result<String, PlotError> {
    let top = match quantity {
        LoopQuantity::Period => data.period_axis_max,
        LoopQuantity::Drift => 1.0,
    };
    render("loops", (900, 560), |root| {
        let area = captioned(root, 14, title, 20)?;
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(px(44))
            .y_label_area_size(px(56))
            .build_cartesian_2d(0.0..data.width, 0.0..top)?;
        mesh(&mut chart)
            .disable_mesh()
            .x_desc("ỹ (start on z̃ = 1/2)")
            .y_desc(match quantity {
                LoopQuantity::Period => "loop period t̃",
                LoopQuantity::Drift => {
                    "mean downslope speed Δx̃/T̃ (units of u*, the surface speed of (7.4))"
                }
            })
            .label_style(font(14))
            .axis_desc_style(font(17))
            .draw()?;
        if let Some(w) = &data.wave {
            for (x, name) in [(w.xi_a, "ỹ_A"), (w.xi_c, "ỹ_C")] {
                chart.draw_series(DashedLineSeries::new(
                    [(x, 0.0), (x, top)],
                    px(8),
                    px(6),
                    GUIDE.stroke_width(1),
                ))?;
                chart.draw_series([Text::new(name, (x + 0.01, top * 0.97), font(15))])?;
            }
        }
        for seg in dot_dash(0.5 * data.width, 0.0, top) {
            chart.draw_series(LineSeries::new(seg, GUIDE.stroke_width(1)))?;
        }
        let mut legend = Legend::default();
        for sp in Species::ALL {
            let mut pts: Vec<(f64, Option<f64>)> = data
                .results
                .iter()
                .filter(|r| r.species == sp)
                .map(|r| {
                    (
                        r.y0,
                        match quantity {
                            LoopQuantity::Period => r.period,
                            LoopQuantity::Drift => r.drift,
                        },
                    )
                })
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let colour = species_colour(sp);
            for (i, run) in clipped_runs(&pts, top).into_iter().enumerate() {
                let series = chart.draw_series(LineSeries::new(run, colour.stroke_width(2)))?;
                if i == 0 {
                    legend.add(series, sp.name(), legend_mark(colour));
                }
            }
        }
        legend.draw(&mut chart, 15, SeriesLabelPosition::Coordinate(110, 30))?;
        Ok(())
    })
}
