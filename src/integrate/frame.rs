//! Where a run's state is measured from: the vortex centre (or a fan centre), or, for a loop
//! that starts next to a wall, the nearest wall and the base or the surface, switched as the
//! tracer goes round (see the README, "Loops by the walls").
//!
//! A loop that starts `d` from a side wall hugs the whole cell boundary: both walls, the base
//! and the surface, each at a distance of about `d`. Measured from the centre, `y - W/2` and
//! `z - 1/2` hold such a distance only to `ulp(W/2)`, and the integrators' tolerances act on
//! `W/2` rather than on `d`, while the period (logarithmic in `d`, figure 15) needs `d` itself
//! to the tolerance. Measured from the wall, in units of the start's own distance, the state
//! keeps `d` to its last bit, `sin(πy/W)` and `z(1 - z)` of (4.16)-(4.17) are evaluated from the
//! distances without cancellation, and the tolerances act relative to the distances.

use super::State;
use crate::flow::{Cell, Centred, Point, bagnold};

/// Where one coordinate is measured from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Axis {
    /// From `at` in the cell, whose offset from the cell's middle is `off`: the state holds
    /// `(coordinate - at) / unit`: the unit is 1, but for a small loop's second run (see
    /// [`Frame::start`]).
    Centre { at: f64, off: f64, unit: f64 },
    /// From the low wall (`y = 0`, or the base `z = 0`), in units of the frame's scale.
    Low,
    /// From the high wall (`y = W`, or the surface `z = 1`), in units of the frame's scale.
    High,
}

/// The origin of each coordinate of a state, and the unit of the wall-relative ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub y: Axis,
    pub z: Axis,
    /// The unit of a wall-relative coordinate: a power of two at most the start's distance
    /// from its wall, so that the conversion of the start is exact.
    pub scale: f64,
    /// Whether the run switches to wall-relative coordinates near the walls.
    pub walls: bool,
    /// The run's own centred `y` axis, which it returns to away from the walls.
    pub home: Axis,
    /// The cell `y` of the fan centres A and C (both on the midline), which the run's `y` is
    /// measured from while it passes close to one ([`FAN_ENTER`]); `None` for bulk grains, and
    /// for a centre left to the wall's frame ([`Frame::start`]).
    pub fans: [Option<f64>; 2],
}

/// A start closer to a side wall than this share of `W` is integrated in wall-relative
/// coordinates wherever it passes near the cell's boundary. Farther out, `ulp(W/2)/d` and
/// `rtol W/(2d)` stay below 1e-14 and 50 rtol, which the centred frame meets.
pub const WALL_FRAME_REACH: f64 = 1e-2;

/// A coordinate switches to its wall's frame closer than this share of its span (`W`, or the
/// depth 1) to the wall, and back to the centred frame farther than [`LEAVE`]: the gap keeps a
/// tracer from switching back and forth along a stretch that runs at the threshold.
const ENTER: f64 = 0.2;
const LEAVE: f64 = 0.3;

/// A run's `y` is measured from a fan centre (A or C) while the tracer is closer to it than
/// this share of the centre's own distance from the vortex centre (or of four times its
/// distance from the nearer wall, [`fan_reach`]), and from its own origin (or a wall) again
/// farther than [`FAN_LEAVE`] of it. Next to a fan centre the field changes on the scale of
/// the distance to it (the fans (6.21), (6.27) are functions of the angle about A or C), while
/// a `y` measured from the vortex centre keeps that distance only to the tolerances acting on
/// `|ξ - W/2|`. A loop that starts `d` from a side wall passes both: small
/// grains by the left wall cross the midline again about `0.75 d` left of C, large grains by
/// the right wall the same distance right of A, so that measured from the centre their
/// periods were off by `10³-10⁴ rtol` at `d = 1e-6 W`, growing like `1/d`.
pub const FAN_ENTER: f64 = 0.1;
const FAN_LEAVE: f64 = 0.2;

/// The distance from fan centre `f` that [`FAN_ENTER`] and [`FAN_LEAVE`] are shares of: its
/// distance from the vortex centre, or four times its distance from the nearer wall when that
/// is less, so that the fan's axis (out to `0.8` of that distance) never takes `y` from a
/// wall's frame along the wall itself. Capped at the wall distance itself, C at 30:70 (0.35 from
/// the right wall) lost the reach that halves the figure-15 sweep's largest error (large
/// grains: 3.9e-10 of the period became 8.4e-10 again).
fn fan_reach(width: f64, f: f64) -> f64 {
    (f - 0.5 * width).abs().min(4.0 * f.min(width - f))
}

/// Whether a run from `y0` is measured from the walls near them: its start lies within
/// [`WALL_FRAME_REACH`] of a side wall.
pub fn in_wall_band(cell: &Cell, y0: f64) -> bool {
    let d = cell.wall_distance(y0);
    d > 0.0 && d < WALL_FRAME_REACH * cell.width
}

/// The largest power of two not above `d > 0` (its exponent bits alone), so that dividing by
/// it is exact; for a subnormal `d`, the least normal power, by which division is exact too.
pub fn power_of_two_at_most(d: f64) -> f64 {
    if d >= f64::MIN_POSITIVE {
        f64::from_bits(d.to_bits() & 0x7ff0_0000_0000_0000)
    } else {
        f64::MIN_POSITIVE
    }
}

impl Axis {
    /// The coordinate in the cell, for a state value `a` on an axis of length `span`.
    #[inline]
    fn cell(self, a: f64, span: f64, scale: f64) -> f64 {
        match self {
            Axis::Centre { at, unit, .. } => at + a * unit,
            Axis::Low => a * scale,
            Axis::High => span + a * scale,
        }
    }

    /// The coordinate measured from the cell's middle.
    #[inline]
    fn centred(self, a: f64, span: f64, scale: f64) -> f64 {
        match self {
            Axis::Centre { off, unit, .. } => off + a * unit,
            Axis::Low => a * scale - 0.5 * span,
            Axis::High => 0.5 * span + a * scale,
        }
    }

    /// The state value of cell coordinate `c` on this axis.
    #[inline]
    fn of(self, c: f64, span: f64, scale: f64) -> f64 {
        match self {
            Axis::Centre { at, unit, .. } => (c - at) / unit,
            Axis::Low => c / scale,
            Axis::High => (c - span) / scale,
        }
    }

    /// How much one unit of the state value is in the cell.
    #[inline]
    pub fn unit(self, scale: f64) -> f64 {
        match self {
            Axis::Centre { unit, .. } => unit,
            _ => scale,
        }
    }

    /// The axis a coordinate `c` (in the cell) should be measured on, if not this one.
    fn next(self, c: f64, span: f64, centre: Axis) -> Option<Axis> {
        let enter = ENTER * span;
        let leave = LEAVE * span;
        match self {
            Axis::Centre { .. } if c < enter => Some(Axis::Low),
            Axis::Centre { .. } if c > span - enter => Some(Axis::High),
            Axis::Low if c > leave => Some(centre),
            Axis::High if c < span - leave => Some(centre),
            _ => None,
        }
    }
}

impl Frame {
    /// The frame of a run from `y0`: measured from `at` (`off = at - W/2`; the vortex centre,
    /// or a fan centre), and from the start's wall when it lies within [`WALL_FRAME_REACH`].
    ///
    /// Measured from its origin, both coordinates are in units of `unit` (a power of two: 1, but
    /// for a small loop's second run in units of its own size, see
    /// [`crate::integrate::run_loop_in`]), so that `atol` acts relative to that size, as it does
    /// next to a wall.
    pub fn start(
        cell: &Cell,
        y0: f64,
        (at, off): (f64, f64),
        fans: Option<[f64; 2]>,
        unit: f64,
    ) -> Frame {
        let w = cell.width;
        let d = cell.wall_distance(y0);
        let walls = in_wall_band(cell, y0);
        let scale = if walls { power_of_two_at_most(d) } else { 1.0 };
        let home = Axis::Centre { at, off, unit };
        // A fan centre inside the wall band is left to the wall's frame, which holds both the
        // distance from the wall and from the centre in units of the start's distance; measured
        // from the centre, unscaled, a loop `d` from the wall keeps `d` only to `atol` (large
        // grains at `ξ_A + 1e-12`, Λ = 0.05, 99:1, where `ξ_A = 3.2e-5`: 1.9e-6 off, and
        // uncertain; in the wall's frame alone, `ok` with a bar of 6.5e-8 of the period).
        let fans = fans.map_or([None; 2], |fs| {
            fs.map(|f| (!(walls && cell.wall_distance(f) < WALL_FRAME_REACH * w)).then_some(f))
        });
        let centre = Frame {
            y: home,
            z: Axis::Centre {
                at: 0.5,
                off: 0.0,
                unit,
            },
            scale,
            walls,
            home,
            fans,
        };
        let y = if walls {
            if y0 < 0.5 * w { Axis::Low } else { Axis::High }
        } else {
            centre.y
        };
        Frame { y, ..centre }
    }

    /// The state of cell coordinates `(y, z[, x])` in this frame.
    pub fn of_cell<const N: usize>(&self, width: f64, c: &State<N>) -> State<N> {
        let mut s = *c;
        s[0] = self.y.of(c[0], width, self.scale);
        s[1] = self.z.of(c[1], 1.0, self.scale);
        s
    }

    /// State `s` of this frame in frame `to`. Only the coordinates whose axis changes go
    /// through the cell: through it, a distance of `1e-12` from the surface would keep only
    /// `ulp(1)` of itself.
    pub fn rebase<const N: usize>(&self, width: f64, to: &Frame, s: &State<N>) -> State<N> {
        let mut out = *s;
        if to.y != self.y {
            out[0] = to.y.of(self.cell_y(width, s[0]), width, to.scale);
        }
        if to.z != self.z {
            out[1] = to.z.of(self.cell_z(s[1]), 1.0, to.scale);
        }
        out
    }

    /// A state of this frame in cell coordinates `(y, z[, x])`.
    pub fn cell_state<const N: usize>(&self, width: f64, s: &State<N>) -> State<N> {
        let mut c = *s;
        c[0] = self.cell_y(width, s[0]);
        c[1] = self.cell_z(s[1]);
        c
    }

    #[inline]
    pub fn cell_y(&self, width: f64, a: f64) -> f64 {
        self.y.cell(a, width, self.scale)
    }

    #[inline]
    pub fn cell_z(&self, b: f64) -> f64 {
        self.z.cell(b, 1.0, self.scale)
    }

    /// The `y` the field is evaluated at: `W/2 + η` on a centred axis, as every formula of the
    /// centred frame takes it.
    #[inline]
    pub fn field_y(&self, width: f64, a: f64) -> f64 {
        match self.y {
            Axis::Centre { .. } => 0.5 * width + self.eta(width, a),
            _ => self.cell_y(width, a),
        }
    }

    /// `η = y - W/2`.
    #[inline]
    pub fn eta(&self, width: f64, a: f64) -> f64 {
        self.y.centred(a, width, self.scale)
    }

    /// `ζ = z - 1/2`; exactly the state's own on the centred axis.
    #[inline]
    pub fn zeta(&self, b: f64) -> f64 {
        self.z.centred(b, 1.0, self.scale)
    }

    /// The cell units of one unit of each state coordinate, `(y, z)`.
    #[inline]
    pub fn units(&self) -> (f64, f64) {
        (self.y.unit(self.scale), self.z.unit(self.scale))
    }

    /// The flow (4.16)-(4.17), (6.5) at state `(a, b)`: from the centred coordinates where the
    /// axes are centred (as [`Cell::centred`]), and from the wall distances where they are
    /// not, `sin(πd/W)` and `e(1 - e)` at a distance `d` from a side wall and `e` from the base
    /// or the surface.
    #[inline]
    pub fn point(&self, cell: &Cell, a: f64, b: f64) -> Point {
        let w = cell.width;
        let eta = self.eta(w, a);
        let zeta = self.zeta(b);
        let y = self.field_y(w, a);
        if let (Axis::Centre { .. }, Axis::Centre { .. }) = (self.y, self.z) {
            return Point {
                y,
                eta,
                zeta,
                flow: cell.centred(eta, zeta),
            };
        }
        let k = std::f64::consts::PI / w;
        let (s, ds) = match self.y {
            Axis::Centre { .. } => {
                let (sn, cs) = (k * eta).sin_cos();
                (cs, -k * sn)
            }
            Axis::Low => {
                let (sn, cs) = (k * a * self.scale).sin_cos();
                (sn, k * cs)
            }
            Axis::High => {
                let (sn, cs) = (-k * a * self.scale).sin_cos();
                (sn, -k * cs)
            }
        };
        // `z(1 - z)` and `2z - 1`.
        let (q, two_zeta) = match self.z {
            Axis::Centre { .. } => (0.25 - zeta * zeta, 2.0 * zeta),
            Axis::Low => {
                let e = b * self.scale;
                (e * (1.0 - e), 2.0 * e - 1.0)
            }
            Axis::High => {
                let e = -b * self.scale;
                (e * (1.0 - e), 1.0 - 2.0 * e)
            }
        };
        Point {
            y,
            eta,
            zeta,
            flow: Centred {
                s,
                v: two_zeta * s,
                w: ds * q,
                psi: -s * q,
            },
        }
    }

    /// The Bagnold speed (7.4) at state height `b`; from the depth below the surface when it is
    /// measured there.
    #[inline]
    pub fn u(&self, b: f64) -> f64 {
        match self.z {
            Axis::High => {
                let e = (-b * self.scale).max(0.0);
                1.0 - e * e.sqrt()
            }
            _ => bagnold(self.cell_z(b)),
        }
    }

    /// The `y` axis measured from fan centre `f` (at `y = f` in the cell): the run's own when
    /// it is measured from `f`, else unscaled.
    fn fan_axis(&self, width: f64, f: f64) -> Axis {
        match self.home {
            Axis::Centre { at, .. } if at == f => self.home,
            _ => Axis::Centre {
                at: f,
                off: f - 0.5 * width,
                unit: 1.0,
            },
        }
    }

    /// The `y` axis a run at cell `y` and `ζ` should be measured on, if not its present one.
    ///
    /// Next to a fan centre (within [`FAN_ENTER`] of its reach, [`fan_reach`], and
    /// until it is farther than [`FAN_LEAVE`]) that is the fan centre's axis, unscaled, unless
    /// the run is measured from that centre already; leaving it, the run goes back to its home
    /// or a wall's axis.
    fn next_y(&self, width: f64, y: f64, zeta: f64) -> Option<Axis> {
        let fans = self.fans;
        let centre_at = match self.y {
            Axis::Centre { at, .. } => Some(at),
            _ => None,
        };
        // On a fan centre's axis, the run stays on it until FAN_LEAVE.
        let near = fans.iter().flatten().copied().find(|&f| {
            let share = if self.y == self.fan_axis(width, f) {
                FAN_LEAVE
            } else {
                FAN_ENTER
            };
            (y - f).hypot(zeta) < share * fan_reach(width, f)
        });
        let want = match near {
            Some(f) => self.fan_axis(width, f),
            None if centre_at.is_some_and(|at| fans.contains(&Some(at))) && self.y != self.home => {
                if self.walls {
                    self.home.next(y, width, self.home).unwrap_or(self.home)
                } else {
                    self.home
                }
            }
            None if self.walls => return self.y.next(y, width, self.home),
            None => return None,
        };
        (want != self.y).then_some(want)
    }

    /// The frame state `s` should be measured in, when it is not this one. The midline's axis
    /// keeps the unit of the `y` axis when that is the run's own home, and is unscaled
    /// otherwise.
    pub fn next<const N: usize>(&self, width: f64, s: &State<N>) -> Option<Frame> {
        if !self.walls && self.fans == [None; 2] {
            return None;
        }
        let y = self.next_y(width, self.cell_y(width, s[0]), self.zeta(s[1]));
        let mut z = if self.walls {
            let centre_z = Axis::Centre {
                at: 0.5,
                off: 0.0,
                unit: 1.0,
            };
            self.z.next(self.cell_z(s[1]), 1.0, centre_z)
        } else {
            None
        };
        let new_y = y.unwrap_or(self.y);
        if let Axis::Centre { .. } = z.unwrap_or(self.z) {
            let unit = if new_y == self.home {
                self.home.unit(1.0)
            } else {
                1.0
            };
            let want = Axis::Centre {
                at: 0.5,
                off: 0.0,
                unit,
            };
            z = (want != self.z).then_some(want);
        }
        if y.is_none() && z.is_none() {
            return None;
        }
        Some(Frame {
            y: new_y,
            z: z.unwrap_or(self.z),
            ..*self
        })
    }

    /// The `y` of state value `a` relative to the run's own origin, as its span is kept: the
    /// state value itself on its own centred axis.
    #[inline]
    pub fn y_from_home(&self, width: f64, a: f64) -> f64 {
        match (self.y, self.home) {
            (y, home) if y == home => a * home.unit(1.0),
            (_, Axis::Centre { at, .. }) => self.cell_y(width, a) - at,
            _ => self.cell_y(width, a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: f64 = 1.85;
    /// A and C of the 30:70 wave at Λ = 3/2 (`stripes wave`).
    const FANS: [f64; 2] = [0.9974967602555002, 1.5030509911798233];

    /// `y` measured from C, unscaled.
    fn unscaled_at_c() -> Axis {
        Axis::Centre {
            at: FANS[1],
            off: FANS[1] - 0.5 * W,
            unit: 1.0,
        }
    }

    fn at(frame: &Frame, y: f64, zeta: f64) -> State<2> {
        frame.of_cell(W, &State::<2>::new(y, 0.5 + zeta))
    }

    #[test]
    fn y_is_measured_from_a_fan_centre_while_passing_next_to_it() {
        let cell = Cell::new(W);
        let home = Frame::start(&cell, 0.3, (0.5 * W, 0.0), Some(FANS), 1.0);
        let c = FANS[1];
        // C's reach is its distance from the vortex centre: it lies nearer the right wall, but
        // not four times nearer; a centre 1/16 from the left wall reaches four times that.
        let reach = c - 0.5 * W;
        assert_eq!(fan_reach(W, c), reach);
        assert_eq!(fan_reach(W, 0.0625), 0.25);
        // Far from both fan centres, nothing changes.
        assert_eq!(home.next(W, &at(&home, c - 0.5 * reach, 0.0)), None);
        // Within FAN_ENTER of C, y is measured from C.
        let near = at(&home, c, -0.09 * reach);
        let fan = home.next(W, &near).expect("switches next to C");
        assert_eq!(fan.y, unscaled_at_c());
        assert_eq!(fan.z, home.z);
        // Between FAN_ENTER and FAN_LEAVE it stays (hysteresis), and beyond it goes home.
        assert_eq!(fan.next(W, &at(&fan, c + 0.15 * reach, 0.0)), None);
        let back = fan
            .next(W, &at(&fan, c + 0.25 * reach, 0.0))
            .expect("leaves C");
        assert_eq!(back.y, home.y);
        // The span is kept from the home origin on either axis.
        let s = at(&fan, c + 0.01, 0.0);
        assert!((fan.y_from_home(W, s[0]) - (c + 0.01 - 0.5 * W)).abs() < 1e-15);
        // A small loop's second run from next to C, in units of a power of two at most its
        // size: the start converts exactly, and the run keeps its axis next to C.
        let y0 = c + 3e-8;
        let own = Frame::start(&cell, y0, (c, c - 0.5 * W), Some(FANS), 2f64.powi(-25));
        assert_eq!(own.y.unit(1.0), 2f64.powi(-25));
        assert_eq!(own.z.unit(1.0), 2f64.powi(-25));
        let s = at(&own, y0, 0.0);
        assert_eq!(s[0] * 2f64.powi(-25), y0 - c);
        assert_eq!(own.next(W, &s), None);
        assert_eq!(own.y_from_home(W, s[0]), y0 - c);
        // Measured from C already, it keeps its axis farther out too.
        assert_eq!(own.next(W, &at(&own, c - 0.25 * reach, 0.0)), None);
        // Bulk runs (no fans) and frames away from the walls never switch.
        let bulk = Frame::start(&cell, 0.3, (0.5 * W, 0.0), None, 1.0);
        assert_eq!(bulk.next(W, &at(&bulk, c, 0.0)), None);
    }

    #[test]
    fn next_to_a_wall_the_fan_centre_takes_y_and_gives_it_back_to_the_wall() {
        let cell = Cell::new(W);
        // A start 1e-8 W from the right wall: y from that wall, next to C (which lies within
        // 0.2 W of that wall) from C, then from the wall again.
        let y0 = W - 1e-8 * W;
        let home = Frame::start(&cell, y0, (0.5 * W, 0.0), Some(FANS), 1.0);
        assert_eq!(home.y, Axis::High);
        let c = FANS[1];
        // The fan centre wins while close to it...
        let fan = home
            .next(W, &at(&home, c, 1e-4))
            .expect("switches next to C");
        assert_eq!(fan.y, unscaled_at_c());
        // ...and leaving it, still next to the wall, y goes back to the wall's frame.
        let back = fan.next(W, &at(&fan, W - 0.05, 0.0)).expect("leaves C");
        assert_eq!(back.y, Axis::High);
        // Leaving it towards the middle, to the home axis.
        let back = fan
            .next(W, &at(&fan, c - 0.3 * (c - 0.5 * W), 0.0))
            .expect("leaves C");
        assert_eq!(back.y, home.home);
    }
}
