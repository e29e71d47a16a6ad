//! The released line's charts: its downslope spread against its ballistic limit, its length
//! (the stretching of the filo pastry) and its layers, per species, against time.

use super::{Legend, font, legend_mark, mesh, px, render, titled};
use crate::export::palette::species_colour;
use crate::export::svg::PlotError;
use crate::line::{LineTime, SpeciesLine};
use plotters::prelude::*;

/// Which chart of the released line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineChart {
    /// `dispersion.svg`: `σ_x(t)/t`, the ballistic limit dashed.
    Dispersion,
    /// `stretching.svg`: `L(t)` in the cross-section (solid) and in 3-D (dashed), log axis.
    Stretching,
    /// `layers.svg`: crossings of each species' probe.
    Layers,
}

/// The chart's values of one species over time.
fn series(l: &SpeciesLine, chart: LineChart, three_d: bool) -> Vec<(f64, f64)> {
    let value = |t: &LineTime| match chart {
        LineChart::Dispersion => t.x_std / t.t,
        LineChart::Stretching if three_d => t.length_3d,
        LineChart::Stretching => t.length_2d,
        LineChart::Layers => t.layers as f64,
    };
    l.times
        .iter()
        .filter(|t| chart != LineChart::Dispersion || t.t > 0.0)
        .map(|t| (t.t, value(t)))
        .filter(|p| p.1.is_finite() && (chart != LineChart::Stretching || p.1 > 0.0))
        .collect()
}

/// One of the line's charts, every species on it.
pub fn line_svg(lines: &[SpeciesLine], chart: LineChart, title: &str) -> Result<String, PlotError> {
    let t_end = lines
        .iter()
        .filter_map(|l| l.times.last().map(|t| t.t))
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut values: Vec<f64> = lines
        .iter()
        .flat_map(|l| {
            let mut v: Vec<f64> = series(l, chart, false).into_iter().map(|p| p.1).collect();
            if chart == LineChart::Stretching {
                v.extend(series(l, chart, true).into_iter().map(|p| p.1));
            }
            if chart == LineChart::Dispersion {
                v.extend(l.ballistic_limit);
            }
            v
        })
        .collect();
    values.retain(|v| v.is_finite());
    let hi = values.iter().copied().fold(0.0, f64::max);
    let lo = values
        .iter()
        .copied()
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let (name, y_desc) = match chart {
        LineChart::Dispersion => ("dispersion", "σ_x(t)/t (u*/Ω per unit t̃)"),
        LineChart::Stretching => ("stretching", "line length L(t) (log scale)"),
        LineChart::Layers => ("layers", "layers: crossings of the probe ỹ = const"),
    };
    render(name, (900, 560), |root| {
        let root = titled(root, title, 18)?;
        let x = 0.0..t_end;
        macro_rules! draw {
            ($chart:expr) => {{
                let mut c = $chart;
                let mut legend = Legend::default();
                mesh(&mut c)
                    .disable_mesh()
                    .x_desc("t̃ (rotation units 1/Ω)")
                    .y_desc(y_desc)
                    .label_style(font(14))
                    .axis_desc_style(font(16))
                    .draw()?;
                for l in lines {
                    let colour = species_colour(l.species);
                    let label = match chart {
                        LineChart::Dispersion => format!("{} σ_x/t", l.species.name()),
                        LineChart::Stretching => {
                            format!("{} L, cross-section, outside the cores", l.species.name())
                        }
                        LineChart::Layers => {
                            format!("{} (probe ỹ = {:.3})", l.species.name(), l.probe_y)
                        }
                    };
                    legend.add(
                        c.draw_series(LineSeries::new(
                            series(l, chart, false),
                            colour.stroke_width(2),
                        ))?,
                        label,
                        legend_mark(colour),
                    );
                    if chart == LineChart::Stretching {
                        legend.add(
                            c.draw_series(DashedLineSeries::new(
                                series(l, chart, true),
                                px(6),
                                px(4),
                                colour.stroke_width(1),
                            ))?,
                            format!("{} L, 3-D (dashed)", l.species.name()),
                            legend_mark(colour),
                        );
                    }
                    if let (LineChart::Dispersion, Some(limit)) = (chart, l.ballistic_limit) {
                        legend.add(
                            c.draw_series(DashedLineSeries::new(
                                [(0.0, limit), (t_end, limit)],
                                px(6),
                                px(4),
                                colour.stroke_width(1),
                            ))?,
                            format!(
                                "{} ballistic limit σ_U = {limit:.4e} (dashed)",
                                l.species.name()
                            ),
                            legend_mark(colour),
                        );
                    }
                }
                let corner = if chart == LineChart::Dispersion {
                    SeriesLabelPosition::UpperRight
                } else {
                    SeriesLabelPosition::UpperLeft
                };
                legend.draw(&mut c, 13, corner)?;
            }};
        }
        let builder = |root| {
            let mut b = ChartBuilder::on(root);
            b.margin(px(14))
                .x_label_area_size(px(44))
                .y_label_area_size(px(70));
            b
        };
        if chart == LineChart::Stretching && lo.is_finite() && hi > lo {
            draw!(builder(&root).build_cartesian_2d(x, (0.8 * lo..1.25 * hi).log_scale())?);
        } else {
            let top = if hi > 0.0 { 1.15 * hi } else { 1.0 };
            draw!(builder(&root).build_cartesian_2d(x, 0.0..top)?);
        }
        Ok(())
    })
}
