//! Helpers shared by the integration tests: an independent quadrature, a small RNG and
//! 40-digit reference periods.
#![allow(dead_code)]

/// 8-point Gauss-Legendre nodes and weights on [-1, 1].
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_48),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

pub fn gauss8<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64) -> f64 {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    GL8.iter().map(|&(x, w)| w * f(c + h * x)).sum::<f64>() * h
}

/// Adaptive Gauss-Legendre: halves an interval until the two-half estimate agrees with the
/// whole to `tol` (scaled by the interval's share of the total).
pub fn adaptive<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, tol: f64) -> f64 {
    fn rec<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64, whole: f64, tol: f64, depth: u32) -> f64 {
        let m = 0.5 * (a + b);
        let (l, r) = (gauss8(f, a, m), gauss8(f, m, b));
        if !(l + r).is_finite() {
            return f64::NAN;
        }
        if depth > 40 || (l + r - whole).abs() <= tol {
            l + r
        } else {
            rec(f, a, m, l, 0.5 * tol, depth + 1) + rec(f, m, b, r, 0.5 * tol, depth + 1)
        }
    }
    rec(f, a, b, gauss8(f, a, b), tol, 0)
}

/// Points in `[a, b]` where `label(t)` changes, each located by bisection to round-off, found by
/// scanning `n` samples; returned with both ends.
pub fn breakpoints<L: PartialEq, F: Fn(f64) -> L>(label: F, a: f64, b: f64, n: usize) -> Vec<f64> {
    let mut out = vec![a];
    let mut t0 = a;
    let mut l0 = label(a);
    for k in 1..=n {
        let t1 = a + (b - a) * k as f64 / n as f64;
        let l1 = label(t1);
        if l1 != l0 {
            let (mut lo, mut hi) = (t0, t1);
            loop {
                let m = 0.5 * (lo + hi);
                if m <= lo || m >= hi {
                    break;
                }
                if label(m) == l0 { lo = m } else { hi = m }
            }
            out.push(hi);
        }
        t0 = t1;
        l0 = l1;
    }
    out.push(b);
    out
}

/// xorshift64*: deterministic test data without a dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
}

/// The bulk period `T = 2∫ dξ / √(s² + 4ψ0 s)` over the streamline through `(y0, 1/2)` of a cell
/// of width `w`, with `ψ0 = -s0/4`. With `η = ξ - W/2 = η0 sin u` the inverse-square-root ends
/// at the turning points `η = ±η0` go away and the integrand is smooth on `[-π/2, π/2]`.
pub fn bulk_period(w: f64, y0: f64) -> f64 {
    use std::f64::consts::PI;
    let eta0 = (y0 - 0.5 * w).abs();
    let k = PI / w;
    let a = 0.5 * k * eta0;
    // sin(a t)/t, finite as t -> 0.
    let sinc = |t: f64| if t == 0.0 { a } else { (a * t).sin() / t };
    let f = |u: f64| {
        let eta = eta0 * u.sin();
        let sv = (k * eta).cos();
        // s - s0 = cos(kη) - cos(kη0) = 2 sin(a(1+σ)) sin(a(1-σ)) with σ = sin u, and
        // (1+σ)(1-σ) = cos²u cancels the cos u of dη = η0 cos u du.
        let q = 0.25 * PI - 0.5 * u;
        let (one_minus, one_plus) = (2.0 * q.sin().powi(2), 2.0 * q.cos().powi(2));
        let dd = 2.0 * sinc(one_plus) * sinc(one_minus);
        eta0 / (sv * dd).sqrt()
    };
    2.0 * adaptive(&f, -0.5 * PI, 0.5 * PI, 1e-14)
}

/// Runs the `stripes` binary in `dir`.
pub fn stripes(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_stripes"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run stripes")
}

/// What a run printed on stderr.
pub fn text(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The paper's flow for 30:70: Λ = 3/2, W = 1.85.
pub const FLOW_30_70: stripes::flow::Flow = stripes::flow::Flow {
    lambda: 1.5,
    width: 1.85,
    small_fraction: 0.7,
};

/// A release of every species with the default settings, ending at `t_end`.
pub fn release(tracers: usize, t_end: f64, dt: f64) -> stripes::paths::Release {
    stripes::paths::Release {
        species: stripes::tracer::Species::ALL.to_vec(),
        tracers,
        t_end,
        dt,
        settings: stripes::integrate::Settings {
            t_max: t_end,
            ..Default::default()
        },
        refine_cap: stripes::paths::END_LINE_CAP,
        resolution: stripes::paths::MESH_GAP,
    }
}

/// 40-digit reference periods of closed-form loops (`tests/tools/mp_small_loop.py`, `--large`
/// for large grains; computed again on 2026-12-17 with the lower fan from where its path meets
/// the eye's chord, see `Crossings::xi2_lower`) where the closed form's bar is hardest to earn: `(Λ, small fraction,
/// species, y0, period)`. Next to the fan centres at Λ = 1.5 (the start's rounding), then ends by
/// the midline, a wall, and small Λ (the crossings' rounding), from the adversarial rounds.
pub const MP_REFERENCES: [(f64, f64, stripes::tracer::Species, f64, f64); 10] = {
    use stripes::tracer::Species::{Large, Small};
    [
        (1.5, 0.5, Large, 1.2179343432964291, 0.0018430368165482075),
        (1.5, 0.5, Small, 0.632065656703571, 0.0018430369686260593),
        (1.5, 0.7, Large, 1.5030509912798233, 9.589243502024809e-05),
        (1.5, 0.5, Small, 0.632065719909151, 7.330514088695221e-06),
        (1.5, 0.5, Large, 1.2179342800998596, 2.3182041547937897e-05),
        (1.5, 0.7, Small, 0.8525032397435, 5.247500638988428),
        (0.3, 0.5, Small, 0.24677908578171076, 6.593865207118176),
        (1.5, 0.5, Small, 1.85e-7, 21.142890991097264),
        (0.05, 0.7, Large, 1.8295028565420837, 10.56842672623194),
        (0.05, 0.1, Small, 0.002741003638091414, 12.974311794405677),
    ]
};

/// 40-digit reference periods of loops through the wave from next to a wall
/// (`tests/tools/mp_small_loop.py`, `--large` for large grains; 2026-12-17, again with the lower
/// fan from where its path meets the eye's chord): `(Λ, small fraction, species, y0, period,
/// period from ξ_2)`, small grains by the left wall and large by the right one, `1e-3 … 1e-12 W`
/// off it, where a loop runs along the fans' edges at about its own distance. The last is the
/// same loop with the lower fan taken from `ξ_2` (the tool's `period from xi2`, and its only
/// period before 2026-12-17): the other end of what the wave's doubles say. Where between `ξ_2`
/// and `ξ_2_lower` (`Crossings::xi2_lower`) the path leaves the eye is open to about 1e-16 of
/// `ξ`, and a region run projected across at the eye's exit lands between the two ends.
#[rustfmt::skip]
pub const MP_WALL_REFERENCES: [(f64, f64, stripes::tracer::Species, f64, f64, f64); 12] = {
    use stripes::tracer::Species::{Large, Small};
    [
        (1.5, 0.7, Small, 1.85e-8, 24.625969610466164, 24.62596961046829),
        (1.5, 0.7, Small, 1.85e-10, 30.049282834645243, 30.049282834666496),
        (1.5, 0.7, Small, 1.85e-12, 35.472953280890195, 35.47295328110279),
        (1.5, 0.7, Large, 1.84999999815, 25.875629307433627, 25.87562930743977),
        (1.5, 0.7, Large, 1.84999999999815, 34.010988668418975, 34.01098866861329),
        (1.5, 0.5, Small, 1.85e-11, 31.989182153544366, 31.98918215360186),
        (0.05, 0.99, Small, 1.85e-9, 39.37519524097179, 39.375195242631875),
        (100.0, 0.99, Small, 0.0185, 12.836630416550326, 12.83663041658691),
        (100.0, 0.99, Small, 1.85e-3, 14.20702598313106, 14.207025983142383),
        (100.0, 0.99, Small, 1.85e-5, 19.570827185674847, 19.57082718578254),
        (100.0, 0.99, Small, 1.85e-7, 24.993571089858104, 24.99357109098862),
        (100.0, 0.99, Small, 1.85e-9, 30.417215089221106, 30.417215090240553),
    ]
};

/// How far `t` lies outside the interval between two ends of a reference: 0 between them.
pub fn off_between(t: f64, a: f64, b: f64) -> f64 {
    (a.min(b) - t).max(t - a.max(b)).max(0.0)
}

/// How many of [`MP_REFERENCES`] lie next to a fan centre (the first ones).
pub const MP_FAN_CENTRE_REFERENCES: usize = 6;
