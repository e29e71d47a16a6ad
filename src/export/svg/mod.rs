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

use plotters::chart::{MeshStyle, SeriesAnno};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontError, SizeDesc};
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};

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

/// Drawing units to a pixel of the written figure. Plotters puts every point on a whole unit of
/// its canvas, so curves drawn at 1:1 climb in whole-pixel stairs; drawn on a canvas `SCALE`
/// times the figure's size, which the SVG's `viewBox` maps back onto its width and height, they
/// step by 1/`SCALE` of a pixel, too little to see at 4x zoom.
pub const SCALE: u8 = 8;

/// `n` pixels of the figure in drawing units. Every length the figures give plotters (fonts,
/// marks, margins, dashes) goes through here, so that the figure looks as it did drawn at 1:1;
/// but stroke widths, which `Fine` scales.
pub fn px<T: From<u8> + std::ops::Mul<Output = T>>(n: T) -> T {
    n * T::from(SCALE)
}

/// The SVG backend on the fine canvas, its strokes widened to pixels of the figure: plotters
/// draws its own axes, ticks, grids and boxes one unit wide, and has no setter for some of them
/// (the 3-D axes), so stroke widths are given in pixels and scaled here, where every stroke
/// passes. Plotters writes an outlined rectangle as a `<rect>` without a `stroke-width`, one unit
/// wide whatever its style; outlines are drawn as paths instead, which carry their width.
pub struct Fine<'a>(SVGBackend<'a>);

/// A stroke `SCALE` times wider.
struct Wide<'s, S>(&'s S);

impl<S: plotters_backend::BackendStyle> plotters_backend::BackendStyle for Wide<'_, S> {
    fn color(&self) -> BackendColor {
        self.0.color()
    }
    fn stroke_width(&self) -> u32 {
        px(self.0.stroke_width())
    }
}

type Drawn = Result<(), DrawingErrorKind<std::io::Error>>;

impl DrawingBackend for Fine<'_> {
    type ErrorType = std::io::Error;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Drawn {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Drawn {
        self.0.present()
    }
    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Drawn {
        self.0.draw_pixel(point, color)
    }
    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Drawn {
        self.0.draw_line(from, to, &Wide(style))
    }
    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        (x0, y0): BackendCoord,
        (x1, y1): BackendCoord,
        style: &S,
        fill: bool,
    ) -> Drawn {
        if fill {
            return self.0.draw_rect((x0, y0), (x1, y1), style, true);
        }
        // From the middle of the top edge round, so that every corner is joined.
        let xm = x0 + (x1 - x0) / 2;
        let outline = [(xm, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0), (xm, y0)];
        self.0.draw_path(outline, &Wide(style))
    }
    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Drawn {
        self.0.draw_path(path, &Wide(style))
    }
    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Drawn {
        self.0.draw_circle(center, radius, &Wide(style), fill)
    }
    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Drawn {
        self.0.fill_polygon(vert, style)
    }
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Drawn {
        self.0.draw_text(text, style, pos)
    }
    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.0.estimate_text_size(text, style)
    }
}

/// A figure's drawing area.
pub type Area<'a> = DrawingArea<Fine<'a>, Shift>;

/// The figures' font at `size` pixels.
pub fn font(size: u32) -> FontDesc<'static> {
    ("sans-serif", f64::from(px(size))).into_font()
}

fn font_error<E: std::error::Error + Send + Sync>(e: FontError) -> DrawingAreaErrorKind<E> {
    DrawingAreaErrorKind::BackendError(DrawingErrorKind::FontError(Box::new(e)))
}

/// Plotters' tick marks, 5 % of the plotting area's smaller side but at most 5 pixels: plotters'
/// own bound is 5 drawing units.
pub fn tick_size() -> impl SizeDesc {
    5u32.percent().max(px(5))
}

/// `chart.configure_mesh()` with plotters' tick marks in pixels (see `tick_size`).
pub fn mesh<'a, 'b, X, Y, DB>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
    DB: DrawingBackend,
{
    let mut m = chart.configure_mesh();
    m.set_all_tick_mark_size(tick_size());
    m
}

/// `area.titled(text, ...)`: the title centred at the top of `area` in a `size`-pixel font, and
/// the area below it. Plotters leaves half the title's height above and below it, but at most 5
/// drawing units; here the gap, and the title's height, are those of the 1:1 layout, in pixels.
pub fn titled<'a>(area: &Area<'a>, text: &str, size: u32) -> Result<Area<'a>, DrawError> {
    let (_, h) = ("sans-serif", f64::from(size))
        .into_font()
        .box_size(text)
        .map_err(font_error)?;
    let gap = (h / 2).min(5);
    let (w, _) = area.dim_in_pixel();
    let style = TextStyle::from(font(size)).pos(Pos::new(HPos::Center, VPos::Top));
    area.draw_text(text, &style, (w as i32 / 2, px(gap) as i32))?;
    Ok(area.split_vertically(px(2 * gap + h)).1)
}

/// A chart's area: `area` less a margin of `margin` pixels, under `caption`, as
/// `ChartBuilder::margin(..).caption(..)` lays it out (see `titled`).
pub fn captioned<'a>(
    area: &Area<'a>,
    margin: u32,
    caption: &str,
    size: u32,
) -> Result<Area<'a>, DrawError> {
    let m = px(margin);
    titled(&area.margin(m, m, m, m), caption, size)
}

/// A legend entry's mark: a short line in the series' colour.
pub fn legend_mark(colour: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + px(20), y)], colour.stroke_width(2))
}

/// A chart's legend: the labels of its series, kept so that the legend's box can be placed.
/// Plotters sets the box 5 drawing units in from the plotting area's edges, which it cannot be
/// told otherwise; the box is placed here where plotters would put it at 1:1, from its size.
#[derive(Default)]
pub struct Legend(Vec<String>);

impl Legend {
    /// Gives `series` its `label` and its legend `mark`.
    pub fn add<'a, DB, E, F>(
        &mut self,
        series: &mut SeriesAnno<'a, DB>,
        label: impl Into<String>,
        mark: F,
    ) where
        DB: DrawingBackend + 'a,
        E: IntoDynElement<'a, DB, (i32, i32)>,
        F: Fn((i32, i32)) -> E + 'a,
    {
        let label = label.into();
        series.label(label.clone()).legend(mark);
        self.0.push(label);
    }

    /// Draws the legend, in a `font_size`-pixel font, on a light box, at `position` (a
    /// `Coordinate` in pixels from the plotting area's top left corner).
    pub fn draw<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
        &self,
        chart: &mut ChartContext<'a, DB, CT>,
        font_size: u32,
        position: SeriesLabelPosition,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        // Plotters' lengths: the marks' column, the margin inside the box, the box's inset.
        let (marks, margin, inset) = (px(30), px(10), px(5));
        let style = TextStyle::from(font(font_size));
        let mut text = MultiLineText::<(i32, i32), &str>::new((0, 0), &style);
        for label in &self.0 {
            text.push_line(label.as_str());
        }
        let (tw, th) = text.estimate_dimension().map_err(font_error)?;
        let (w, h) = (tw + marks + 2 * margin, th + 2 * margin);
        let (aw, ah) = chart.plotting_area().dim_in_pixel();
        let (aw, ah) = (aw as i32, ah as i32);
        use SeriesLabelPosition::*;
        let x = match position {
            UpperLeft | MiddleLeft | LowerLeft => inset,
            UpperMiddle | MiddleMiddle | LowerMiddle => (aw - w) / 2,
            UpperRight | MiddleRight | LowerRight => aw - w - inset,
            Coordinate(x, _) => px(x),
        };
        let y = match position {
            UpperLeft | UpperMiddle | UpperRight => inset,
            MiddleLeft | MiddleMiddle | MiddleRight => (ah - h) / 2,
            LowerLeft | LowerMiddle | LowerRight => ah - h - inset,
            Coordinate(_, y) => px(y),
        };
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(style)
            .legend_area_size(marks)
            .margin(margin)
            .position(Coordinate(x, y))
            .draw()
    }
}

/// Draws one figure of `size` pixels on a white page and hands back its SVG text: drawn on a
/// canvas `SCALE` times larger, which the root's `viewBox` shrinks to `size`.
pub fn render(
    figure: &str,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), DrawError>,
) -> Result<String, PlotError> {
    let canvas = (px(size.0), px(size.1));
    let mut svg = String::new();
    let fail = |source| PlotError {
        figure: figure.to_string(),
        source,
    };
    (|| -> Result<(), DrawError> {
        let root = Fine(SVGBackend::with_string(&mut svg, canvas)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()
    })()
    .map_err(fail)?;
    // The root as plotters writes it, its width and height those of the canvas; a header of any
    // other form is refused rather than guessed at.
    let root = |(w, h): (u32, u32)| {
        format!(
            "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {} {}\" ",
            canvas.0, canvas.1
        )
    };
    match svg.strip_prefix(&root(canvas)) {
        Some(rest) => Ok(root(size) + rest),
        None => Err(fail(DrawingAreaErrorKind::BackendError(
            DrawingErrorKind::DrawingError(std::io::Error::other(format!(
                "plotters wrote an SVG root other than {:?}",
                root(canvas)
            ))),
        ))),
    }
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
