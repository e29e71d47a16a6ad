//! The exact steady wave of §6.4 against properties that hold exactly: mass, jump conditions,
//! zero net flux, symmetry, limits and continuity.

mod common;
use common::{Rng, adaptive, breakpoints, gauss8};
use std::f64::consts::PI;
use stripes::wave::{Boundary, Region, Wave};

const W: f64 = 1.85;
const LAMBDAS: [f64; 5] = [0.5, 1.0, 1.5, 10.0, 100.0];
const FRACTIONS: [f64; 3] = [0.7, 0.5, 0.3];

fn s(y: f64) -> f64 {
    (PI * y / W).sin()
}

/// The paper's boundary formulas, written out again here rather than taken from the library.
fn paper_psi(w: &Wave, b: Boundary, xi: f64) -> f64 {
    let (l, pa, pc) = (w.lambda, w.psi_a, w.psi_c);
    let phi_eye = 0.5 * (1.0 + (pc - pa) / (l * (w.xi_c - w.xi_a))); // (6.32)
    match b {
        Boundary::LeadAb => pa + l * (xi - w.xi_a), // (6.22)
        Boundary::ShockBc => pa - l * (xi - w.xi_a) + 2.0 * (-pa * l * (xi - w.xi_a)).sqrt(), // (6.25)
        Boundary::EyeUpper => pa + (2.0 * phi_eye - 1.0) * l * (xi - w.xi_a), // (6.33)
        Boundary::EyeLower => pc - (2.0 * phi_eye - 1.0) * l * (w.xi_c - xi), // (6.34)
        Boundary::LeadCd => pc + l * (w.xi_c - xi),                           // (6.28)
        Boundary::ShockDa => pc - l * (w.xi_c - xi) + 2.0 * (-pc * l * (w.xi_c - xi)).sqrt(), // (6.31)
    }
}

/// Inverse map (6.6), written out again.
fn z_of(xi: f64, psi: f64, upper: bool) -> f64 {
    let r = (1.0 + 4.0 * psi.min(0.0) / s(xi)).max(0.0).sqrt();
    if upper {
        0.5 * (1.0 + r)
    } else {
        0.5 * (1.0 - r)
    }
}

/// `∫_0^1 φ dz` by Gauss-Legendre on the pieces between the paper's boundaries, sampling the
/// library's pointwise `φ` (quadratic in z on each piece, so 8 nodes are exact).
fn column_by_sampling(w: &Wave, xi: f64) -> f64 {
    if xi <= w.xi_a {
        return 1.0;
    }
    if xi >= w.xi_c {
        return 0.0;
    }
    let top = if xi < w.xi_b {
        Boundary::LeadAb
    } else {
        Boundary::ShockBc
    };
    let bot = if xi > w.xi_d {
        Boundary::LeadCd
    } else {
        Boundary::ShockDa
    };
    let mut z = [
        0.0,
        z_of(xi, paper_psi(w, bot, xi), false),
        z_of(xi, paper_psi(w, Boundary::EyeLower, xi), false),
        0.5,
        z_of(xi, paper_psi(w, Boundary::EyeUpper, xi), true),
        z_of(xi, paper_psi(w, top, xi), true),
        1.0,
    ];
    z.sort_by(f64::total_cmp);
    z.windows(2)
        .map(|p| gauss8(&|zz| w.phi(xi, zz), p[0], p[1]))
        .sum()
}

fn mass_by_sampling(w: &Wave) -> f64 {
    let f = |x: f64| column_by_sampling(w, x);
    let cuts = [w.xi_a, w.xi_b, w.xi_d, w.xi_c];
    let wave: f64 = cuts
        .windows(2)
        .map(|p| quadrature::double_exponential::integrate(f, p[0], p[1], 1e-15).integral)
        .sum();
    (w.xi_a + wave) / W
}

#[test]
fn mass_equals_the_small_fraction() {
    for &l in &LAMBDAS {
        for &f in &FRACTIONS {
            let w = Wave::solve(l, W, f).unwrap();
            let sampled = mass_by_sampling(&w);
            assert!(
                (sampled - f).abs() < 1e-12,
                "Λ={l} f={f}: sampled mass {sampled} (error {:e})",
                sampled - f
            );
            assert!(
                (w.mass() - f).abs() < 1e-12,
                "Λ={l} f={f}: exact mass {}",
                w.mass()
            );
        }
    }
}

#[test]
fn ordering_and_closed_forms_of_the_points() {
    for &l in &LAMBDAS {
        for &f in &FRACTIONS {
            let w = Wave::solve(l, W, f).unwrap();
            assert!(
                0.0 < w.xi_a && w.xi_a < w.xi_b && w.xi_b < w.xi_d && w.xi_d < w.xi_c && w.xi_c < W
            );
            let (a, c) = (-w.psi_a, -w.psi_c);
            assert!((w.psi_a + s(w.xi_a) / 4.0).abs() < 1e-15);
            assert!((w.psi_c + s(w.xi_c) / 4.0).abs() < 1e-15);
            assert!(((w.xi_b - w.xi_a) - a / l).abs() < 1e-13);
            assert!(((w.xi_d - w.xi_a) - (a + 2.0 * (a * c).sqrt()) / l).abs() < 1e-12);
            // (6.26) as √c = √(ΛΔ) - √a, and (A17).
            let d = w.xi_c - w.xi_a;
            assert!((c.sqrt() - ((l * d).sqrt() - a.sqrt())).abs() < 1e-12);
            assert!((w.phi_eye * w.phi_eye * l * d - a).abs() < 1e-12);
            // (6.31) evaluated at A closes on A.
            let closing = paper_psi(&w, Boundary::ShockDa, w.xi_a);
            assert!(
                (closing - w.psi_a).abs() < 1e-12,
                "Λ={l} f={f}: {closing} vs {}",
                w.psi_a
            );
        }
    }
}

/// Height of a shock and its slope `ds/dy`, by differentiating (6.25)/(6.31) through (6.6) by
/// hand: `z = (1 + r)/2`, `r² = 1 + 4ψ/S`, so `z' = (ψ'S - ψS')/(r S²)` on the upper sheet.
fn shock_height_and_slope(w: &Wave, b: Boundary, y: f64) -> (f64, f64) {
    let l = w.lambda;
    let (psi, dpsi) = match b {
        Boundary::ShockBc => {
            let d = y - w.xi_a;
            (paper_psi(w, b, y), -l + (-w.psi_a * l / d).sqrt())
        }
        Boundary::ShockDa => {
            let d = w.xi_c - y;
            (paper_psi(w, b, y), l - (-w.psi_c * l / d).sqrt())
        }
        _ => unreachable!(),
    };
    let (sv, ds) = (s(y), PI / W * (PI * y / W).cos());
    let r = (1.0 + 4.0 * psi / sv).sqrt();
    let upper = b == Boundary::ShockBc;
    let sign = if upper { 1.0 } else { -1.0 };
    (
        z_of(y, psi, upper),
        sign * (dpsi * sv - psi * ds) / (r * sv * sv),
    )
}

#[test]
fn jump_condition_holds_along_both_shocks() {
    for &(l, f) in &[(1.5, 0.7), (1.5, 0.5), (0.5, 0.7), (10.0, 0.3), (1.0, 0.3)] {
        let w = Wave::solve(l, W, f).unwrap();
        for b in [Boundary::ShockBc, Boundary::ShockDa] {
            let (x0, x1) = w.boundary_span(b);
            for k in 0..50 {
                let y = x0 + (x1 - x0) * (k as f64 + 0.5) / 50.0;
                let (z, dz) = shock_height_and_slope(&w, b, y);
                let v = s(y) * (2.0 * z - 1.0);
                let wv = PI / W * (PI * y / W).cos() * z * (1.0 - z);
                // Each side's limit: the formula of the region a probe just off the shock lies in,
                // evaluated on the shock itself.
                let eps = 1e-11;
                let (rl, rh) = (w.region(y, z - eps), w.region(y, z + eps));
                assert_ne!(rl, rh, "{b:?} at y={y}: both probes in {rl:?}");
                let psi = paper_psi(&w, b, y);
                let (lo, hi) = (w.phi_in(rl, y, psi), w.phi_in(rh, y, psi));
                // (6.16): -v ds/dy + w = Λ(1 - φ+ - φ-).
                let lhs = -v * dz + wv;
                let rhs = l * (1.0 - lo - hi);
                assert!(
                    (lhs - rhs).abs() < 1e-10,
                    "Λ={l} f={f} {b:?} at y={y}: {lhs} vs {rhs} ({:e})",
                    lhs - rhs
                );
            }
        }
    }
}

/// Net outward flux of `F = (φv, φw - Λφ(1-φ))` through the rectangle `[y0,y1]×[z0,z1]`, each
/// edge split where the region changes and integrated adaptively. Also says whether the
/// rectangle cuts a shock and a fan.
fn net_flux(w: &Wave, y0: f64, y1: f64, z0: f64, z1: f64) -> (f64, bool, bool) {
    let l = w.lambda;
    let fy = |y: f64, z: f64| w.phi(y, z) * s(y) * (2.0 * z - 1.0);
    let fz = |y: f64, z: f64| {
        let p = w.phi(y, z);
        p * PI / W * (PI * y / W).cos() * z * (1.0 - z) - l * p * (1.0 - p)
    };
    let mut cuts_shock = false;
    let mut cuts_fan = false;
    let mut edge = |g: &dyn Fn(f64) -> f64, label: &dyn Fn(f64) -> Region, a: f64, b: f64| {
        let cuts = breakpoints(label, a, b, 4000);
        // Regions pinch to points at A and C: sample a horizontal edge densely around them.
        let mut cuts = cuts;
        for centre in [w.xi_a, w.xi_c] {
            let (ca, cb) = ((centre - 0.02).max(a), (centre + 0.02).min(b));
            if cb > ca {
                cuts.extend(breakpoints(label, ca, cb, 20000));
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|x, y| (*x - *y).abs() < 1e-15);
        let mut total = 0.0;
        for p in cuts.windows(2) {
            if p[1] > p[0] {
                total += adaptive(&g, p[0], p[1], 1e-13);
            }
            let r = label(0.5 * (p[0] + p[1]));
            cuts_fan |= matches!(r, Region::UpperFan | Region::LowerFan);
        }
        // A shock separates a fan from the pure phase of the other species.
        for p in cuts.windows(3) {
            let (ra, rb) = (label(0.5 * (p[0] + p[1])), label(0.5 * (p[1] + p[2])));
            let shock = |x: Region, y: Region| {
                matches!(
                    (x, y),
                    (Region::UpperFan, Region::PureLarge) | (Region::LowerFan, Region::PureSmall)
                )
            };
            cuts_shock |= shock(ra, rb) || shock(rb, ra);
        }
        total
    };
    let bottom = edge(&|y| fz(y, z0), &|y| w.region(y, z0), y0, y1);
    let top = edge(&|y| fz(y, z1), &|y| w.region(y, z1), y0, y1);
    let left = edge(&|z| fy(y0, z), &|z| w.region(y0, z), z0, z1);
    let right = edge(&|z| fy(y1, z), &|z| w.region(y1, z), z0, z1);
    (top - bottom + right - left, cuts_shock, cuts_fan)
}

#[test]
fn zero_net_flux_through_random_rectangles() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut shocks = 0;
    let mut fans = 0;
    let mut n = 0;
    for &(l, f) in &[(1.5, 0.7), (1.5, 0.5), (0.5, 0.7), (1.0, 0.3)] {
        let w = Wave::solve(l, W, f).unwrap();
        for _ in 0..60 {
            let (lo, hi) = ((w.xi_a - 0.3).max(0.0), (w.xi_c + 0.3).min(W));
            let (mut y0, mut y1) = (rng.range(lo, hi), rng.range(lo, hi));
            let (mut z0, mut z1) = (rng.uniform(), rng.uniform());
            if y0 > y1 {
                std::mem::swap(&mut y0, &mut y1);
            }
            if z0 > z1 {
                std::mem::swap(&mut z0, &mut z1);
            }
            if y1 - y0 < 1e-3 || z1 - z0 < 1e-3 {
                continue;
            }
            let (flux, shock, fan) = net_flux(&w, y0, y1, z0, z1);
            assert!(
                flux.abs() < 1e-8,
                "Λ={l} f={f} rectangle [{y0},{y1}]x[{z0},{z1}]: net flux {flux:e}"
            );
            shocks += shock as usize;
            fans += fan as usize;
            n += 1;
        }
    }
    assert!(n >= 200, "only {n} rectangles");
    assert!(
        shocks >= 80 && fans >= 80,
        "{n} rectangles: {shocks} cut a shock, {fans} a fan"
    );
}

#[test]
fn fifty_fifty_is_symmetric_with_the_closed_form() {
    for &l in &LAMBDAS {
        let w = Wave::solve(l, W, 0.5).unwrap();
        assert!((w.xi_c - (W - w.xi_a)).abs() < 1e-12, "Λ={l}");
        assert!((w.psi_c - w.psi_a).abs() < 1e-12);
        assert!((w.phi_eye - 0.5).abs() < 1e-12);
        assert!((s(w.xi_a) - l * (W - 2.0 * w.xi_a)).abs() < 1e-12);
        let mut rng = Rng(42);
        for _ in 0..2000 {
            let (y, z) = (rng.range(0.0, W), rng.uniform());
            let d = w.phi(W - y, 1.0 - z) - (1.0 - w.phi(y, z));
            assert!(d.abs() < 1e-9, "Λ={l} at ({y},{z}): {d:e}");
        }
    }
}

#[test]
fn infinite_lambda_limit_is_a_vertical_shock_at_the_fraction() {
    for &f in &FRACTIONS {
        let mut last = f64::INFINITY;
        for &l in &[1e2, 1e3, 1e4] {
            let w = Wave::solve(l, W, f).unwrap();
            let gap = (w.xi_a - f * W).abs().max((w.xi_c - f * W).abs());
            assert!(gap * l < 1.0, "f={f} Λ={l}: gap {gap}");
            assert!(gap < last / 5.0, "f={f} Λ={l}: gap {gap} after {last}");
            last = gap;
        }
    }
}

#[test]
fn phi_is_continuous_across_characteristics_and_eye_boundaries() {
    for &(l, f) in &[(1.5, 0.7), (1.5, 0.5), (0.5, 0.3)] {
        let w = Wave::solve(l, W, f).unwrap();
        for b in [
            Boundary::LeadAb,
            Boundary::LeadCd,
            Boundary::EyeUpper,
            Boundary::EyeLower,
        ] {
            for (y, z) in w.boundary_curve(b, 60).into_iter().skip(3).take(55) {
                let eps = 1e-10;
                let d = w.phi(y, z + eps) - w.phi(y, z - eps);
                assert!(d.abs() < 1e-6, "{b:?} at ({y},{z}): jump {d:e}");
                assert_ne!(
                    w.region(y, z + eps),
                    w.region(y, z - eps),
                    "{b:?} at ({y},{z})"
                );
            }
        }
    }
}

#[test]
fn phi_stays_in_the_unit_interval_and_fans_span_their_ranges() {
    for &l in &LAMBDAS {
        for &f in &FRACTIONS {
            let w = Wave::solve(l, W, f).unwrap();
            let (mut up_lo, mut up_hi, mut lo_lo, mut lo_hi) = (1.0f64, 0.0f64, 1.0f64, 0.0f64);
            for i in 0..=400 {
                for j in 0..=200 {
                    let (y, z) = (W * i as f64 / 400.0, j as f64 / 200.0);
                    let p = w.phi(y, z);
                    assert!((0.0..=1.0).contains(&p), "Λ={l} f={f} φ({y},{z}) = {p}");
                    match w.region(y, z) {
                        Region::UpperFan => (up_lo, up_hi) = (up_lo.min(p), up_hi.max(p)),
                        Region::LowerFan => (lo_lo, lo_hi) = (lo_lo.min(p), lo_hi.max(p)),
                        _ => {}
                    }
                }
            }
            assert!(up_lo >= w.phi_eye - 1e-12 && up_hi <= 1.0);
            assert!(lo_lo >= 0.0 && lo_hi <= w.phi_eye + 1e-12);
            // ... and the fans span their ranges (6.21), (6.27): just inside a fan next to its
            // lead characteristic φ is 1 (upper) or 0 (lower), next to the eye it is φ_eye.
            for (b, fan, end) in [
                (Boundary::LeadAb, Region::UpperFan, 1.0),
                (Boundary::EyeUpper, Region::UpperFan, w.phi_eye),
                (Boundary::LeadCd, Region::LowerFan, 0.0),
                (Boundary::EyeLower, Region::LowerFan, w.phi_eye),
            ] {
                let mut seen = 0;
                for (y, z) in w.boundary_curve(b, 40).into_iter().skip(2).take(36) {
                    for dz in [1e-9, -1e-9] {
                        if w.region(y, z + dz) == fan {
                            let p = w.phi(y, z + dz);
                            assert!((p - end).abs() < 1e-6, "Λ={l} f={f} {b:?}: φ = {p}");
                            seen += 1;
                        }
                    }
                }
                assert!(
                    seen >= 30,
                    "Λ={l} f={f} {b:?}: {seen} points inside the fan"
                );
            }
        }
    }
}

#[test]
fn inputs_without_a_wave_are_refused_with_the_reason() {
    for (l, wd, f, field) in [
        (-1.0, W, 0.7, "lambda"),
        (f64::NAN, W, 0.7, "lambda"),
        (1.5, 0.0, 0.7, "width"),
        (1.5, f64::INFINITY, 0.7, "width"),
        (1.5, W, 0.0, "small fraction"),
        (1.5, W, 1.0, "small fraction"),
        (1.5, W, f64::NAN, "small fraction"),
    ] {
        let e = Wave::solve(l, wd, f).unwrap_err().to_string();
        assert!(e.starts_with(field), "{e}");
    }
    // In a narrow cell with weak segregation, B passes the side wall for every start A.
    let e = Wave::solve(0.01, 0.1, 0.9).unwrap_err().to_string();
    assert!(e.contains("no steady wave") && e.contains("point B"), "{e}");
    // Where the family from A stops short of a fraction (here 0.890), the half turn of the wave
    // for 1 - f holds it: mass f, and the turn of the 1 - f wave.
    let w = Wave::solve(0.05, 0.1, 0.9).unwrap();
    assert!((w.mass() - 0.9).abs() < 1e-12, "{}", w.mass());
    let t = Wave::solve(0.05, 0.1, 0.1).unwrap().half_turned();
    assert!((w.xi_a - t.xi_a).abs() < 1e-14 && (w.xi_c - t.xi_c).abs() < 1e-14);
    // A fraction below the family's smallest is refused with that smallest in significant
    // digits, not rounded to 0 (`--mix 1e14:1` was told "(0.000000, 0.998661)"), and the fraction
    // asked for as a number a reader can compare.
    let e = Wave::solve(1.5, W, 1e-14).unwrap_err().to_string();
    let range = e.split("small fractions in (").nth(1).unwrap_or_default();
    let lo: f64 = range
        .split(',')
        .next()
        .unwrap_or_default()
        .parse()
        .unwrap_or(0.0);
    assert!(lo > 1e-14 && lo < 1e-3, "{e}");
    assert!(e.contains("small fraction = 1e-14:"), "{e}");
}

/// Every mix 1:999 ... 999:1 has a wave for several Λ and widths, and `f ↔ 1 - f` is the half
/// turn: `ξ_A(f) = W - ξ_C(1 - f)`, `φ_eye(f) = 1 - φ_eye(1 - f)`.
#[test]
fn the_whole_mix_range_is_reached_by_symmetry() {
    for (l, wd) in [(1.5, W), (0.05, 0.1), (10.0, 0.5), (0.5, 10.0)] {
        for k in [1.0, 10.0, 100.0, 300.0, 500.0, 700.0, 900.0, 990.0, 999.0] {
            let f = k / 1000.0;
            let a = Wave::solve(l, wd, f).unwrap_or_else(|e| panic!("Λ={l} W={wd} f={f}: {e}"));
            let b = Wave::solve(l, wd, 1.0 - f).unwrap();
            assert!(
                (a.mass() - f).abs() < 1e-11,
                "Λ={l} W={wd} f={f}: mass {}",
                a.mass()
            );
            let tol = 1e-10 * wd;
            assert!((a.xi_a - (wd - b.xi_c)).abs() < tol, "Λ={l} W={wd} f={f}");
            assert!(
                (a.phi_eye - (1.0 - b.phi_eye)).abs() < 1e-10,
                "Λ={l} W={wd} f={f}"
            );
        }
    }
}

#[test]
fn region_names_are_the_files_names() {
    for r in stripes::wave::Region::ALL {
        assert_eq!(serde_json::to_value(r).unwrap(), r.name());
    }
}
