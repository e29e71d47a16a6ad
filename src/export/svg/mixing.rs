//! The mixing charts: the recirculation-time distribution, residence by region against the
//! start (a companion of figure 15), and every measure over a family of `Λ` or of mixes.

use super::{Legend, captioned, font, legend_mark, mesh, px, render, titled};
use crate::export::palette::{GUIDE, region_colour, species_colour};
use crate::export::svg::PlotError;
use crate::mixing::{FlowMixing, MixingData, RegionKey};
use crate::tracer::Species;
use plotters::prelude::*;

/// `recirculation.svg`: per species, the flux-weighted density of loop periods in `log10 T`
/// (left) and its cumulative share (right), with the mean recirculation time `τ_c` dashed.
pub fn recirculation_svg(d: &MixingData, title: &str) -> Result<String, PlotError> {
    let species: Vec<_> = d.flow.species.iter().filter(|s| s.rtd.is_some()).collect();
    let (mut lo, mut hi, mut top) = (f64::INFINITY, 0.0f64, 0.0f64);
    for s in &species {
        let r = s.rtd.as_ref().expect("filtered");
        if let (Some(a), Some(b)) = (r.edges.first(), r.edges.last()) {
            lo = lo.min(*a);
            hi = hi.max(*b);
        }
        top = r.density.iter().copied().fold(top, f64::max);
    }
    if !(lo.is_finite() && hi > lo) {
        (lo, hi, top) = (1.0, 10.0, 1.0);
    }
    render("recirculation", (1200, 520), |root| {
        let root = titled(root, title, 20)?;
        let panels = root.split_evenly((1, 2));
        for (i, panel) in panels.iter().enumerate() {
            let cumulative = i == 1;
            let y_top = if cumulative { 1.0 } else { 1.1 * top };
            let mut chart = ChartBuilder::on(panel)
                .margin(px(14))
                .x_label_area_size(px(44))
                .y_label_area_size(px(60))
                .build_cartesian_2d((lo..hi).log_scale(), 0.0..y_top)?;
            let mut legend = Legend::default();
            mesh(&mut chart)
                .disable_mesh()
                .x_desc("loop period t̃ (log scale)")
                .y_desc(if cumulative {
                    "share of the flux with period ≤ t̃"
                } else {
                    "flux-weighted density per decade"
                })
                .label_style(font(14))
                .axis_desc_style(font(16))
                .draw()?;
            for s in &species {
                let r = s.rtd.as_ref().expect("filtered");
                let colour = species_colour(s.species);
                let pts: Vec<(f64, f64)> = if cumulative {
                    r.edges
                        .iter()
                        .copied()
                        .zip(r.cumulative.iter().copied())
                        .collect()
                } else {
                    r.edges
                        .windows(2)
                        .zip(&r.density)
                        .flat_map(|(w, &p)| [(w[0], p), (w[1], p)])
                        .collect()
                };
                legend.add(
                    chart.draw_series(LineSeries::new(pts, colour.stroke_width(2)))?,
                    format!(
                        "{} (τ = {:.4})",
                        s.species.name(),
                        s.mean_recirculation_time
                    ),
                    legend_mark(colour),
                );
                let tau = s.mean_recirculation_time;
                if tau > lo && tau < hi {
                    chart.draw_series(DashedLineSeries::new(
                        [(tau, 0.0), (tau, y_top)],
                        px(6),
                        px(5),
                        colour.stroke_width(1),
                    ))?;
                }
            }
            let position = if cumulative {
                SeriesLabelPosition::LowerRight
            } else {
                SeriesLabelPosition::UpperRight
            };
            legend.draw(&mut chart, 14, position)?;
        }
        Ok(())
    })
}

/// `residence.svg`: for each species, the share of its loop period spent in each region
/// against the start `ỹ0` (figure 15's axis), `ỹ_A` and `ỹ_C` dashed.
pub fn residence_svg(d: &MixingData, title: &str) -> Result<String, PlotError> {
    let width = d.flow.flow.width;
    let n = d.residence.len().max(1);
    render("residence", (900, 300 * n as u32 + 40), |root| {
        let root = titled(root, title, 20)?;
        let panels = root.split_evenly((n, 1));
        for (panel, res) in panels.iter().zip(&d.residence) {
            let area = captioned(panel, 10, res.species.name(), 16)?;
            let mut chart = ChartBuilder::on(&area)
                .x_label_area_size(px(36))
                .y_label_area_size(px(56))
                .build_cartesian_2d(0.0..width, 0.0..1.0)?;
            let mut legend = Legend::default();
            mesh(&mut chart)
                .disable_mesh()
                .x_desc("ỹ0 (start on z̃ = 1/2)")
                .y_desc("share of the period")
                .label_style(font(13))
                .axis_desc_style(font(15))
                .draw()?;
            if let Some(w) = &d.flow.wave {
                for x in [w.xi_a, w.xi_c] {
                    chart.draw_series(DashedLineSeries::new(
                        [(x, 0.0), (x, 1.0)],
                        px(8),
                        px(6),
                        GUIDE.stroke_width(1),
                    ))?;
                }
            }
            for key in RegionKey::REGIONS {
                let colour = region_colour(key);
                let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for (y, l) in res.y0.iter().zip(&res.loops) {
                    match l {
                        Some(l) if l.period > 0.0 => runs
                            .last_mut()
                            .expect("one run")
                            .push((*y, l.time.get(key) / l.period)),
                        _ => runs.push(Vec::new()),
                    }
                }
                let mut first = true;
                for run in runs.into_iter().filter(|r| !r.is_empty()) {
                    let s = chart.draw_series(LineSeries::new(run, colour.stroke_width(2)))?;
                    if first {
                        legend.add(s, key.name().replace('_', " "), legend_mark(colour));
                        first = false;
                    }
                }
            }
            legend.draw(&mut chart, 12, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })
}

/// What a family chart puts along its axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FamilyAxis {
    /// `Λ`, on a log scale.
    Lambda,
    /// The small-particle fraction.
    Mix,
}

/// `mixing-vs-lambda.svg` / `mixing-vs-mix.svg`: four panels over the family, (a) each
/// species' mean recirculation time, (b) each species' mean downslope speed less the bulk's
/// 3/5 and `ΔU`, (c) the intensity of segregation and the surface and base shares of small
/// grains, (d) each region's share of the cell. `Λ = ∞` (figure 11a's flat state) has no
/// place on a log axis and is named in the title instead.
pub fn family_svg(
    members: &[&FlowMixing],
    axis: FamilyAxis,
    title: &str,
) -> Result<String, PlotError> {
    let x_of = |m: &FlowMixing| match axis {
        FamilyAxis::Lambda => m.flow.lambda,
        FamilyAxis::Mix => m.flow.small_fraction,
    };
    let finite: Vec<&FlowMixing> = members
        .iter()
        .copied()
        .filter(|m| x_of(m).is_finite())
        .collect();
    let xs: Vec<f64> = finite.iter().map(|m| x_of(m)).collect();
    let (mut lo, mut hi) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(0.0f64, f64::max),
    );
    if !(lo.is_finite() && hi > lo) {
        (lo, hi) = (0.5 * lo.max(1e-3), 2.0 * hi.max(1e-3));
    }
    let x_desc = match axis {
        FamilyAxis::Lambda => "Λ (log scale)",
        FamilyAxis::Mix => "small-particle fraction",
    };
    type Series = (String, RGBColor, Vec<(f64, f64)>);
    let line = |name: &str, colour: RGBColor, f: &dyn Fn(&FlowMixing) -> Option<f64>| -> Series {
        (
            name.to_string(),
            colour,
            finite
                .iter()
                .filter_map(|m| f(m).filter(|v| v.is_finite()).map(|v| (x_of(m), v)))
                .collect(),
        )
    };
    let species_line = |sp: Species, f: &dyn Fn(&crate::mixing::SpeciesMixing) -> f64| {
        line(sp.name(), species_colour(sp), &|m: &FlowMixing| {
            m.species.iter().find(|s| s.species == sp).map(f)
        })
    };
    let panels: Vec<(&str, Vec<Series>)> = vec![
        (
            "(a) mean recirculation time τ_c = A_c/Q_c",
            Species::ALL
                .iter()
                .map(|&sp| species_line(sp, &|s| s.mean_recirculation_time))
                .collect(),
        ),
        (
            "(b) mean downslope speed ū_c - 3/5, and ΔU = ū_l - ū_s",
            Species::ALL
                .iter()
                .map(|&sp| species_line(sp, &|s| s.mean_downslope_speed - 0.6))
                .chain([line("ΔU", RGBColor(200, 40, 40), &|m| {
                    Some(m.longitudinal_segregation_rate)
                })])
                .collect(),
        ),
        (
            "(c) intensity of segregation; small share of surface, base",
            vec![
                line("intensity I", RGBColor(200, 40, 40), &|m| {
                    Some(m.field.intensity_of_segregation)
                }),
                line("surface", RGBColor(230, 150, 0), &|m| {
                    Some(m.field.surface_small_fraction)
                }),
                line("base", RGBColor(90, 60, 160), &|m| {
                    Some(m.field.base_small_fraction)
                }),
            ],
        ),
        (
            "(d) share of the cell by region",
            RegionKey::REGIONS
                .iter()
                .map(|&k| {
                    line(&k.name().replace('_', " "), region_colour(k), &|m| {
                        Some(m.field.regions.get(k).area / m.flow.width)
                    })
                })
                .collect(),
        ),
    ];
    render("mixing-family", (1200, 900), |root| {
        let root = titled(root, title, 20)?;
        let areas = root.split_evenly((2, 2));
        for (area, (caption, series)) in areas.iter().zip(&panels) {
            let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
            for (_, _, pts) in series {
                for &(_, v) in pts {
                    y0 = y0.min(v);
                    y1 = y1.max(v);
                }
            }
            if !(y0.is_finite() && y1 > y0) {
                let c = if y0.is_finite() { y0 } else { 0.0 };
                (y0, y1) = (c - 1.0, c + 1.0);
            }
            let pad = 0.06 * (y1 - y0);
            let (y0, y1) = (y0 - pad, y1 + pad);
            macro_rules! draw {
                ($chart:expr) => {{
                    let mut chart = $chart;
                    let mut legend = Legend::default();
                    mesh(&mut chart)
                        .disable_mesh()
                        .x_desc(x_desc)
                        .label_style(font(12))
                        .axis_desc_style(font(14))
                        .draw()?;
                    for (name, colour, pts) in series {
                        legend.add(
                            chart.draw_series(LineSeries::new(
                                pts.clone(),
                                colour.stroke_width(2),
                            ))?,
                            name.clone(),
                            legend_mark(*colour),
                        );
                        chart.draw_series(
                            pts.iter().map(|&p| Circle::new(p, px(3), colour.filled())),
                        )?;
                    }
                    legend.draw(&mut chart, 12, SeriesLabelPosition::UpperRight)?;
                }};
            }
            let area = captioned(area, 10, caption, 15)?;
            let mut builder = ChartBuilder::on(&area);
            builder.x_label_area_size(px(36)).y_label_area_size(px(64));
            match axis {
                FamilyAxis::Lambda => {
                    draw!(builder.build_cartesian_2d((lo..hi).log_scale(), y0..y1)?)
                }
                FamilyAxis::Mix => draw!(builder.build_cartesian_2d(lo..hi, y0..y1)?),
            }
        }
        Ok(())
    })
}
