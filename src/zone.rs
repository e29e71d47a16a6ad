//! The places a measure is split over: the five regions of the exact wave (§6.4, figure 12b;
//! the eye's two halves as one) and the two halves of the cell above and below the midline.

use crate::flow::Sheet;
use crate::wave::Region;
use serde::Serialize;

/// The places a measure is split over: the five regions of the wave (the eye's halves as one)
/// and the two halves of the cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RegionKey {
    PureSmall = 0,
    PureLarge = 1,
    Eye = 2,
    FanUpper = 3,
    FanLower = 4,
    Upper = 5,
    Lower = 6,
}

impl RegionKey {
    pub const COUNT: usize = 7;
    pub const ALL: [RegionKey; 7] = [
        RegionKey::PureSmall,
        RegionKey::PureLarge,
        RegionKey::Eye,
        RegionKey::FanUpper,
        RegionKey::FanLower,
        RegionKey::Upper,
        RegionKey::Lower,
    ];
    /// The five regions of the wave, which tile the cell (as do the two halves).
    pub const REGIONS: [RegionKey; 5] = [
        RegionKey::PureSmall,
        RegionKey::PureLarge,
        RegionKey::Eye,
        RegionKey::FanUpper,
        RegionKey::FanLower,
    ];

    pub fn of_region(r: Region) -> RegionKey {
        match r {
            Region::PureSmall => RegionKey::PureSmall,
            Region::PureLarge => RegionKey::PureLarge,
            Region::UpperEye | Region::LowerEye => RegionKey::Eye,
            Region::UpperFan => RegionKey::FanUpper,
            Region::LowerFan => RegionKey::FanLower,
        }
    }

    pub fn of_sheet(s: Sheet) -> RegionKey {
        match s {
            Sheet::Upper => RegionKey::Upper,
            Sheet::Lower => RegionKey::Lower,
        }
    }

    /// The name used in every output.
    pub fn name(self) -> &'static str {
        match self {
            RegionKey::PureSmall => "pure_small",
            RegionKey::PureLarge => "pure_large",
            RegionKey::Eye => "eye",
            RegionKey::FanUpper => "fan_upper",
            RegionKey::FanLower => "fan_lower",
            RegionKey::Upper => "upper_half",
            RegionKey::Lower => "lower_half",
        }
    }
}

/// One value per [`RegionKey`], serialised under the keys' names.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Regional<T> {
    pub pure_small: T,
    pub pure_large: T,
    pub eye: T,
    pub fan_upper: T,
    pub fan_lower: T,
    pub upper_half: T,
    pub lower_half: T,
}

impl<T: Copy> Regional<T> {
    pub fn from_fn(f: impl Fn(RegionKey) -> T) -> Regional<T> {
        Regional {
            pure_small: f(RegionKey::PureSmall),
            pure_large: f(RegionKey::PureLarge),
            eye: f(RegionKey::Eye),
            fan_upper: f(RegionKey::FanUpper),
            fan_lower: f(RegionKey::FanLower),
            upper_half: f(RegionKey::Upper),
            lower_half: f(RegionKey::Lower),
        }
    }

    pub fn get(&self, k: RegionKey) -> T {
        match k {
            RegionKey::PureSmall => self.pure_small,
            RegionKey::PureLarge => self.pure_large,
            RegionKey::Eye => self.eye,
            RegionKey::FanUpper => self.fan_upper,
            RegionKey::FanLower => self.fan_lower,
            RegionKey::Upper => self.upper_half,
            RegionKey::Lower => self.lower_half,
        }
    }

    pub fn get_mut(&mut self, k: RegionKey) -> &mut T {
        match k {
            RegionKey::PureSmall => &mut self.pure_small,
            RegionKey::PureLarge => &mut self.pure_large,
            RegionKey::Eye => &mut self.eye,
            RegionKey::FanUpper => &mut self.fan_upper,
            RegionKey::FanLower => &mut self.fan_lower,
            RegionKey::Upper => &mut self.upper_half,
            RegionKey::Lower => &mut self.lower_half,
        }
    }
}
