//! SVG figures, drawn with plotters, one file per figure family with the shared palette.

pub mod field;
pub mod line;
pub mod loops;
pub mod mixing;
pub mod paths;
pub mod study;

pub use field::field_svg;
pub use line::{LineChart, line_svg};
pub use loops::{LoopQuantity, loops_svg};
pub use mixing::{FamilyAxis, family_svg, recirculation_svg, residence_svg};
pub use paths::{paths_3d_svg, paths_axis_svg};
pub use study::{
    approach_svg, cost_along_y_svg, error_bars_svg, stability_svg, work_precision_svg,
};

use plotters::coord::Shift;
use plotters::prelude::*;

/// Why plotters could not draw: the SVG backend's error (`std::io::Error`) inside its kind.
pub type DrawError = DrawingAreaErrorKind<std::io::Error>;

/// A drawing failed inside plotters.
#[derive(Debug, thiserror::Error)]
#[error("drawing {figure}")]
pub struct PlotError {
    pub figure: String,
    #[source]
    pub source: DrawError,
}

/// A legend entry's mark: a short line in the series' colour.
pub fn legend_mark(colour: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
}

/// Draws the legend of a chart's labelled series, on a light box, at `position`.
pub fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    font_size: u32,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", font_size))
        .position(position)
        .draw()
}

/// Draws one figure of `size` pixels on a white page and hands back its SVG text.
pub fn render(
    figure: &str,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), DrawError>,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    (|| -> Result<(), DrawError> {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()
    })()
    .map_err(|source| PlotError {
        figure: figure.to_string(),
        source,
    })?;
    Ok(svg)
}

use super::{Artefact, Block, Context, ExportError, Exported, Exporter};
use crate::field::lambda_label;

/// Every figure.
pub struct Svg;

impl Exporter for Svg {
    fn export(&self, block: &Block, ctx: &Context) -> Result<Exported, ExportError> {
        let mix = ctx.mix;
        let lambda = lambda_label(Some(ctx.flow.lambda));
        let svg = |name: &str, text: String| Artefact::text(name, text);
        let mut out = Vec::new();
        match block {
            Block::Field(d) => {
                let title = format!(
                    "φˢ for a {mix} mix (large:small, small fraction {}), W̃ = {}",
                    d.small_fraction, ctx.flow.width
                );
                out.push(svg("field.svg", field_svg(d, &title)?))
            }
            Block::Loops(d) => {
                let title = format!("Loop periods, {mix} mix, {lambda}, W̃ = {}", ctx.flow.width);
                out.push(svg(
                    "loops.svg",
                    loops_svg(d, &title, LoopQuantity::Period)?,
                ));
                if ctx.drift {
                    let title = format!("Mean downslope speed per loop, {mix} mix, {lambda}");
                    out.push(svg("drift.svg", loops_svg(d, &title, LoopQuantity::Drift)?));
                }
            }
            Block::Study(d) => {
                out.push(svg(
                    "work-precision-evals.svg",
                    work_precision_svg(d, false)?,
                ));
                out.push(svg("work-precision-time.svg", work_precision_svg(d, true)?));
                out.push(svg("stability.svg", stability_svg(d)?));
                out.push(svg("cost-along-y.svg", cost_along_y_svg(d, 1e-10)?));
                if !d.approach.is_empty() {
                    out.push(svg("approach.svg", approach_svg(d)?));
                }
                if !d.error_bars.is_empty() {
                    out.push(svg("error-bars.svg", error_bars_svg(d)?));
                }
            }
            Block::Mixing(d) => {
                let what = format!("{mix} mix, {lambda}, W̃ = {}", ctx.flow.width);
                out.push(svg(
                    "recirculation.svg",
                    recirculation_svg(d, &format!("Recirculation-time distribution ({what})"))?,
                ));
                out.push(svg(
                    "residence.svg",
                    residence_svg(d, &format!("Residence by region along each loop ({what})"))?,
                ));
                if !d.lambda_family.is_empty() {
                    let mut title = format!("Mixing against Λ, {mix} mix, W̃ = {}", ctx.flow.width);
                    if let Some(flat) = d.lambda_family.iter().find(|m| m.wave.is_none()) {
                        title.push_str(&format!(
                            " (Λ = ∞, flat: I = 1, ΔU = {:.4})",
                            flat.longitudinal_segregation_rate
                        ));
                    }
                    let members: Vec<_> = d.lambda_family.iter().collect();
                    out.push(svg(
                        "mixing-vs-lambda.svg",
                        family_svg(&members, FamilyAxis::Lambda, &title)?,
                    ));
                }
                if !d.mix_family.is_empty() {
                    let title = format!("Mixing against the mix, {lambda}, W̃ = {}", ctx.flow.width);
                    let members: Vec<_> = d.mix_family.iter().map(|m| &m.mixing).collect();
                    out.push(svg(
                        "mixing-vs-mix.svg",
                        family_svg(&members, FamilyAxis::Mix, &title)?,
                    ));
                }
            }
            Block::Paths(d, _) => {
                let what = format!("{mix} mix, {lambda}, t̃ = 0 to {}", d.t_end);
                for (file, chart, title) in [
                    (
                        "dispersion.svg",
                        LineChart::Dispersion,
                        "Downslope spread of the released line against its ballistic limit",
                    ),
                    (
                        "stretching.svg",
                        LineChart::Stretching,
                        "Length of the released line",
                    ),
                    (
                        "layers.svg",
                        LineChart::Layers,
                        "Layers of the released line at its probe",
                    ),
                ] {
                    out.push(svg(
                        file,
                        line_svg(&d.line, chart, &format!("{title} ({what})"))?,
                    ));
                }
                if ctx.figures {
                    let what = format!("{mix} mix, {lambda}, t̃ = 0 to {}", d.t_end);
                    out.push(svg(
                        "paths-3d.svg",
                        paths_3d_svg(d, &format!("Paths released along x̃ = 0, z̃ = 1/2 ({what})"))?,
                    ));
                    out.push(svg(
                        "paths-axis.svg",
                        paths_axis_svg(d, &format!("Paths viewed down the vortex axis ({what})"))?,
                    ));
                }
            }
        }
        Ok(out.into())
    }
}
