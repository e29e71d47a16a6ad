//! SVG figures, drawn with plotters. The library hands back SVG text; writing it is the caller's.

use crate::field::{FieldData, Panel, PanelData};
use crate::flow::Sheet;
use crate::wave::{Boundary, Wave};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// A drawing failed inside plotters.
#[derive(Debug, thiserror::Error)]
#[error("drawing {figure}: {message}")]
pub struct PlotError {
    pub figure: String,
    pub message: String,
}

fn failed(figure: &str) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError {
        figure: figure.to_string(),
        message,
    }
}

/// Perceptual colormap for `φ^s`: viridis, 0 (pure large) dark to 1 (pure small) yellow.
pub fn phi_colour(phi: f64) -> RGBColor {
    ViridisRGB::get_color(phi.clamp(0.0, 1.0))
}

const SHOCK: RGBColor = RGBColor(220, 30, 40);
const LEAD: RGBColor = RGBColor(0, 215, 230);
const EYE: RGBColor = WHITE;

fn boundary(wave: &Wave, b: Boundary, reversed: bool) -> Vec<(f64, f64)> {
    let mut pts = wave.boundary_curve(b, 96);
    if reversed {
        pts.reverse();
    }
    pts
}

/// The regions of a wave as filled polygons: the pure phases, the eye, and each fan as bands
/// between its straight characteristics (6.14), each band one colour.
fn wave_polygons(wave: &Wave, bands: usize) -> Vec<(Vec<(f64, f64)>, RGBColor)> {
    let w = wave.width;
    let l = wave.lambda;
    let (a, c) = (-wave.psi_a, -wave.psi_c);
    let mut out = Vec::new();
    let mut small = vec![(0.0, 0.0), (0.0, 1.0), (wave.xi_b, 1.0)];
    small.extend(boundary(wave, Boundary::LeadAb, true));
    small.extend(boundary(wave, Boundary::ShockDa, false));
    small.push((wave.xi_d, 0.0));
    out.push((small, phi_colour(1.0)));
    let mut large = vec![(w, 0.0), (w, 1.0), (wave.xi_b, 1.0)];
    large.extend(boundary(wave, Boundary::ShockBc, false));
    large.extend(boundary(wave, Boundary::LeadCd, true));
    large.push((wave.xi_d, 0.0));
    out.push((large, phi_colour(0.0)));
    let mut eye = boundary(wave, Boundary::EyeUpper, false);
    eye.extend(boundary(wave, Boundary::EyeLower, true));
    out.push((eye, phi_colour(wave.phi_eye)));
    // Each fan as bands between its characteristics: those from a fan centre `(ξ0, ψ0)` are
    // `ψ = ψ0 + Λ(2φ - 1)(ξ - ξ0)` (6.14) for both fans, and end on the fan's shock.
    let fan = |out: &mut Vec<(Vec<(f64, f64)>, RGBColor)>,
               (xi0, psi0): (f64, f64),
               (lo, hi): (f64, f64),
               end: &dyn Fn(f64) -> f64,
               shock: Boundary,
               sheet: Sheet| {
        let m = 24;
        let chr = |f: f64| {
            wave.curve(
                move |xi| psi0 + l * (2.0 * f - 1.0) * (xi - xi0),
                xi0,
                end(f),
                sheet,
                m,
            )
        };
        for k in 0..bands {
            let f0 = lo + (hi - lo) * k as f64 / bands as f64;
            let f1 = lo + (hi - lo) * (k + 1) as f64 / bands as f64;
            let mut poly = chr(f0);
            poly.extend(wave.curve(
                |xi| wave.boundary_psi(shock, xi),
                end(f0),
                end(f1),
                sheet,
                m,
            ));
            poly.extend(chr(f1).into_iter().rev());
            out.push((poly, phi_colour(0.5 * (f0 + f1))));
        }
    };
    // Upper fan: the characteristic of φ from A meets BC at ξ_A + a/(Λφ²).
    fan(
        &mut out,
        (wave.xi_a, wave.psi_a),
        (wave.phi_eye, 1.0),
        &|f| wave.xi_a + a / (l * f * f),
        Boundary::ShockBc,
        Sheet::Upper,
    );
    // Lower fan: the characteristic of φ from C meets DA at ξ_C - c/(Λ(1-φ)²).
    fan(
        &mut out,
        (wave.xi_c, wave.psi_c),
        (0.0, wave.phi_eye),
        &|f| wave.xi_c - c / (l * (1.0 - f) * (1.0 - f)),
        Boundary::ShockDa,
        Sheet::Lower,
    );
    out
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    data: &PanelData,
    width: f64,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(&data.label, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(42)
        .build_cartesian_2d(0.0..width, 0.0..1.0)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("ỹ")
        .y_desc("z̃")
        .x_labels(8)
        .y_labels(6)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e)?;
    match &data.panel {
        Panel::Flat { small_fraction, .. } => {
            let f = *small_fraction;
            chart
                .draw_series([
                    Rectangle::new([(0.0, 0.0), (width, f)], phi_colour(1.0).filled()),
                    Rectangle::new([(0.0, f), (width, 1.0)], phi_colour(0.0).filled()),
                ])
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(
                    [(0.0, f), (width, f)],
                    SHOCK.stroke_width(3),
                ))
                .map_err(e)?;
        }
        Panel::Wave { wave, .. } => {
            for (poly, colour) in wave_polygons(wave, 48) {
                chart
                    .draw_series([
                        Polygon::new(poly.clone(), colour.filled()),
                        // An outline of the same colour hides the seams between bands.
                        Polygon::new(poly, colour.stroke_width(1)),
                    ])
                    .map_err(e)?;
            }
            for b in Boundary::ALL {
                let pts = wave.boundary_curve(b, 160);
                match b {
                    Boundary::ShockBc | Boundary::ShockDa => {
                        chart
                            .draw_series(LineSeries::new(pts, SHOCK.stroke_width(3)))
                            .map_err(e)?;
                    }
                    Boundary::LeadAb | Boundary::LeadCd => {
                        chart
                            .draw_series(LineSeries::new(pts, LEAD.stroke_width(2)))
                            .map_err(e)?;
                    }
                    Boundary::EyeUpper | Boundary::EyeLower => {
                        chart
                            .draw_series(DashedLineSeries::new(pts, 6, 4, EYE.stroke_width(2)))
                            .map_err(e)?;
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
                chart
                    .draw_series([Circle::new((y, z), 4, BLACK.filled())])
                    .map_err(e)?;
                chart
                    .draw_series([Text::new(
                        name.to_string(),
                        (y + 0.02, z + dz),
                        ("sans-serif", 18).into_font().color(&BLACK),
                    )])
                    .map_err(e)?;
            }
        }
    }
    Ok(())
}

fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let mut chart = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(48)
        .margin_right(46)
        .y_label_area_size(0)
        .right_y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(e)?
        .set_secondary_coord(0.0..1.0, 0.0..1.0);
    chart
        .configure_secondary_axes()
        .y_desc("φˢ")
        .y_labels(6)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e)?;
    let n = 128;
    chart
        .draw_series((0..n).map(|k| {
            let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            Rectangle::new([(0.0, a), (1.0, b)], phi_colour(0.5 * (a + b)).filled())
        }))
        .map_err(e)?;
    Ok(())
}

/// Figure 11/12(b): `φ^s` over the cell, one panel per `Λ`, with a shared colour bar. Shocks red,
/// lead characteristics turquoise, eye boundaries dashed white, A-D marked.
pub fn field_svg(data: &FieldData) -> Result<String, PlotError> {
    let n = data.panels.len().max(1);
    let cols = data.columns.clamp(1, n);
    let rows = n.div_ceil(cols);
    let (pw, ph, bar) = (560u32, 330u32, 110u32);
    let mut svg = String::new();
    (|| -> Result<(), String> {
        let root = SVGBackend::with_string(&mut svg, (pw * cols as u32 + bar, ph * rows as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (main, bar_area) = root.split_horizontally(pw * cols as u32);
        for (area, panel) in main.split_evenly((rows, cols)).iter().zip(&data.panels) {
            draw_panel(area, panel, data.width)?;
        }
        draw_colour_bar(&bar_area)?;
        root.present().map_err(|e| e.to_string())
    })()
    .map_err(failed("field"))?;
    Ok(svg)
}

/// Colours of figure 15: bulk blue, small black, large green.
pub fn species_colour(s: crate::tracer::Species) -> RGBColor {
    match s {
        crate::tracer::Species::Bulk => RGBColor(31, 90, 220),
        crate::tracer::Species::Small => BLACK,
        crate::tracer::Species::Large => RGBColor(20, 150, 40),
    }
}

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
    let len = y1 - y0;
    let (dash, gap, dot) = (0.04 * len, 0.02 * len, 0.008 * len);
    let mut out = Vec::new();
    let mut y = y0;
    while y < y1 {
        out.push(vec![(x, y), (x, (y + dash).min(y1))]);
        y += dash + gap;
        if y < y1 {
            out.push(vec![(x, y), (x, (y + dot).min(y1))]);
        }
        y += dot + gap;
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
    data: &crate::loops::LoopsData,
    title: &str,
    quantity: LoopQuantity,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    let top = match quantity {
        LoopQuantity::Period => data.period_axis_max,
        LoopQuantity::Drift => 1.0,
    };
    (|| -> Result<(), String> {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let e = |x: DrawingAreaErrorKind<std::io::Error>| x.to_string();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..data.width, 0.0..top)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("ỹ (start on z̃ = 1/2)")
            .y_desc(match quantity {
                LoopQuantity::Period => "loop period t̃",
                LoopQuantity::Drift => "mean downslope speed Δx̃/T̃",
            })
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(e)?;
        if let Some(w) = &data.wave {
            for (x, name) in [(w.xi_a, "ỹ_A"), (w.xi_c, "ỹ_C")] {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x, 0.0), (x, top)],
                        8,
                        6,
                        RGBColor(120, 120, 120).stroke_width(1),
                    ))
                    .map_err(e)?;
                chart
                    .draw_series([Text::new(
                        name,
                        (x + 0.01, top * 0.97),
                        ("sans-serif", 15).into_font(),
                    )])
                    .map_err(e)?;
            }
        }
        for seg in dot_dash(0.5 * data.width, 0.0, top) {
            chart
                .draw_series(LineSeries::new(
                    seg,
                    RGBColor(120, 120, 120).stroke_width(1),
                ))
                .map_err(e)?;
        }
        for sp in crate::tracer::Species::ALL {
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
                let series = chart
                    .draw_series(LineSeries::new(run, colour.stroke_width(2)))
                    .map_err(e)?;
                if i == 0 {
                    series.label(sp.name()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .position(SeriesLabelPosition::Coordinate(110, 30))
            .draw()
            .map_err(e)?;
        root.present().map_err(|e| e.to_string())
    })()
    .map_err(failed("loops"))?;
    Ok(svg)
}

/// Colour and dash of each method in the study charts: plain runs dashed, region runs solid.
fn method_style(m: crate::integrate::Method) -> (RGBColor, bool) {
    use crate::integrate::Method::*;
    match m {
        Rk4 => (RGBColor(230, 130, 0), true),
        Dopri5 => (RGBColor(100, 160, 230), true),
        Dop853 => (RGBColor(210, 40, 40), true),
        Dopri5Regions => (RGBColor(20, 70, 190), false),
        Dop853Regions => (RGBColor(20, 130, 60), false),
        Exact => (BLACK, false),
    }
}

/// Work-precision chart (as in DiffEqDevTools): median relative error against cost, log-log,
/// one line per method, one panel per species. `by_time` puts µs per loop on the x axis instead
/// of RHS evaluations.
pub fn work_precision_svg(
    data: &crate::study::StudyData,
    by_time: bool,
) -> Result<String, PlotError> {
    let species: Vec<crate::tracer::Species> = crate::tracer::Species::ALL
        .into_iter()
        .filter(|s| data.rows.iter().any(|r| r.species == *s))
        .collect();
    let cost = |r: &crate::study::Row| {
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
    let mut svg = String::new();
    (|| -> Result<(), String> {
        let n = species.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (470 * n, 470)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let e = |x: DrawingAreaErrorKind<std::io::Error>| x.to_string();
        for (area, sp) in root
            .split_evenly((1, species.len().max(1)))
            .iter()
            .zip(&species)
        {
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{} tracers", sp.name()), ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(42)
                .y_label_area_size(62)
                .build_cartesian_2d((xlo..xhi).log_scale(), (floor..1.0).log_scale())
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc(if by_time {
                    "µs per loop"
                } else {
                    "RHS evaluations per loop"
                })
                .y_desc("median relative error of the period")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(e)?;
            for m in crate::integrate::Method::INTEGRATORS {
                let mut pts: Vec<(f64, f64)> = data
                    .rows
                    .iter()
                    .filter(|r| r.species == *sp && r.method == m)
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
                    chart.draw_series(DashedLineSeries::new(pts.clone(), 7, 4, style))
                } else {
                    chart.draw_series(LineSeries::new(pts.clone(), style))
                }
                .map_err(e)?;
                series.label(m.name()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .map_err(e)?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::LowerLeft)
                .draw()
                .map_err(e)?;
        }
        root.present().map_err(|e| e.to_string())
    })()
    .map_err(failed("work-precision"))?;
    Ok(svg)
}

/// Stability chart: for each method and tolerance (rows) and each start `ỹ` (columns), where the
/// run fails: red where its status is not ok, orange where its error exceeds 100 times its
/// tolerance (for rk4, 10 times its median error; see `study::failure_threshold`). Dashed lines
/// mark the singular and zero points.
pub fn stability_svg(data: &crate::study::StudyData) -> Result<String, PlotError> {
    let species: Vec<crate::tracer::Species> = crate::tracer::Species::ALL
        .into_iter()
        .filter(|s| data.rows.iter().any(|r| r.species == *s))
        .collect();
    let configs: Vec<(crate::integrate::Method, f64)> = {
        let mut v: Vec<(crate::integrate::Method, f64)> = Vec::new();
        for r in &data.rows {
            if !v.iter().any(|c| c.0 == r.method && c.1 == r.tolerance) {
                v.push((r.method, r.tolerance));
            }
        }
        v
    };
    let rows = configs.len().max(1) as f64;
    let label_x = -0.95 * data.width * 0.5;
    let mut svg = String::new();
    (|| -> Result<(), String> {
        let ph = (rows as u32) * 9 + 90;
        let root = SVGBackend::with_string(&mut svg, (900, ph * species.len().max(1) as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let e = |x: DrawingAreaErrorKind<std::io::Error>| x.to_string();
        for (area, sp) in root.split_evenly((species.len().max(1), 1)).iter().zip(&species) {
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("where each method fails: {} tracers (red: no result; orange: error > 100 × rtol, rk4: > 10 × its median)", sp.name()),
                    ("sans-serif", 15),
                )
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(0)
                .build_cartesian_2d(label_x..data.width, 0.0..rows)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .disable_y_axis()
                .x_desc("ỹ (start on z̃ = 1/2)")
                .x_label_formatter(&|v| if *v < 0.0 { String::new() } else { format!("{v:.1}") })
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(e)?;
            for (k, (m, tol)) in configs.iter().enumerate() {
                let y = rows - k as f64 - 0.5;
                let label = if m.is_fixed_step() {
                    format!("{} h={tol}", m.name())
                } else {
                    format!("{} {tol:.0e}", m.name())
                };
                chart
                    .draw_series([Text::new(
                        label,
                        (label_x * 0.99, y + 0.35),
                        ("sans-serif", 9).into_font(),
                    )])
                    .map_err(e)?;
                if k % 2 == 0 {
                    chart
                        .draw_series([Rectangle::new(
                            [(0.0, y - 0.5), (data.width, y + 0.5)],
                            RGBColor(245, 245, 245).filled(),
                        )])
                        .map_err(e)?;
                }
                let Some(row) = data
                    .rows
                    .iter()
                    .find(|r| r.species == *sp && r.method == *m && r.tolerance == *tol)
                else {
                    continue;
                };
                let dy = data.width / (2.0 * row.points.len().max(1) as f64);
                chart
                    .draw_series(row.points.iter().filter(|p| p.failed).map(|p| {
                        let colour = if p.status != crate::integrate::Status::Ok {
                            RGBColor(210, 20, 20)
                        } else {
                            RGBColor(245, 150, 0)
                        };
                        Rectangle::new([(p.y0 - dy, y - 0.45), (p.y0 + dy, y + 0.45)], colour.filled())
                    }))
                    .map_err(e)?;
            }
            if let Some((_, pts)) = data.singular_points.iter().find(|(s, _)| s == sp) {
                for &x in pts {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(x, 0.0), (x, rows)],
                            4,
                            4,
                            RGBColor(120, 120, 120).stroke_width(1),
                        ))
                        .map_err(e)?;
                }
            }
            chart
                .draw_series(LineSeries::new([(0.0, 0.0), (0.0, rows)], BLACK.stroke_width(1)))
                .map_err(e)?;
        }
        root.present().map_err(|e| e.to_string())
    })()
    .map_err(failed("stability"))?;
    Ok(svg)
}

/// Cost along the sweep: RHS evaluations per loop against the start `ỹ` for each adaptive method
/// at one tolerance, one panel per species (log scale), showing where the methods slow down.
pub fn cost_along_y_svg(data: &crate::study::StudyData, rtol: f64) -> Result<String, PlotError> {
    let species: Vec<crate::tracer::Species> = crate::tracer::Species::ALL
        .into_iter()
        .filter(|s| data.rows.iter().any(|r| r.species == *s))
        .collect();
    let rows: Vec<&crate::study::Row> = data
        .rows
        .iter()
        .filter(|r| !r.method.is_fixed_step() && (r.tolerance / rtol - 1.0).abs() < 1e-9)
        .collect();
    let hi = rows
        .iter()
        .flat_map(|r| r.points.iter().map(|p| p.rhs_evals as f64))
        .fold(10.0, f64::max)
        * 1.5;
    let mut svg = String::new();
    (|| -> Result<(), String> {
        let n = species.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (470 * n, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let e = |x: DrawingAreaErrorKind<std::io::Error>| x.to_string();
        for (area, sp) in root
            .split_evenly((1, species.len().max(1)))
            .iter()
            .zip(&species)
        {
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{} tracers, rtol {rtol:.0e}", sp.name()),
                    ("sans-serif", 17),
                )
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(58)
                .build_cartesian_2d(0.0..data.width, (50.0..hi).log_scale())
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc("ỹ (start on z̃ = 1/2)")
                .y_desc("RHS evaluations per loop")
                .y_label_formatter(&|v| format!("{v:.0}"))
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(e)?;
            for r in rows.iter().filter(|r| r.species == *sp) {
                let (colour, dashed) = method_style(r.method);
                let pts: Vec<(f64, f64)> = r
                    .points
                    .iter()
                    .filter(|p| p.rhs_evals > 0)
                    .map(|p| (p.y0, p.rhs_evals as f64))
                    .collect();
                let style = colour.stroke_width(2);
                let series = if dashed {
                    chart.draw_series(DashedLineSeries::new(pts, 7, 4, style))
                } else {
                    chart.draw_series(LineSeries::new(pts, style))
                }
                .map_err(e)?;
                series.label(r.method.name()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::UpperMiddle)
                .draw()
                .map_err(e)?;
        }
        root.present().map_err(|e| e.to_string())
    })()
    .map_err(failed("cost"))?;
    Ok(svg)
}

const HIGHLIGHT_COLOURS: [RGBColor; 5] = [
    RGBColor(255, 0, 255),
    RGBColor(255, 235, 0),
    RGBColor(0, 230, 255),
    RGBColor(255, 255, 255),
    RGBColor(0, 200, 30),
];
const RELEASE: RGBColor = RGBColor(255, 140, 0);
const END_LINE: RGBColor = RGBColor(230, 15, 15);

/// Figures 14/17: the paths viewed down the vortex axis, closed loops in `(ỹ, z̃)` over the field
/// (the release line orange, the positions at the end time red, five highlighted paths).
pub fn paths_axis_svg(data: &crate::paths::PathsData, title: &str) -> Result<String, PlotError> {
    let n = data.species.len().max(1);
    let mut svg = String::new();
    (|| -> Result<(), String> {
        let root = SVGBackend::with_string(&mut svg, (520 * n as u32, 360)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, body) = root.split_vertically(30);
        top.titled(title, ("sans-serif", 18))
            .map_err(|e| e.to_string())?;
        let e = |x: DrawingAreaErrorKind<std::io::Error>| x.to_string();
        for (area, sp) in body.split_evenly((1, n)).iter().zip(&data.species) {
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{} paths", sp.species.name()), ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(40)
                .build_cartesian_2d(0.0..data.width, 0.0..1.0)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("ỹ")
                .y_desc("z̃")
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 15))
                .draw()
                .map_err(e)?;
            match &data.wave {
                Some(w) => {
                    for (poly, colour) in wave_polygons(w, 32) {
                        chart
                            .draw_series([
                                Polygon::new(poly.clone(), colour.mix(0.55).filled()),
                                Polygon::new(poly, colour.mix(0.55).stroke_width(1)),
                            ])
                            .map_err(e)?;
                    }
                }
                None => {
                    chart
                        .draw_series([Rectangle::new(
                            [(0.0, 0.0), (data.width, 1.0)],
                            RGBColor(235, 235, 235).filled(),
                        )])
                        .map_err(e)?;
                }
            }
            let release: Vec<(f64, f64)> = sp.starts.iter().map(|&y| (y, 0.5)).collect();
            chart
                .draw_series(LineSeries::new(release, RELEASE.stroke_width(3)))
                .map_err(e)?;
            let end: Vec<(f64, f64)> = sp
                .samples
                .iter()
                .filter(|p| p.len() == data.samples)
                .map(|p| (p[p.len() - 1][1], p[p.len() - 1][2]))
                .collect();
            chart
                .draw_series(LineSeries::new(end, END_LINE.stroke_width(2)))
                .map_err(e)?;
            for (h, &i) in crate::paths::highlighted(sp, data.width, data.wave.as_ref())
                .iter()
                .enumerate()
            {
                let pts: Vec<(f64, f64)> = sp.samples[i].iter().map(|p| (p[1], p[2])).collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), BLACK.stroke_width(3)))
                    .map_err(e)?;
                chart
                    .draw_series(LineSeries::new(pts, HIGHLIGHT_COLOURS[h].stroke_width(2)))
                    .map_err(e)?;
            }
        }
        root.present().map_err(|e| e.to_string())
    })()
    .map_err(failed("paths-axis"))?;
    Ok(svg)
}

/// Figures 13/16: a perspective view per species of the surface swept out by the released line,
/// shaded by depth `z̃`, with the release line (orange), the line at the end time (red) and five
/// highlighted paths. Faces are drawn far to near.
pub fn paths_3d_svg(data: &crate::paths::PathsData, title: &str) -> Result<String, PlotError> {
    let n = data.species.len().max(1);
    let x_max = data
        .species
        .iter()
        .flat_map(|s| s.samples.iter().flat_map(|p| p.iter().map(|q| q[0])))
        .fold(1.0, f64::max);
    let mut svg = String::new();
    (|| -> Result<(), String> {
        let root = SVGBackend::with_string(&mut svg, (560 * n as u32, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, body) = root.split_vertically(30);
        top.titled(title, ("sans-serif", 18))
            .map_err(|e| e.to_string())?;
        let e = |x: DrawingAreaErrorKind<std::io::Error>| x.to_string();
        for (area, sp) in body.split_evenly((1, n)).iter().zip(&data.species) {
            // Plotters' 3-D y axis is vertical: (x̃, z̃, ỹ).
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{}: x̃ downslope, ỹ across, z̃ up", sp.species.name()),
                    ("sans-serif", 15),
                )
                .margin(12)
                .build_cartesian_3d(0.0..x_max, 0.0..1.0, 0.0..data.width)
                .map_err(e)?;
            chart.with_projection(|mut pb| {
                pb.yaw = 0.55;
                pb.pitch = 0.35;
                pb.scale = 0.85;
                pb.into_matrix()
            });
            chart
                .configure_axes()
                .label_style(("sans-serif", 11))
                .light_grid_style(RGBColor(230, 230, 230))
                .max_light_lines(3)
                .draw()
                .map_err(e)?;
            let full: Vec<&Vec<[f64; 3]>> = sp
                .samples
                .iter()
                .filter(|p| p.len() == data.samples)
                .collect();
            // Faces of the surface and segments of the lines, drawn together far to near so
            // that the surface hides what lies behind it.
            type P3 = (f64, f64, f64);
            enum Item {
                Face(Vec<P3>, RGBColor),
                Segment(P3, P3, RGBColor, u32),
            }
            let mut items: Vec<(i32, Item)> = Vec::new();
            let depth = |pts: &[P3]| {
                let n = pts.len() as f64;
                let (cx, cy, cz) = pts.iter().fold((0.0, 0.0, 0.0), |a, p| {
                    (a.0 + p.0 / n, a.1 + p.1 / n, a.2 + p.2 / n)
                });
                chart.as_coord_spec().projected_depth(&cx, &cy, &cz)
            };
            let to3 = |p: &[f64; 3]| (p[0], p[2], p[1]);
            if full.len() >= 2 {
                let ti = full.len().div_ceil(60).max(1);
                let tk = data.samples.div_ceil(120).max(1);
                let rows: Vec<usize> = (0..full.len()).step_by(ti).collect();
                let cols: Vec<usize> = (0..data.samples).step_by(tk).collect();
                for r in rows.windows(2) {
                    for c in cols.windows(2) {
                        let pts = vec![
                            to3(&full[r[0]][c[0]]),
                            to3(&full[r[1]][c[0]]),
                            to3(&full[r[1]][c[1]]),
                            to3(&full[r[0]][c[1]]),
                        ];
                        let z = pts.iter().map(|p| p.1).sum::<f64>() / 4.0;
                        items.push((depth(&pts), Item::Face(pts, phi_colour(z))));
                    }
                }
            }
            // Lines lie on the surface they sweep: pulled a little towards the viewer they win
            // over the faces they lie on, and still hide behind faces well in front of them.
            let bias = 25;
            let mut line = |pts: Vec<P3>, colour: RGBColor, width: u32| {
                for w in pts.windows(2) {
                    items.push((depth(w) - bias, Item::Segment(w[0], w[1], colour, width)));
                }
            };
            line(
                sp.starts.iter().map(|&y| (0.0, 0.5, y)).collect(),
                RELEASE,
                3,
            );
            line(
                full.iter().map(|p| to3(&p[p.len() - 1])).collect(),
                END_LINE,
                2,
            );
            let stride = data.samples.div_ceil(600).max(1);
            for (h, &i) in crate::paths::highlighted(sp, data.width, data.wave.as_ref())
                .iter()
                .enumerate()
            {
                let path = &sp.samples[i];
                let pts = (0..path.len())
                    .step_by(stride)
                    .chain(path.len().checked_sub(1))
                    .map(|k| to3(&path[k]))
                    .collect();
                line(pts, HIGHLIGHT_COLOURS[h], 2);
            }
            items.sort_by_key(|it| std::cmp::Reverse(it.0));
            for (_, item) in &items {
                match item {
                    Item::Face(pts, c) => chart
                        .draw_series([
                            Polygon::new(pts.clone(), c.filled()),
                            Polygon::new(pts.clone(), c.stroke_width(1)),
                        ])
                        .map(|_| ()),
                    Item::Segment(a, b, c, w) => chart
                        .draw_series([PathElement::new(vec![*a, *b], c.stroke_width(*w))])
                        .map(|_| ()),
                }
                .map_err(e)?;
            }
        }
        root.present().map_err(|e| e.to_string())
    })()
    .map_err(failed("paths-3d"))?;
    Ok(svg)
}
