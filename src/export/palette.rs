//! One palette for every output: the SVG figures and the MCAP recordings draw with the same
//! colours.

use crate::integrate::Method;
use crate::tracer::Species;
use plotters::style::RGBColor;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::colors::{BLACK, WHITE};

/// Perceptual colormap for `φ^s`: viridis, 0 (pure large) dark to 1 (pure small) yellow.
pub fn phi_colour(phi: f64) -> RGBColor {
    ViridisRGB::get_color(phi.clamp(0.0, 1.0))
}

/// Shocks (6.25), (6.31).
pub const SHOCK: RGBColor = RGBColor(220, 30, 40);
/// Lead characteristics (6.22), (6.28).
pub const LEAD: RGBColor = RGBColor(0, 215, 230);
/// Eye boundaries (6.33), (6.34).
pub const EYE: RGBColor = WHITE;
/// Reference lines: `ỹ_A`, `ỹ_C`, the centre, singular points.
pub const GUIDE: RGBColor = RGBColor(120, 120, 120);

/// The release line of figures 13/14 (orange).
pub const RELEASE: RGBColor = RGBColor(255, 140, 0);
/// The line at the end time (red).
pub const END_LINE: RGBColor = RGBColor(230, 15, 15);
/// The paper's five highlighted paths: magenta, yellow, cyan, white, green.
pub const HIGHLIGHT: [RGBColor; 5] = [
    RGBColor(255, 0, 255),
    RGBColor(255, 235, 0),
    RGBColor(0, 230, 255),
    RGBColor(255, 255, 255),
    RGBColor(0, 200, 30),
];

/// One colour per region of the wave in the mixing charts: the pure phases as in `φ^s`'s map
/// (yellow small, dark large), the eye grey, the fans orange (upper, at A) and red (lower, at C).
pub fn region_colour(k: crate::mixing::RegionKey) -> RGBColor {
    use crate::mixing::RegionKey::*;
    match k {
        PureSmall => RGBColor(225, 200, 0),
        PureLarge => RGBColor(60, 20, 90),
        Eye => RGBColor(120, 120, 120),
        FanUpper => RGBColor(240, 120, 0),
        FanLower => RGBColor(200, 30, 60),
        Upper => RGBColor(31, 90, 220),
        Lower => RGBColor(20, 150, 40),
    }
}

/// Colours of figure 15: bulk blue, small black, large green.
pub fn species_colour(s: Species) -> RGBColor {
    match s {
        Species::Bulk => RGBColor(31, 90, 220),
        Species::Small => BLACK,
        Species::Large => RGBColor(20, 150, 40),
    }
}

/// One colour per method, in the order of [`Method::ALL`]; a new method past the end reuses
/// them in turn.
const METHOD_COLOURS: [RGBColor; 5] = [
    RGBColor(230, 130, 0),
    RGBColor(100, 160, 230),
    RGBColor(210, 40, 40),
    RGBColor(20, 70, 190),
    RGBColor(20, 130, 60),
];

/// Colour and dash of a method in the study charts: plain runs dashed, region runs solid.
pub fn method_style(m: Method) -> (RGBColor, bool) {
    (
        METHOD_COLOURS[m.index() % METHOD_COLOURS.len()],
        !m.uses_regions(),
    )
}

/// A colour as the `[0, 1]` channels the MCAP schemas use.
pub fn unit_rgb(c: RGBColor) -> [f64; 3] {
    [c.0 as f64 / 255.0, c.1 as f64 / 255.0, c.2 as f64 / 255.0]
}
