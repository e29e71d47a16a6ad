//! The accuracy-cost study: work against precision, where each method fails, and cost along the
//! sweep.

use super::{Area, DrawError, Legend, captioned, font, legend_mark, mesh, px, render};
use crate::export::palette::{GUIDE, method_style};
use crate::export::svg::PlotError;
use crate::integrate::{Method, Status};
use crate::study::{Row, StudyData};
use crate::tracer::Species;
use plotters::prelude::*;

/// The species, in order, that `has` says there is data for: one panel each.
fn species_with(has: impl Fn(Species) -> bool) -> Vec<Species> {
    Species::ALL.into_iter().filter(|s| has(*s)).collect()
}

/// A figure of one panel per species, side by side, each 470 pixels wide and `height` high,
/// captioned `caption(species)` at `caption_size`; `draw` fills a panel's area.
fn species_panels(
    figure: &str,
    height: u32,
    species: &[Species],
    (caption, caption_size): (impl Fn(Species) -> String, u32),
    mut draw: impl FnMut(&Area<'_>, Species) -> Result<(), DrawError>,
) -> Result<String, PlotError> {
    let n = species.len().max(1);
    render(figure, (470 * n as u32, height), |root| {
        for (area, &sp) in root.split_evenly((1, n)).iter().zip(species) {
            let area = captioned(area, 12, &caption(sp), caption_size)?;
            draw(&area, sp)?;
        }
        Ok(())
    })
}

/// Work-precision chart (as in DiffEqDevTools): median relative error against cost, log-log,
/// one line per method, one panel per species. `by_time` puts µs per loop on the x axis instead
/// of RHS evaluations.
pub fn work_precision_svg(data: &StudyData, by_time: bool) -> Result<String, PlotError> {
    let species = species_with(|s| data.rows.iter().any(|r| r.species == s));
    let cost = |r: &Row| {
        if by_time {
            r.mean_micros
        } else {
            r.mean_rhs_evals
        }
    };
    let floor = 1e-16;
    let xs: Vec<f64> = data.rows.iter().map(cost).filter(|c| *c > 0.0).collect();
    let (xlo, xhi) = (
        xs.iter().cloned().fold(f64::INFINITY, f64::min) / 1.5,
        xs.iter().cloned().fold(0.0, f64::max) * 1.5,
    );
    species_panels(
        "work-precision",
        470,
        &species,
        (|sp: Species| format!("{} tracers", sp.name()), 18),
        |area, sp| {
            let mut chart = ChartBuilder::on(area)
                .x_label_area_size(px(42))
                .y_label_area_size(px(62))
                .build_cartesian_2d((xlo..xhi).log_scale(), (floor..1.0).log_scale())?;
            let mut legend = Legend::default();
            mesh(&mut chart)
                .x_desc(if by_time {
                    "µs per loop"
                } else {
                    "RHS evaluations per loop"
                })
                .y_desc("median relative error of the period")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(font(12))
                .axis_desc_style(font(14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            for m in Method::ALL {
                let mut pts: Vec<(f64, f64)> = data
                    .rows
                    .iter()
                    .filter(|r| r.species == sp && r.method == m)
                    .filter_map(|r| r.median_rel_error.map(|err| (cost(r), err.max(floor))))
                    .filter(|p| p.0 > 0.0)
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (colour, dashed) = method_style(m);
                let style = colour.stroke_width(2);
                let series = if dashed {
                    chart.draw_series(DashedLineSeries::new(pts.clone(), px(7), px(4), style))
                } else {
                    chart.draw_series(LineSeries::new(pts.clone(), style))
                }?;
                legend.add(series, m.name(), legend_mark(colour));
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, px(3), colour.filled())))?;
            }
            legend.draw(&mut chart, 12, SeriesLabelPosition::LowerLeft)?;
            Ok(())
        },
    )
}

/// The width in pixels of the stability chart's row labels, left of its axis.
const LABEL_AREA: u32 = 130;

/// Stability chart: for each method and tolerance (rows) and each start `ỹ` (columns), where the
/// run fails: red where its status is not ok, orange where its error exceeds 100 times its
/// tolerance (for rk4, 10 times its median error; see `study::failure_threshold`). Dashed lines
/// mark the singular and zero points.
pub fn stability_svg(data: &StudyData) -> Result<String, PlotError> {
    let species = species_with(|s| data.rows.iter().any(|r| r.species == s));
    let configs: Vec<(Method, f64)> = {
        let mut v: Vec<(Method, f64)> = Vec::new();
        for r in &data.rows {
            if !v.iter().any(|c| c.0 == r.method && c.1 == r.tolerance) {
                v.push((r.method, r.tolerance));
            }
        }
        v
    };
    let rows = configs.len().max(1) as f64;
    let ph = (rows as u32) * 9 + 90;
    render(
        "stability",
        (900, ph * species.len().max(1) as u32),
        |root| {
            for (area, sp) in root
                .split_evenly((species.len().max(1), 1))
                .iter()
                .zip(&species)
            {
                let (area_x, area_y) = area.get_base_pixel();
                let caption = format!(
                    "where each method fails: {} tracers (red: no result; orange: error > 100 × rtol, rk4: > 10 × its median)",
                    sp.name()
                );
                let chart_area = captioned(area, 8, &caption, 15)?;
                let mut chart = ChartBuilder::on(&chart_area)
                    .x_label_area_size(px(36))
                    .y_label_area_size(px(LABEL_AREA))
                    .build_cartesian_2d(0.0..data.width, 0.0..rows)?;
                mesh(&mut chart)
                    .disable_mesh()
                    .disable_y_axis()
                    .x_desc("ỹ (start on z̃ = 1/2)")
                    .x_label_formatter(&|v| format!("{v:.1}"))
                    .label_style(font(12))
                    .draw()?;
                for (k, (m, tol)) in configs.iter().enumerate() {
                    let y = rows - k as f64 - 0.5;
                    let label = if m.is_fixed_step() {
                        format!("{} h={tol}", m.name())
                    } else {
                        format!("{} {tol:.0e}", m.name())
                    };
                    let (x, y_at) = chart.backend_coord(&(0.0, y + 0.35));
                    area.draw(&Text::new(
                        label,
                        (x - px(LABEL_AREA as i32 - 4) - area_x, y_at - area_y),
                        font(9),
                    ))?;
                    if k % 2 == 0 {
                        chart.draw_series([Rectangle::new(
                            [(0.0, y - 0.5), (data.width, y + 0.5)],
                            RGBColor(245, 245, 245).filled(),
                        )])?;
                    }
                    let Some(row) = data
                        .rows
                        .iter()
                        .find(|r| r.species == *sp && r.method == *m && r.tolerance == *tol)
                    else {
                        continue;
                    };
                    let dy = data.width / (2.0 * row.points.len().max(1) as f64);
                    chart.draw_series(row.points.iter().filter(|p| p.failed).map(|p| {
                        let colour = if p.status != Status::Ok {
                            RGBColor(210, 20, 20)
                        } else {
                            RGBColor(245, 150, 0)
                        };
                        Rectangle::new(
                            [(p.y0 - dy, y - 0.45), (p.y0 + dy, y + 0.45)],
                            colour.filled(),
                        )
                    }))?;
                }
                if let Some((_, pts)) = data.singular_points.iter().find(|(s, _)| s == sp) {
                    for &x in pts {
                        chart.draw_series(DashedLineSeries::new(
                            [(x, 0.0), (x, rows)],
                            px(4),
                            px(4),
                            GUIDE.stroke_width(1),
                        ))?;
                    }
                }
                chart.draw_series(LineSeries::new(
                    [(0.0, 0.0), (0.0, rows)],
                    BLACK.stroke_width(1),
                ))?;
            }
            Ok(())
        },
    )
}

/// Cost along the sweep: RHS evaluations per loop against the start `ỹ` for each adaptive method
/// at one tolerance, one panel per species (log scale), showing where the methods slow down.
pub fn cost_along_y_svg(data: &StudyData, rtol: f64) -> Result<String, PlotError> {
    let species = species_with(|s| data.rows.iter().any(|r| r.species == s));
    let rows: Vec<&Row> = data
        .rows
        .iter()
        .filter(|r| !r.method.is_fixed_step() && (r.tolerance / rtol - 1.0).abs() < 1e-9)
        .collect();
    let hi = rows
        .iter()
        .flat_map(|r| r.points.iter().map(|p| p.rhs_evals as f64))
        .fold(10.0, f64::max)
        * 1.5;
    species_panels(
        "cost",
        420,
        &species,
        (
            |sp: Species| format!("{} tracers, rtol {rtol:.0e}", sp.name()),
            17,
        ),
        |area, sp| {
            let mut chart = ChartBuilder::on(area)
                .x_label_area_size(px(40))
                .y_label_area_size(px(58))
                .build_cartesian_2d(0.0..data.width, (50.0..hi).log_scale())?;
            let mut legend = Legend::default();
            mesh(&mut chart)
                .x_desc("ỹ (start on z̃ = 1/2)")
                .y_desc("RHS evaluations per loop")
                .y_label_formatter(&|v| format!("{v:.0}"))
                .label_style(font(12))
                .axis_desc_style(font(14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            for r in rows.iter().filter(|r| r.species == sp) {
                let (colour, dashed) = method_style(r.method);
                let pts: Vec<(f64, f64)> = r
                    .points
                    .iter()
                    .filter(|p| p.rhs_evals > 0)
                    .map(|p| (p.y0, p.rhs_evals as f64))
                    .collect();
                let style = colour.stroke_width(2);
                let series = if dashed {
                    chart.draw_series(DashedLineSeries::new(pts, px(7), px(4), style))
                } else {
                    chart.draw_series(LineSeries::new(pts, style))
                }?;
                legend.add(series, r.method.name(), legend_mark(colour));
            }
            legend.draw(&mut chart, 12, SeriesLabelPosition::UpperMiddle)?;
            Ok(())
        },
    )
}

/// The approach study (where methods fail): relative error of the period against the distance
/// of the start from its singular or grazing point, log-log, one panel per species, for each
/// method at the tolerance nearest 1e-10 (rk4 at the step nearest 0.01). Dots are `ok` results
/// within their allowance, crosses `ok` results beyond it (silently wrong); flagged results
/// are not drawn.
pub fn approach_svg(data: &StudyData) -> Result<String, PlotError> {
    let species = species_with(|s| data.approach.iter().any(|p| p.species == s));
    // The tolerance drawn for each method.
    let chosen: Vec<(Method, f64)> = Method::ALL
        .into_iter()
        .filter_map(|m| {
            let target: f64 = if m.is_fixed_step() { 1e-2 } else { 1e-10 };
            data.approach
                .iter()
                .filter(|p| p.method == m)
                .map(|p| p.tolerance)
                .min_by(|a, b| {
                    (a.ln() - target.ln())
                        .abs()
                        .total_cmp(&(b.ln() - target.ln()).abs())
                })
                .map(|t| (m, t))
        })
        .collect();
    let floor = 1e-17;
    species_panels(
        "approach",
        470,
        &species,
        (|sp: Species| format!("{} tracers: approach", sp.name()), 18),
        |area, sp| {
            let mut chart = ChartBuilder::on(area)
                .x_label_area_size(px(42))
                .y_label_area_size(px(62))
                .build_cartesian_2d((1e-12..0.2).log_scale(), (floor..10.0).log_scale())?;
            let mut legend = Legend::default();
            mesh(&mut chart)
                .x_desc("distance of the start from its point")
                .y_desc("relative error of the period")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(font(12))
                .axis_desc_style(font(14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            for &(m, tol) in &chosen {
                let (colour, _) = method_style(m);
                let pts: Vec<_> = data
                    .approach
                    .iter()
                    .filter(|p| p.species == sp && p.method == m && p.tolerance == tol)
                    .filter_map(|p| p.rel_error.map(|r| (p, r.max(floor))))
                    .collect();
                let label = if m.is_fixed_step() {
                    format!("{} h={tol}", m.name())
                } else {
                    format!("{} {tol:.0e}", m.name())
                };
                legend.add(
                    chart.draw_series(pts.iter().filter(|(p, _)| !p.silently_wrong).map(
                        |(p, r)| Circle::new((p.start.distance, *r), px(3), colour.filled()),
                    ))?,
                    label,
                    legend_mark(colour),
                );
                chart.draw_series(pts.iter().filter(|(p, _)| p.silently_wrong).map(|(p, r)| {
                    Cross::new((p.start.distance, *r), px(5), colour.stroke_width(2))
                }))?;
            }
            // What the marks mean, in black beneath the methods.
            legend.add(
                chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?,
                "ok, within its allowance",
                |(x, y)| Circle::new((x + px(10), y), px(3), BLACK.filled()),
            );
            legend.add(
                chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?,
                "ok, beyond it: silently wrong",
                |(x, y)| Cross::new((x + px(10), y), px(5), BLACK.stroke_width(2)),
            );
            legend.add(
                chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?,
                "flagged (not ok): not drawn",
                |(x, y)| PathElement::new(vec![(x, y)], WHITE),
            );
            // Lower left: no start comes that close with so small an error.
            legend.draw(&mut chart, 12, SeriesLabelPosition::LowerLeft)?;
            Ok(())
        },
    )
}

/// `error-bars.svg`: per species, every method's error bar against its true error at
/// `study::BAR_RTOL`, on the approach starts (circles) and the sweep (squares); the diagonal,
/// where the bar equals the error, dashed. Marks below it are `ok` results outside their bar.
pub fn error_bars_svg(data: &StudyData) -> Result<String, PlotError> {
    let species = species_with(|s| data.error_bars.iter().any(|p| p.species == s));
    let floor = 1e-18;
    let (lo, hi) = (1e-18, 1.0);
    species_panels(
        "error-bars",
        500,
        &species,
        (
            |sp: Species| format!("{} tracers: error bar against error", sp.name()),
            17,
        ),
        |area, sp| {
            let mut chart = ChartBuilder::on(area)
                .x_label_area_size(px(42))
                .y_label_area_size(px(62))
                .build_cartesian_2d((lo..hi).log_scale(), (lo..hi).log_scale())?;
            let mut legend = Legend::default();
            mesh(&mut chart)
                .x_desc("true error of the period (closed form)")
                .y_desc("period_error, the bar")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(font(12))
                .axis_desc_style(font(14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            legend.add(
                chart.draw_series(DashedLineSeries::new(
                    [(lo, lo), (hi, hi)],
                    px(6),
                    px(4),
                    BLACK.stroke_width(1),
                ))?,
                "bar = error",
                legend_mark(BLACK),
            );
            for m in Method::ALL {
                let (colour, _) = method_style(m);
                let pts: Vec<(f64, f64, bool)> = data
                    .error_bars
                    .iter()
                    .filter(|p| p.species == sp && p.method == m && p.status == Status::Ok)
                    .filter_map(|p| {
                        Some((
                            p.error?.clamp(floor, hi),
                            p.period_error?.clamp(floor, hi),
                            p.starts == "approach",
                        ))
                    })
                    .collect();
                legend.add(
                    chart.draw_series(
                        pts.iter()
                            .filter(|p| p.2)
                            .map(|p| Circle::new((p.0, p.1), px(3), colour.filled())),
                    )?,
                    m.name(),
                    legend_mark(colour),
                );
                chart.draw_series(pts.iter().filter(|p| !p.2).map(|p| {
                    EmptyElement::at((p.0, p.1))
                        + Rectangle::new([(-px(3), -px(3)), (px(3), px(3))], colour.stroke_width(1))
                }))?;
            }
            legend.add(
                chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?,
                "approach starts",
                |(x, y)| Circle::new((x + px(10), y), px(3), BLACK.filled()),
            );
            legend.add(
                chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?,
                "sweep (squares)",
                |(x, y)| {
                    Rectangle::new(
                        [(x + px(8), y - px(2)), (x + px(12), y + px(2))],
                        BLACK.filled(),
                    )
                },
            );
            legend.draw(&mut chart, 11, SeriesLabelPosition::UpperLeft)?;
            Ok(())
        },
    )
}
