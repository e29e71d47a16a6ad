//! The exact reference periods of appendices A and B.

mod common;
use stripes::integrate::{Settings, Status};
use stripes::loops::{Measure, exact, measure};
use stripes::reference::exact_loop;
use stripes::tracer::{Species, Tracer};
use stripes::wave::{Boundary, Wave};

const W: f64 = 1.85;

#[test]
fn reference_agrees_with_dop853_regions_at_rtol_1e_12() {
    let tight = Settings {
        rtol: 1e-12,
        atol: 1e-14,
        ..Settings::default()
    };
    for frac in [0.7, 0.5] {
        let w = Wave::solve(1.5, W, frac).unwrap();
        for sp in Species::ALL {
            let field = Tracer::new(sp, Some(w), w.cell);
            for y0 in field.even_starts(30) {
                let exact = exact_loop(&field, y0).unwrap().period;
                let r = measure(&field, y0, &tight);
                assert_eq!(r.status, Status::Ok);
                let rel = (r.period.unwrap() - exact).abs() / exact;
                assert!(
                    rel < 1e-10,
                    "{frac} {sp:?} y0={y0}: {exact} vs {:?} ({rel:e})",
                    r.period
                );
            }
        }
    }
}

#[test]
fn pieces_join_end_to_end_and_close_the_loop() {
    for frac in [0.7, 0.5] {
        let w = Wave::solve(1.5, W, frac).unwrap();
        for sp in [Species::Small, Species::Large] {
            let field = Tracer::new(sp, Some(w), w.cell);
            for y0 in field.even_starts(40) {
                let e = exact_loop(&field, y0).unwrap();
                if e.crossings.is_none() {
                    continue; // a core loop: one streamline
                }
                assert_eq!(e.pieces.len(), 6);
                for k in 0..6 {
                    let (a, b) = (&e.pieces[k], &e.pieces[(k + 1) % 6]);
                    assert!(
                        (a.xi_end - b.xi_start).abs() < 1e-13,
                        "{sp:?} y0={y0}: {} -> {} in ξ",
                        a.name,
                        b.name
                    );
                    assert!(
                        (a.psi_end - b.psi_start).abs() < 1e-12,
                        "{sp:?} y0={y0}: {} -> {} in ψ ({:e})",
                        a.name,
                        b.name,
                        a.psi_end - b.psi_start
                    );
                    assert!(a.time > 0.0 && a.time.is_finite());
                }
                // The eye path (A9) turns on the midline (6.7) at ξ_3 (A10).
                let m = |x: f64| w.cell.psi_mid(x);
                assert!((e.pieces[2].psi_end - m(e.pieces[2].xi_end)).abs() < 1e-12);
                // The time along the upper eye piece against an independent quadrature of
                // ∫ dξ/|v| on its straight line ψ(ξ), |v| = √(s² + 4ψs), with ξ = ξ_3 ∓ D u²
                // taking away the inverse-square-root end at the turning point.
                let p = &e.pieces[2];
                let slope = (p.psi_end - p.psi_start) / (p.xi_end - p.xi_start);
                let d = p.xi_end - p.xi_start;
                let f = |u: f64| {
                    let x = p.xi_end - d * u * u;
                    let s = w.cell.s(x);
                    let psi = p.psi_end + slope * (x - p.xi_end);
                    2.0 * d.abs() * u / (s * (s + 4.0 * psi)).sqrt()
                };
                // Composite 8-point Gauss-Legendre on 400 panels: the integrand is smooth in u.
                let t: f64 = (0..400)
                    .map(|k| common::gauss8(&f, k as f64 / 400.0, (k + 1) as f64 / 400.0))
                    .sum();
                assert!(
                    (t - p.time).abs() < 1e-8 * p.time,
                    "{sp:?} y0={y0}: eye time {} against quadrature {t}",
                    p.time
                );
            }
        }
    }
}

#[test]
fn crossing_points_satisfy_their_defining_equations() {
    for frac in [0.7, 0.5, 0.3] {
        for lambda in [0.5, 1.5, 10.0] {
            let w = Wave::solve(lambda, W, frac).unwrap();
            let (l, e) = (w.lambda, w.phi_eye);
            for sp in [Species::Small, Species::Large] {
                let field = Tracer::new(sp, Some(w), w.cell);
                for y0 in field.even_starts(25) {
                    let loop_ = exact_loop(&field, y0).unwrap();
                    let Some(c) = loop_.crossings else { continue };
                    let p = |b: Boundary, x: f64| w.boundary_psi(b, x);
                    let near = |a: f64, b: f64, what: &str| {
                        assert!(
                            (a - b).abs() < 1e-12,
                            "{sp:?} Λ={l} f={frac} y0={y0} {what}: {a} vs {b}"
                        );
                    };
                    near(c.psi0, w.cell.psi_mid(loop_.pure_start), "(A4)");
                    match sp {
                        Species::Small => {
                            near(p(Boundary::LeadAb, c.xi1), c.psi0, "ξ1 on AB (6.22)");
                            near(
                                p(Boundary::EyeUpper, c.xi2),
                                c.psi2,
                                "ξ2 on the eye boundary (6.33)",
                            );
                            let a7 = |x: f64| {
                                w.psi_a - l * (x - w.xi_a)
                                    + 2.0 * ((c.psi0 - w.psi_a) * l * (x - w.xi_a)).sqrt()
                            };
                            near(a7(c.xi1), c.psi0, "(A7) at ξ1");
                            near(a7(c.xi2), c.psi2, "(A7) at ξ2");
                            near(
                                w.cell.psi_mid(c.xi3),
                                c.psi2 - l * (1.0 - e) * (c.xi3 - c.xi2),
                                "ξ3 (A10)",
                            );
                            near(p(Boundary::ShockDa, c.xi5), c.psi0, "ξ5 on DA (6.31)");
                            let a19 = |x: f64| {
                                w.psi_c + l * (w.xi_c - x)
                                    - 2.0 * (-c.psi0 * l * (w.xi_c - x)).sqrt()
                            };
                            near(a19(c.xi2), c.psi2, "(A19) through ξ2");
                            // The lower fan leaves the eye where its path meets the chord
                            // (6.33), within rounding of ξ2 on the wave's doubles.
                            let chord = p(Boundary::EyeLower, c.xi2_lower);
                            assert!(
                                (a19(c.xi2_lower) - chord).abs() <= 1e-15 * l.max(1.0),
                                "{sp:?} Λ={l} f={frac} y0={y0}: (A19) at ξ2_lower {:e} off the chord",
                                a19(c.xi2_lower) - chord
                            );
                            assert!((c.xi2_lower - c.xi2).abs() <= 1e-14, "ξ2_lower {c:?}");
                            near(a19(c.xi5), c.psi0, "(A19) at ξ5");
                            assert!(
                                w.xi_a < c.xi1 && c.xi1 < c.xi2 && c.xi2 < c.xi3 && c.xi5 < c.xi2
                            );
                        }
                        _ => {
                            near(p(Boundary::LeadCd, c.xi1), c.psi0, "ξ1 on CD (6.28)");
                            near(
                                p(Boundary::EyeLower, c.xi2),
                                c.psi2,
                                "ξ2 on the eye boundary (6.34)",
                            );
                            let b2 = |x: f64| {
                                w.psi_c - l * (w.xi_c - x)
                                    + 2.0 * ((c.psi0 - w.psi_c) * l * (w.xi_c - x)).sqrt()
                            };
                            near(b2(c.xi1), c.psi0, "(B2) at ξ1");
                            near(b2(c.xi2), c.psi2, "(B2) at ξ2");
                            near(
                                w.cell.psi_mid(c.xi3),
                                c.psi2 + l * e * (c.xi3 - c.xi2),
                                "ξ3 from (B4)",
                            );
                            near(p(Boundary::ShockBc, c.xi5), c.psi0, "ξ5 on BC (6.25)");
                            let b6 = |x: f64| {
                                w.psi_a + l * (x - w.xi_a)
                                    - 2.0 * (-c.psi0 * l * (x - w.xi_a)).sqrt()
                            };
                            near(b6(c.xi2), c.psi2, "(B6) through ξ2");
                            // The chord of the half-turned wave the large loop is traced in,
                            // drawn from its A, which is C here.
                            let chord = w
                                .half_turned()
                                .boundary_psi(Boundary::EyeLower, w.width - c.xi2_lower);
                            assert!(
                                (b6(c.xi2_lower) - chord).abs() <= 1e-15 * l.max(1.0),
                                "{sp:?} Λ={l} f={frac} y0={y0}: (B6) at ξ2_lower {:e} off the chord",
                                b6(c.xi2_lower) - chord
                            );
                            assert!((c.xi2_lower - c.xi2).abs() <= 1e-14, "ξ2_lower {c:?}");
                            near(b6(c.xi5), c.psi0, "(B6) at ξ5");
                            assert!(
                                c.xi1 < w.xi_c && c.xi2 < c.xi1 && c.xi3 < c.xi2 && c.xi5 > c.xi2
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn eye_starts_map_to_their_pure_partners_and_core_loops_are_bulk() {
    let w = Wave::solve(1.5, W, 0.7).unwrap();
    for sp in [Species::Small, Species::Large] {
        let field = Tracer::new(sp, Some(w), w.cell);
        for y0 in field.even_starts(30) {
            let e = exact_loop(&field, y0).unwrap();
            if let Some(c) = e.crossings {
                let in_eye = y0 > w.xi_a && y0 < w.xi_c;
                if in_eye {
                    // The eye start is the loop's own midline crossing ξ3.
                    assert!((c.xi3 - y0).abs() < 1e-12, "{sp:?} y0={y0}: ξ3 = {}", c.xi3);
                    let partner = exact_loop(&field, e.pure_start).unwrap();
                    assert!((partner.period - e.period).abs() < 1e-13 * e.period);
                }
            }
        }
    }
    let small = Tracer::new(Species::Small, Some(w), w.cell);
    let bulk = Tracer::Bulk(w.cell);
    for y0 in [0.87, 0.9, 0.95, 0.99] {
        let a = exact_loop(&small, y0).unwrap();
        assert!(a.crossings.is_none());
        let q = common::bulk_period(W, y0);
        let b = exact_loop(&bulk, y0).unwrap().period;
        assert!(
            (a.period - q).abs() < 1e-12 * q,
            "{y0}: {} vs {q}",
            a.period
        );
        assert!((b - q).abs() < 1e-12 * q, "{y0}: bulk {b} vs {q}");
    }
}

#[test]
fn exact_loops_report_no_work_and_mirror_for_50_50() {
    let w = Wave::solve(1.5, W, 0.5).unwrap();
    let large = Tracer::new(Species::Large, Some(w), w.cell);
    let small = Tracer::new(Species::Small, Some(w), w.cell);
    for y0 in [1.0, 1.3, 1.7] {
        let r = exact(&large, y0, Measure::Period);
        assert_eq!((r.status, r.rhs_evals, r.steps), (Status::Ok, 0, 0));
        // 50:50 symmetry φ(W-y, 1-z) = 1 - φ(y, z): a large loop from y0 is the half-turned
        // small loop from W - y0; the small one is traced in the cell itself, the large one
        // through the turned wave, so the two agree only if both are right.
        let m = exact(&small, W - y0, Measure::Period);
        let rel = (m.period.unwrap() - r.period.unwrap()).abs() / m.period.unwrap();
        assert!(rel < 1e-12, "y0={y0}: {rel:e}");
    }
}

/// Next to a fan centre the closed form reaches loops down to 1e-11 of the cell from A or C,
/// within its bar of an independent reference: appendix A's path integrated by mpmath at 40
/// digits on the same double-precision wave (`tests/tools/mp_small_loop.py`, `--large` for
/// large grains through the half-turned cell; converged to 1e-20). Issue 18 item 5's case, large
/// grains 6.3e-8 beyond `ỹ_C` at 50:50 (a loop 1.3e-7 across), was refused: the quadrature's
/// estimate, the square of its last change, was taken as if the integrand were of order 1,
/// where `1/|v|` is 1e4, and came to 2.4e-14 against the 1.8e-15 allowed; scaled, and allowed a
/// tenth of what rounding of the crossings puts on the bar, it is now 1.5e-13 from the
/// reference, inside a bar of 3.4e-11.
#[test]
fn next_to_a_fan_centre_the_closed_form_is_within_its_bar_of_a_40_digit_reference() {
    let mut ratios = Vec::new();
    for &(lambda, small_fraction, species, y0, reference) in
        &common::MP_REFERENCES[..common::MP_FAN_CENTRE_REFERENCES]
    {
        let wave = Wave::solve(lambda, 1.85, small_fraction).unwrap();
        let tracer = Tracer::new(species, Some(wave), wave.cell);
        let r = exact(&tracer, y0, Measure::Period);
        assert_eq!(r.status, Status::Ok, "{species:?} {y0}: {:?}", r.reason);
        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
        let off = (t - reference).abs();
        assert!(off <= bar, "{species:?} {y0}: off by {off:e}, bar {bar:e}");
        // Not a useless bar: rounding of the start and the crossings next to the centre
        // dominates it (6e-5 of the period is what a double start leaves at 1e-11 from A).
        assert!(bar <= 1e-2 * t, "{species:?} {y0}: bar {bar:e} of {t:e}");
        ratios.push(bar / off.max(100.0 * f64::EPSILON * t));
    }
    ratios.sort_by(f64::total_cmp);
    assert!(ratios[ratios.len() / 2] <= 100.0, "bar / error {ratios:?}");
}

/// (A13) glues the lower fan to the eye at ξ_2, where the upper fan meets the chord (6.33). On
/// the wave's doubles the chord, drawn from A, misses C by about 1e-16, and a loop that passes
/// C within `~d` of the midline (from `d` off a wall) leaves the eye there with its path nearly
/// vertical: glued at ξ_2, 4e-16 from where (A19) meets the chord, the lower fan climbed back
/// through the eye's tip, and the closed form and the 40-digit tool alike came out 1.1e-8 long
/// (3.9e-10 of the period) at `1e-8 W`, `W = 3`, Λ = 20, 1:99, against every integrator, which
/// sat 1.2-1.6 times outside their bars. References from `tests/tools/mp_small_loop.py` (the
/// lower fan from where its path meets the chord) with `--width 3`. `exact`'s bar now carries
/// the lower fan's time between the two ends (1.1e-8 here), so its half of the test cannot tell
/// the two glues apart; the integrators' half (within a tenth of their bars) does.
#[test]
fn the_lower_fan_leaves_the_eye_where_its_path_meets_the_chord() {
    use stripes::integrate::Method;
    use stripes::loops::{Solver, measure_checked};
    let wave = Wave::solve(20.0, 3.0, 0.99).unwrap();
    for (species, y0, reference) in [
        (Species::Large, 2.99999997, 29.123476117543988),
        (Species::Small, 3e-8, 44.98756186221918),
    ] {
        let tracer = Tracer::new(species, Some(wave), wave.cell);
        let r = exact(&tracer, y0, Measure::Period);
        assert_eq!(r.status, Status::Ok, "{species:?}: {:?}", r.reason);
        let off = (r.period.unwrap() - reference).abs();
        assert!(
            off <= r.period_error.unwrap(),
            "{species:?}: exact off by {off:e}, bar {:e}",
            r.period_error.unwrap()
        );
        for method in [Method::Dop853Regions, Method::Dopri5Regions] {
            let settings = Settings {
                method,
                rtol: 1e-12,
                ..Settings::default()
            };
            let r = measure_checked(&tracer, y0, &Solver::Integrate(settings), Measure::Period);
            assert_eq!(
                r.status,
                Status::Ok,
                "{species:?} {method:?}: {:?}",
                r.reason
            );
            let off = (r.period.unwrap() - reference).abs();
            // Within the bar, and well within: 1.1e-8 had been 1.2-1.6 bars.
            assert!(
                off <= 0.1 * r.period_error.unwrap(),
                "{species:?} {method:?}: off by {off:e}, bar {:e}",
                r.period_error.unwrap()
            );
        }
    }
}

/// A loop out of the quadrature's reach says how far: the summed estimate against the share
/// allowed and against a tenth of the crossings' rounding, and the piece that carries the most
/// (small grains 1e-15 from the left wall, 30:70, whose upper fan ends about that close to C,
/// where `1/|v|` grows like the inverse square root of the distance). The numbers are those of
/// the same loop with any estimate accepted.
#[test]
fn a_loop_out_of_the_quadratures_reach_names_its_estimate_and_piece() {
    use stripes::reference::{ReferenceError, exact_loop_within};
    let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let small = Tracer::new(Species::Small, Some(wave), wave.cell);
    let y0 = 1e-15;
    let Err(ReferenceError::Unconverged {
        estimate,
        share,
        period,
        rounding,
        largest,
        piece,
        ..
    }) = exact_loop(&small, y0)
    else {
        panic!("the closed form now reaches 1e-15 from the wall: pick another case");
    };
    let all = exact_loop_within(&small, y0, 1.0).unwrap();
    let sum: f64 = all.pieces.iter().map(|p| p.time_error).sum();
    let rounded: f64 = all.pieces.iter().map(|p| p.rounding).sum();
    let worst = all
        .pieces
        .iter()
        .max_by(|a, b| a.time_error.total_cmp(&b.time_error))
        .unwrap();
    assert_eq!((estimate, period, rounding), (sum, all.period, rounded));
    assert_eq!((largest, piece), (worst.time_error, worst.name));
    assert!(estimate > share * period && estimate > 0.1 * rounding);
    let r = exact(&small, y0, Measure::Period);
    assert_eq!(r.status, Status::OutOfReach);
    let why = r.reason.unwrap();
    assert!(
        why.contains(piece)
            && why.contains("1e-12")
            && why.contains(&format!("a tenth of the {rounding:e} that rounding")),
        "{why}"
    );
}

/// Next to a wall the closed form's bar covers its error against an independent reference:
/// appendix A's path integrated by mpmath at 40 digits on the same double-precision wave
/// (`tests/tools/mp_small_loop.py`, converged to 1e-20). One tanh-sinh rule over a pure piece
/// that runs from the start's own distance from the wall to order 1 left it 3e-12 of itself
/// low, and the rounding of the crossings next to the wall, where `1/|v|` reaches `1e4`, put
/// 2-4e-12 on the eye and the fans: at 1e-6 W, 8.8e-11 off with a bar of 2.3e-11. Away from
/// the walls the turning-point pieces came out 3-7e-14 of themselves low (the rule's own bias):
/// 1.1-1.3 times outside the bar at 0.01 W, Λ 0.05 (an adversarial round's cases).
#[test]
fn next_to_a_wall_the_closed_form_is_within_its_bar_of_a_40_digit_reference() {
    for (lambda, small_fraction, y0, reference) in [
        (0.05, 0.99, 1.85e-6, 31.25502145943552),
        (1.5, 0.7, 1e-4, 14.518836932785266),
        (1.5, 0.7, 1e-2, 9.133872624866619),
        (0.05, 0.99, 0.0185, 13.031698846015888),
        (0.05, 0.7, 0.0185, 11.86058822020794),
        (1.5, 0.7, 0.3, 4.841366072994464),
    ] {
        let wave = Wave::solve(lambda, 1.85, small_fraction).unwrap();
        let tracer = Tracer::new(Species::Small, Some(wave), wave.cell);
        let r = exact(&tracer, y0, Measure::Period);
        assert_eq!(r.status, Status::Ok, "y0 = {y0}: {:?}", r.reason);
        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
        let what = format!("Λ = {lambda}, y0 = {y0}: {t} ± {bar:e}, reference {reference}");
        assert!((t - reference).abs() <= bar, "{what}");
        // Honest but not useless: within 100 times the error, or 100 ulp of the period.
        assert!(
            bar <= 100.0 * (t - reference).abs().max(100.0 * f64::EPSILON * t),
            "{what}"
        );
    }
}

/// The closed form reaches loops through the wave from `1e-3` to `1e-12 W` off a wall, within
/// its bar of 40-digit references (`common::MP_WALL_REFERENCES`). A pure piece from a turning
/// point `δ` off the left wall to its far end was taken from the streamline's right turning
/// point `W - δ`, formed and so rounded to `ulp(W)`: that held the loop's distance from the
/// right wall, and with it `ψ` and `s` in the integrand, to `ulp(W)/δ` of itself (noise of
/// 1e-7 in the integrand at 1e-10 W), and refused every such start closer than `1e-6 W`. The
/// stretch past the middle is now the mirror image of one from the left turning point, and the
/// integrand there is taken in `τ` of `ξ - δ = δ sinh²τ`, smooth from the turning point out.
/// At Λ = 100 the lower fan's piece used to end inside the eye's tip, about `1e-9 W` from C,
/// whose quadrature did not converge below `1e-7 W` (out of reach); it now ends where its path
/// meets the chord (`Crossings::xi2_lower`), and `1.85e-9 W` is reached (`1.85e-10 W` is not:
/// the eye path does not meet the midline before C on the doubles).
#[test]
fn next_to_a_wall_the_closed_form_reaches_1e_12_of_the_cell_within_its_bar() {
    let mut ratios = Vec::new();
    for &(lambda, small_fraction, species, y0, reference, _) in &common::MP_WALL_REFERENCES {
        let wave = Wave::solve(lambda, 1.85, small_fraction).unwrap();
        let tracer = Tracer::new(species, Some(wave), wave.cell);
        let r = exact(&tracer, y0, Measure::Period);
        let what = format!("Λ = {lambda}, {species:?} from {y0}");
        assert_eq!(r.status, Status::Ok, "{what}: {:?}", r.reason);
        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
        let off = (t - reference).abs();
        assert!(off <= bar, "{what}: {t} ± {bar:e}, reference {reference}");
        ratios.push(bar / off.max(100.0 * f64::EPSILON * t));
    }
    // Honest but not useless: the median bar within 100 times the error (or 100 ulp).
    ratios.sort_by(f64::total_cmp);
    assert!(ratios[ratios.len() / 2] <= 100.0, "bar / error {ratios:?}");
}

/// Cases an adversarial round found outside the closed form's bar against the 40-digit tool
/// (`tests/tools/mp_small_loop.py`, `--large` for large grains; converged to 1e-20): the eye's
/// far end next to the midline at Λ = 0.3 (2.4 times outside), a loop from `1e-7 W` passing C
/// at about that distance (1.2), large grains `1e-10` from C at Λ = 0.05 (2.1: the start's
/// rounding) and small grains `1e-10` from A at Λ = 0.05, 90:10 (1.8: the crossings' rounding
/// at small Λ). Each is now `ok` and inside its bar.
#[test]
fn the_closed_form_s_bar_covers_ends_by_the_midline_the_start_s_rounding_and_small_lambda() {
    for &(lambda, small_fraction, species, y0, reference) in
        &common::MP_REFERENCES[common::MP_FAN_CENTRE_REFERENCES..]
    {
        let wave = Wave::solve(lambda, 1.85, small_fraction).unwrap();
        let tracer = Tracer::new(species, Some(wave), wave.cell);
        let r = exact(&tracer, y0, Measure::Period);
        assert_eq!(
            r.status,
            Status::Ok,
            "{lambda} {species:?} {y0}: {:?}",
            r.reason
        );
        let (t, bar) = (r.period.unwrap(), r.period_error.unwrap());
        let off = (t - reference).abs();
        assert!(
            off <= bar,
            "{lambda} {species:?} {y0}: off by {off:e}, bar {bar:e}"
        );
    }
}
