//! Figures 13/16 (the swept surface in perspective) and 14/17 (the paths down the vortex axis).

use super::{Area, captioned, font, mesh, px, render, tick_size};
use crate::export::palette::{END_LINE, HIGHLIGHT, RELEASE, phi_colour};
use crate::export::svg::PlotError;
use crate::paths::{PathsData, thinned};
use plotters::prelude::*;

/// Figures 14/17: the paths viewed down the vortex axis, closed loops in `(ỹ, z̃)` over the field
/// (the release line orange, the positions at the end time red, five highlighted paths).
pub fn paths_axis_svg(data: &PathsData, title: &str) -> Result<String, PlotError> {
    let n = data.species.len().max(1);
    render("paths-axis", (520 * n as u32, 380), |root| {
        let (top, body) = root.split_vertically(px(50));
        title_and_key(&top, title, data)?;
        for (area, sp) in body.split_evenly((1, n)).iter().zip(&data.species) {
            let caption = format!("{} paths", sp.species.name());
            let area = captioned(area, 10, &caption, 16)?;
            let mut chart = ChartBuilder::on(&area)
                .x_label_area_size(px(36))
                .y_label_area_size(px(40))
                .build_cartesian_2d(0.0..data.width, 0.0..1.0)?;
            mesh(&mut chart)
                .disable_mesh()
                .x_desc("ỹ")
                .y_desc("z̃")
                .label_style(font(12))
                .axis_desc_style(font(15))
                .draw()?;
            match &data.wave {
                Some(w) => {
                    for (poly, phi) in w.region_polygons(32) {
                        let colour = phi_colour(phi);
                        chart.draw_series([
                            Polygon::new(poly.clone(), colour.mix(0.55).filled()),
                            Polygon::new(poly, colour.mix(0.55).stroke_width(1)),
                        ])?;
                    }
                }
                None => {
                    chart.draw_series([Rectangle::new(
                        [(0.0, 0.0), (data.width, 1.0)],
                        RGBColor(235, 235, 235).filled(),
                    )])?;
                }
            }
            let release: Vec<(f64, f64)> = sp.starts.iter().map(|&y| (y, 0.5)).collect();
            chart.draw_series(LineSeries::new(release, RELEASE.stroke_width(3)))?;
            let end: Vec<(f64, f64)> = data.end_line(sp).iter().map(|p| (p[1], p[2])).collect();
            chart.draw_series(LineSeries::new(end, END_LINE.stroke_width(2)))?;
            for (h, path) in sp.highlight_paths.iter().enumerate() {
                let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[1], p[2])).collect();
                chart.draw_series(LineSeries::new(pts.clone(), BLACK.stroke_width(3)))?;
                chart.draw_series(LineSeries::new(pts, HIGHLIGHT[h].stroke_width(2)))?;
            }
        }
        Ok(())
    })
}

/// The figure's title and, beneath it, what its lines are: the release line (orange), the
/// released tracers at the end time (red), the highlighted paths (five, fewer in a release of
/// few tracers: the key counts those of the species with most).
fn title_and_key(top: &Area<'_>, title: &str, data: &PathsData) -> Result<(), super::DrawError> {
    let t_end = data.t_end;
    let shown = data
        .species
        .iter()
        .map(|sp| sp.highlighted.len())
        .max()
        .unwrap_or(0)
        .min(HIGHLIGHT.len());
    let (w, _) = top.dim_in_pixel();
    let centred = TextStyle::from(font(18)).pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Center,
        plotters::style::text_anchor::VPos::Top,
    ));
    top.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, px(4)),
        centred,
    ))?;
    let key = font(13);
    let count = ["no", "one", "two", "three", "four", "five"][shown];
    let paths = if shown == 1 { "path" } else { "paths" };
    let mut entries: Vec<(&[RGBColor], String)> = vec![
        (&[RELEASE], "release line, x̃ = 0, z̃ = 1/2 at t̃ = 0".into()),
        (&[END_LINE], format!("the same tracers at t̃ = {t_end}")),
    ];
    if shown > 0 {
        entries.push((&HIGHLIGHT[..shown], format!("{count} highlighted {paths}")));
    }
    // Centred as a whole: about 7 pixels a character and 30 a mark.
    let width: i32 = entries
        .iter()
        .map(|(c, t)| px(30 + 8 * c.len() as i32 + 7 * t.chars().count() as i32))
        .sum();
    let mut x = (w as i32 - width) / 2;
    let y = px(36);
    for (colours, text) in entries {
        for c in colours {
            top.draw(&PathElement::new(
                vec![(x, y), (x + px(8), y)],
                c.stroke_width(3),
            ))?;
            x += px(8);
        }
        x += px(6);
        top.draw(&Text::new(text.clone(), (x, y - px(7)), key.clone()))?;
        x += px(24 + 7 * text.chars().count() as i32);
    }
    Ok(())
}

/// The most rows of the surface a figure draws: the gap within which rows merge grows from
/// `MESH_GAP·W` until no more are left (60 columns, so at most 6,000 faces a species).
const FIGURE_ROWS: usize = 100;

/// Figures 13/16: a perspective view per species of the surface swept out by the released line,
/// shaded by depth `z̃`, with the release line (orange), the line at the end time (red) and five
/// highlighted paths. Faces are drawn far to near.
pub fn paths_3d_svg(data: &PathsData, title: &str) -> Result<String, PlotError> {
    let n = data.species.len().max(1);
    let x_max = data
        .species
        .iter()
        .flat_map(|s| {
            s.surface
                .points
                .iter()
                .chain(&s.highlight_paths)
                .flat_map(|p| p.iter().map(|q| q[0]))
        })
        .fold(1.0, f64::max);
    render("paths-3d", (560 * n as u32, 520), |root| {
        let (top, body) = root.split_vertically(px(50));
        title_and_key(&top, title, data)?;
        for (area, sp) in body.split_evenly((1, n)).iter().zip(&data.species) {
            let caption = format!(
                "{}: x̃ downslope in u*/Ω (Λ times (7.3b)'s u*H/q), ỹ across, z̃ up",
                sp.species.name()
            );
            let area = captioned(area, 12, &caption, 15)?;
            // Plotters' 3-D y axis is vertical: (x̃, z̃, ỹ).
            let mut chart = ChartBuilder::on(&area).build_cartesian_3d(
                0.0..x_max,
                0.0..1.0,
                0.0..data.width,
            )?;
            chart.with_projection(|mut pb| {
                pb.yaw = 0.55;
                pb.pitch = 0.35;
                pb.scale = 0.85;
                pb.into_matrix()
            });
            chart
                .configure_axes()
                .tick_size(tick_size())
                .label_style(font(11))
                .light_grid_style(RGBColor(230, 230, 230))
                .max_light_lines(3)
                .draw()?;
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
            // The faces are those of the recording's mesh, with rows merged while they stay
            // close at every time, so that the figure stays small.
            let surface = &sp.surface;
            let cols: Vec<usize> = thinned(surface.times.len(), surface.times.len().div_ceil(60));
            let mut gap = crate::paths::MESH_GAP * data.width;
            let mut rows = surface.merged_rows(gap);
            while rows.len() > FIGURE_ROWS {
                gap *= 1.5;
                rows = surface.merged_rows(gap);
            }
            for r in rows.windows(2) {
                for c in cols.windows(2) {
                    let (a, b) = (&surface.points[r[0]], &surface.points[r[1]]);
                    let pts = vec![to3(&a[c[0]]), to3(&b[c[0]]), to3(&b[c[1]]), to3(&a[c[1]])];
                    let z = pts.iter().map(|p| p.1).sum::<f64>() / 4.0;
                    items.push((depth(&pts), Item::Face(pts, phi_colour(z))));
                }
            }
            // Lines lie on the surface they sweep: pulled a little towards the viewer they win
            // over the faces they lie on, and still hide behind faces well in front of them.
            let bias = px(25);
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
            line(data.end_line(sp).iter().map(to3).collect(), END_LINE, 2);
            for (h, path) in sp.highlight_paths.iter().enumerate() {
                let pts = thinned(path.len(), path.len().div_ceil(600))
                    .into_iter()
                    .map(|k| to3(&path[k]))
                    .collect();
                line(pts, HIGHLIGHT[h], 2);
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
                }?;
            }
        }
        Ok(())
    })
}
