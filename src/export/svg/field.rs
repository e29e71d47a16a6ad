//! Figures 11 and 12(b): `φ^s` over the cell, one panel per `Λ`.

use super::{Area, font, mesh, px, render, tick_size, titled};
use crate::export::palette::{EYE, LEAD, SHOCK, phi_colour};
use crate::export::svg::PlotError;
use crate::field::{FieldData, Panel, PanelData};
use crate::wave::Boundary;
use plotters::prelude::*;
use plotters::style::text_anchor;

fn draw_panel(area: &Area<'_>, data: &PanelData, width: f64) -> Result<(), super::DrawError> {
    // The caption stands clear of the cell's top, where B sits on the surface.
    let area = titled(area, &data.label, 20)?;
    let mut chart = ChartBuilder::on(&area)
        .margin(px(10))
        .margin_top(px(14))
        .x_label_area_size(px(38))
        .y_label_area_size(px(42))
        .build_cartesian_2d(0.0..width, 0.0..1.0)?;
    mesh(&mut chart)
        .disable_mesh()
        .x_desc("ỹ")
        .y_desc("z̃")
        .x_labels(8)
        .y_labels(6)
        .label_style(font(13))
        .axis_desc_style(font(17))
        .draw()?;
    match &data.panel {
        Panel::Flat { small_fraction, .. } => {
            let f = *small_fraction;
            chart.draw_series([
                Rectangle::new([(0.0, 0.0), (width, f)], phi_colour(1.0).filled()),
                Rectangle::new([(0.0, f), (width, 1.0)], phi_colour(0.0).filled()),
            ])?;
            chart.draw_series(LineSeries::new(
                [(0.0, f), (width, f)],
                SHOCK.stroke_width(3),
            ))?;
        }
        Panel::Wave { wave, .. } => {
            for (poly, phi) in wave.region_polygons(48) {
                let colour = phi_colour(phi);
                chart.draw_series([
                    Polygon::new(poly.clone(), colour.filled()),
                    // An outline of the same colour hides the seams between bands.
                    Polygon::new(poly, colour.stroke_width(1)),
                ])?;
            }
            for b in Boundary::ALL {
                let pts = wave.boundary_curve(b, 160);
                match b {
                    Boundary::ShockBc | Boundary::ShockDa => {
                        chart.draw_series(LineSeries::new(pts, SHOCK.stroke_width(3)))?;
                    }
                    Boundary::LeadAb | Boundary::LeadCd => {
                        chart.draw_series(LineSeries::new(pts, LEAD.stroke_width(2)))?;
                    }
                    Boundary::EyeUpper | Boundary::EyeLower => {
                        chart.draw_series(DashedLineSeries::new(
                            pts,
                            px(6),
                            px(4),
                            EYE.stroke_width(2),
                        ))?;
                    }
                }
            }
            for (name, y, z) in wave.points() {
                let dz = if z > 0.9 {
                    -0.06
                } else if z < 0.1 {
                    0.1
                } else {
                    0.07
                };
                chart.draw_series([Circle::new((y, z), px(4), BLACK.filled())])?;
                // A, left of C on the midline, is labelled on its left and C on its right, so
                // the two stay apart where they close up (large Λ).
                let (dy, h) = if name == 'A' {
                    (-0.02, text_anchor::HPos::Right)
                } else {
                    (0.02, text_anchor::HPos::Left)
                };
                let style = font(18)
                    .color(&BLACK)
                    .pos(text_anchor::Pos::new(h, text_anchor::VPos::Top));
                chart.draw_series([Text::new(name.to_string(), (y + dy, z + dz), style)])?;
            }
        }
    }
    Ok(())
}

fn draw_colour_bar(area: &Area<'_>) -> Result<(), super::DrawError> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(px(40))
        .margin_bottom(px(48))
        .margin_right(px(46))
        .y_label_area_size(0)
        .right_y_label_area_size(px(50))
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?
        .set_secondary_coord(0.0..1.0, 0.0..1.0);
    chart
        .configure_secondary_axes()
        .set_all_tick_mark_size(tick_size())
        .y_desc("φˢ")
        .y_labels(6)
        .label_style(font(13))
        .axis_desc_style(font(17))
        .draw()?;
    let n = 128;
    chart.draw_series((0..n).map(|k| {
        let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        Rectangle::new([(0.0, a), (1.0, b)], phi_colour(0.5 * (a + b)).filled())
    }))?;
    Ok(())
}

/// Figure 11/12(b): `φ^s` over the cell, one panel per `Λ`, with a shared colour bar, under
/// `title` (which names the mix). Shocks red, lead characteristics turquoise, eye boundaries
/// dashed white, A-D marked.
pub fn field_svg(data: &FieldData, title: &str) -> Result<String, PlotError> {
    let n = data.panels.len().max(1);
    let cols = data.columns.clamp(1, n);
    let rows = n.div_ceil(cols);
    let (pw, ph, bar, head) = (560u32, 340u32, 110u32, 34u32);
    render(
        "field",
        (pw * cols as u32 + bar, ph * rows as u32 + head),
        |root| {
            let root = titled(root, title, 20)?;
            let (main, bar_area) = root.split_horizontally(px(pw * cols as u32));
            for (area, panel) in main.split_evenly((rows, cols)).iter().zip(&data.panels) {
                draw_panel(area, panel, data.width)?;
            }
            draw_colour_bar(&bar_area)?;
            Ok(())
        },
    )
}
