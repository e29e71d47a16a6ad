//! Mixing measures against exact properties: Kac's lemma per species and per region (the
//! field against the loops), `τ_b = 4W`, bulk `ū = 3/5`, the tiling of the cell by its regions,
//! the half-turn symmetry between the mixes `f` and `1 - f`, the sign change of the downslope
//! segregation rate, the large-Λ limit, and the field integrals against an independent
//! quadrature written here.

mod common;
use common::{adaptive, breakpoints, bulk_period, stripes, text};
use stripes::flow::{Flow, bagnold};
use stripes::loops::Solver;
use stripes::mixing::residence::{StartBar, loop_residence};
use stripes::mixing::{FlowMixing, Params, RegionKey, analyse};
use stripes::tracer::{Species, Tracer};
use stripes::wave::{Region, Wave};

fn flow(lambda: f64, width: f64, f: f64) -> Flow {
    Flow {
        lambda,
        width,
        small_fraction: f,
    }
}

fn mixing(lambda: f64, width: f64, f: f64) -> FlowMixing {
    analyse(
        &flow(lambda, width, f),
        Some(lambda),
        &Params::default(),
        true,
    )
    .unwrap()
}

/// The paper's two mixes and other flows whose waves exist.
const FLOWS: [(f64, f64, f64); 6] = [
    (1.5, 1.85, 0.7),
    (1.5, 1.85, 0.5),
    (1.0, 1.85, 0.3),
    (3.0, 1.85, 0.6),
    (1.5, 1.0, 0.8),
    (0.7, 2.5, 0.4),
];

#[test]
fn kac_holds_per_species_and_per_region_to_1e_8() {
    for (l, w, f) in FLOWS {
        let m = mixing(l, w, f);
        for s in &m.species {
            let tag = format!("Λ={l} W={w} f={f} {:?}", s.species);
            let lag = &s.lagrangian;
            assert!(lag.converged, "{tag}: not converged {lag:?}");
            // The promise checks the identity too: converged only within the tolerance.
            assert_eq!(
                s.converged,
                lag.converged && s.kac_difference <= Params::default().tolerance,
                "{tag}"
            );
            let rel = |a: f64, b: f64| (a - b).abs() / s.area;
            // Kac's lemma: the flux-weighted loop time is the species' area.
            assert!(
                rel(lag.mass, s.area) < 1e-8,
                "{tag}: {} vs {}",
                lag.mass,
                s.area
            );
            assert!(
                ((s.flux_weighted_mean_period.unwrap() - s.mean_recirculation_time)
                    / s.mean_recirculation_time)
                    .abs()
                    < 1e-8,
                "{tag}"
            );
            // ... per region and per half.
            let loops = s.loop_region_mass.expect("exact loops give regions");
            for k in RegionKey::ALL {
                assert!(
                    rel(loops.get(k), s.region_mass.get(k)) < 1e-8,
                    "{tag} {}: {} vs {}",
                    k.name(),
                    loops.get(k),
                    s.region_mass.get(k)
                );
            }
            // ... and with ∫u dt in place of T.
            assert!(
                (s.flux_weighted_mean_speed.unwrap() - s.mean_downslope_speed).abs() < 1e-8,
                "{tag}: {:?} vs {}",
                s.flux_weighted_mean_speed,
                s.mean_downslope_speed
            );
            // The quadrature over starts reproduces the closed-form midline flux.
            assert!((lag.flux - s.flux).abs() < 1e-11 * s.flux, "{tag}");
            assert!(s.kac_difference < 1e-8, "{tag}");
        }
    }
}

#[test]
fn bulk_recirculates_in_4w_at_mean_speed_three_fifths() {
    for (l, w, f) in FLOWS {
        let m = mixing(l, w, f);
        let b = m
            .species
            .iter()
            .find(|s| s.species == Species::Bulk)
            .unwrap();
        assert!((b.flux - 0.25).abs() < 1e-15);
        assert!((b.area - w).abs() < 1e-12 * w);
        assert!((b.mean_recirculation_time - 4.0 * w).abs() < 1e-12 * w);
        assert!((b.flux_weighted_mean_period.unwrap() - 4.0 * w).abs() < 1e-8 * w);
        assert!((b.mean_downslope_speed - 0.6).abs() < 1e-13);
        assert!((b.flux_weighted_mean_speed.unwrap() - 0.6).abs() < 1e-9);
    }
}

#[test]
fn regions_tile_the_cell_and_species_masses_add_up() {
    for (l, w, f) in FLOWS {
        let m = mixing(l, w, f);
        let r = &m.field.regions;
        let areas: f64 = RegionKey::REGIONS.iter().map(|&k| r.get(k).area).sum();
        assert!((areas - w).abs() < 1e-12 * w, "{areas} vs {w}");
        assert!((r.upper_half.area + r.lower_half.area - w).abs() < 1e-12 * w);
        assert!((r.upper_half.area - 0.5 * w).abs() < 1e-12 * w);
        assert!((m.field.mean_small_fraction - f).abs() < 1e-11);
        for k in RegionKey::ALL {
            let c = r.get(k);
            assert!((c.small_mass + c.large_mass - c.area).abs() < 1e-15 * w);
        }
        assert_eq!(r.pure_small.large_mass, 0.0);
        assert_eq!(r.pure_large.small_mass, 0.0);
        for s in &m.species {
            let sum: f64 = RegionKey::REGIONS
                .iter()
                .map(|&k| s.region_mass.get(k))
                .sum();
            assert!((sum - s.area).abs() < 1e-12 * w);
            let halves = s.region_mass.upper_half + s.region_mass.lower_half;
            assert!((halves - s.area).abs() < 1e-12 * w);
        }
        let small = m
            .species
            .iter()
            .find(|s| s.species == Species::Small)
            .unwrap();
        let large = m
            .species
            .iter()
            .find(|s| s.species == Species::Large)
            .unwrap();
        assert!((small.area - f * w).abs() < 1e-10 * w);
        assert!((large.area - (1.0 - f) * w).abs() < 1e-10 * w);
        // The surface is small-rich up to B (6.23), the base up to D (6.29).
        let wave = m.wave.unwrap();
        assert!((m.field.surface_small_fraction - wave.xi_b / w).abs() < 1e-15);
        assert!((m.field.base_small_fraction - wave.xi_d / w).abs() < 1e-15);
    }
}

/// Every region of the wave, the eye's halves apart.
const ALL_REGIONS: [Region; 6] = Region::ALL;

/// `∫ [1, φ, φ u, φ²] dA` over each region by adaptive Gauss-Legendre in `z` between the heights
/// where the region label changes (scanned at points clustered towards the midline and the
/// surface and base, where the bands grow thin, then found by bisection on `Wave::region`), and
/// in `y` between the wave's points: nothing of the band polynomials of `mixing::field` is used.
fn independent(wave: &Wave) -> std::collections::HashMap<Region, [f64; 4]> {
    use std::cell::RefCell;
    let scan: Vec<f64> = {
        let n = 96;
        let mut z: Vec<f64> = (0..=n)
            .flat_map(|k| {
                let t = k as f64 / n as f64;
                [
                    0.5 + 0.5 * t.powi(3),
                    0.5 - 0.5 * t.powi(3),
                    t.powi(3),
                    1.0 - t.powi(3),
                ]
            })
            .collect();
        z.sort_by(f64::total_cmp);
        z.dedup();
        z
    };
    let memo: RefCell<std::collections::HashMap<(u64, Region, usize), f64>> = Default::default();
    let column = |y: f64, region: Region, k: usize| -> f64 {
        if let Some(v) = memo.borrow().get(&(y.to_bits(), region, k)) {
            return *v;
        }
        let mut cuts = vec![0.0];
        for p in scan.windows(2) {
            let (a, b) = (p[0], p[1]);
            let inner = breakpoints(|z| wave.region(y, z), a, b, 1);
            cuts.extend(&inner[1..]);
        }
        cuts.dedup();
        let g = |z: f64| {
            let phi = wave.phi(y, z);
            [1.0, phi, phi * bagnold(z), phi * phi]
        };
        let mut out = std::collections::HashMap::new();
        for p in cuts.windows(2) {
            let r = wave.region(y, 0.5 * (p[0] + p[1]));
            let e: &mut [f64; 4] = out.entry(r).or_insert([0.0; 4]);
            for (j, v) in e.iter_mut().enumerate() {
                *v += adaptive(&|z: f64| g(z)[j], p[0], p[1], 1e-12);
            }
        }
        let mut m = memo.borrow_mut();
        for r in ALL_REGIONS {
            let e = out.get(&r).copied().unwrap_or([0.0; 4]);
            for (j, v) in e.iter().enumerate() {
                m.insert((y.to_bits(), r, j), *v);
            }
        }
        m[&(y.to_bits(), region, k)]
    };
    let pts = [0.0, wave.xi_a, wave.xi_b, wave.xi_d, wave.xi_c, wave.width];
    let mut out = std::collections::HashMap::new();
    for r in ALL_REGIONS {
        let mut v = [0.0; 4];
        for (k, x) in v.iter_mut().enumerate() {
            *x = pts
                .windows(2)
                .map(|p| adaptive(&|y: f64| column(y, r, k), p[0], p[1], 1e-10))
                .sum();
        }
        out.insert(r, v);
    }
    out
}

#[test]
fn field_integrals_match_an_independent_quadrature() {
    let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
    let m = mixing(1.5, 1.85, 0.7);
    let ind = independent(&wave);
    let get = |r: Region, k: usize| ind[&r][k];
    for (key, regions) in [
        (RegionKey::FanUpper, vec![Region::UpperFan]),
        (RegionKey::FanLower, vec![Region::LowerFan]),
        (RegionKey::Eye, vec![Region::UpperEye, Region::LowerEye]),
        (RegionKey::PureSmall, vec![Region::PureSmall]),
        (RegionKey::PureLarge, vec![Region::PureLarge]),
    ] {
        let area: f64 = regions.iter().map(|&r| get(r, 0)).sum();
        let small: f64 = regions.iter().map(|&r| get(r, 1)).sum();
        let c = m.field.regions.get(key);
        assert!(
            (c.area - area).abs() < 1e-7,
            "{key:?}: {} vs {area}",
            c.area
        );
        assert!(
            (c.small_mass - small).abs() < 1e-7,
            "{key:?}: {} vs {small}",
            c.small_mass
        );
    }
    let all = |k: usize| -> f64 { ind.values().map(|v| v[k]).sum() };
    let small = m
        .species
        .iter()
        .find(|s| s.species == Species::Small)
        .unwrap();
    let speed = all(2) / small.area;
    assert!(
        (speed - small.mean_downslope_speed).abs() < 1e-7,
        "{speed} vs {}",
        small.mean_downslope_speed
    );
    let f = m.field.mean_small_fraction;
    let intensity = (all(3) / 1.85 - f * f) / (f * (1.0 - f));
    assert!(
        (intensity - m.field.intensity_of_segregation).abs() < 1e-7,
        "{intensity} vs {}",
        m.field.intensity_of_segregation
    );
}

#[test]
fn half_turn_exchanges_the_species_between_mixes_f_and_1_minus_f() {
    // (6.37): the wave of 1 - f is that of f turned half round, with φ ↦ 1 - φ, so small
    // grains of one recirculate exactly as large grains of the other.
    for f in [0.7, 0.8] {
        let a = mixing(1.5, 1.85, f);
        let b = mixing(1.5, 1.85, 1.0 - f);
        let get = |m: &FlowMixing, sp| m.species.iter().find(|s| s.species == sp).cloned().unwrap();
        let (sa, lb) = (get(&a, Species::Small), get(&b, Species::Large));
        assert!((sa.flux - lb.flux).abs() < 1e-12);
        assert!((sa.area - lb.area).abs() < 1e-10);
        assert!((sa.mean_recirculation_time - lb.mean_recirculation_time).abs() < 1e-9);
        assert!(
            (sa.flux_weighted_mean_period.unwrap() - lb.flux_weighted_mean_period.unwrap()).abs()
                < 1e-8
        );
        let (ra, rb) = (&a.field.regions, &b.field.regions);
        assert!((ra.pure_small.area - rb.pure_large.area).abs() < 1e-10);
        assert!((ra.fan_upper.area - rb.fan_lower.area).abs() < 1e-10);
        assert!((ra.eye.small_mass - rb.eye.large_mass).abs() < 1e-10);
        assert!(
            (a.field.intensity_of_segregation - b.field.intensity_of_segregation).abs() < 1e-10
        );
        assert!((a.field.surface_small_fraction + b.field.base_small_fraction - 1.0).abs() < 1e-12);
    }
}

#[test]
fn the_species_part_downslope_in_opposite_senses_for_30_70_and_50_50() {
    // The field puts the sign: ∫ c u dA per species changes order between these mixes
    // (figure `mixing-vs-mix.svg`: ΔU crosses zero near f = 0.6 at Λ = 3/2).
    let a = mixing(1.5, 1.85, 0.7);
    let b = mixing(1.5, 1.85, 0.5);
    assert!(
        a.longitudinal_segregation_rate > 1e-5,
        "{}",
        a.longitudinal_segregation_rate
    );
    assert!(
        b.longitudinal_segregation_rate < -1e-5,
        "{}",
        b.longitudinal_segregation_rate
    );
    for m in [&a, &b] {
        let get = |sp| m.species.iter().find(|s| s.species == sp).unwrap();
        let (s, l) = (get(Species::Small), get(Species::Large));
        let lagrangian = l.flux_weighted_mean_speed.unwrap() - s.flux_weighted_mean_speed.unwrap();
        assert!(
            (lagrangian - m.longitudinal_segregation_rate).abs()
                < 1e-3 * m.longitudinal_segregation_rate.abs()
        );
        // The bulk speed is the area-weighted mean of the two species'.
        let f = m.flow.small_fraction;
        let mean = f * s.mean_downslope_speed + (1.0 - f) * l.mean_downslope_speed;
        assert!((mean - 0.6).abs() < 1e-12, "{mean}");
    }
}

#[test]
fn large_lambda_tends_to_the_vertical_shock_at_f_w() {
    // As Λ → ∞ the wave closes onto a vertical interface at y = fW (NOTES §3): no eye and
    // no fans, fully segregated (I → 1), the surface and the base small up to fW, and every
    // column moving at 3/5, so ΔU → 0.
    let f = 0.7;
    let m = analyse(&flow(1e4, 1.85, f), Some(1e4), &Params::default(), false).unwrap();
    let r = &m.field.regions;
    assert!(r.eye.area + r.fan_upper.area + r.fan_lower.area < 1e-3);
    assert!((m.field.intensity_of_segregation - 1.0).abs() < 1e-3);
    assert!((m.field.surface_small_fraction - f).abs() < 1e-3);
    assert!((m.field.base_small_fraction - f).abs() < 1e-3);
    assert!(m.longitudinal_segregation_rate.abs() < 1e-5);
    // And Λ = ∞ itself is figure 11(a)'s flat state: small below z = f, large above.
    let flat = analyse(&flow(1.5, 1.85, f), None, &Params::default(), false).unwrap();
    let u_small = adaptive(&bagnold, 0.0, f, 1e-15) / f;
    let u_large = adaptive(&bagnold, f, 1.0, 1e-15) / (1.0 - f);
    assert!((flat.longitudinal_segregation_rate - (u_large - u_small)).abs() < 1e-13);
    assert_eq!(flat.field.intensity_of_segregation, 1.0);
    assert!(flat.species.is_empty());
}

#[test]
fn each_loop_s_residence_adds_up_to_its_period() {
    let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
    for sp in Species::ALL {
        let tracer = Tracer::new(sp, Some(wave), wave.cell);
        for y0 in tracer.even_starts(37) {
            let Ok(r) = loop_residence(&tracer, Some(&wave), y0, 1e-10, StartBar::Required) else {
                continue;
            };
            let regions: f64 = RegionKey::REGIONS.iter().map(|&k| r.time.get(k)).sum();
            assert!((regions - r.period).abs() < 1e-12 * r.period, "{sp:?} {y0}");
            assert!((r.time.upper_half + r.time.lower_half - r.period).abs() < 1e-12 * r.period);
            if sp == Species::Bulk {
                // The bulk streamline cut at the wave's boundaries keeps its period (A3).
                let t = bulk_period(1.85, y0);
                assert!(
                    (r.period - t).abs() < 1e-11 * t,
                    "{y0}: {} vs {t}",
                    r.period
                );
                // The streamline is symmetric under z ↦ 1 - z: half its time in each half.
                assert!((r.time.upper_half - 0.5 * r.period).abs() < 1e-11 * r.period);
            }
            if sp == Species::Small {
                assert_eq!(r.time.pure_large, 0.0);
            }
            if sp == Species::Large {
                assert_eq!(r.time.pure_small, 0.0);
            }
        }
    }
}

/// A single loop's residence carries the closed form's whole bar, as `stripes period --method
/// exact` gives it, so that its `period ± time_error` holds where the pieces' own bars did not:
/// next to a fan centre (the start's rounding) and at small Λ (the crossings'). References:
/// 40-digit quadratures of the same paths (`common::MP_REFERENCES`, as `tests/reference.rs`
/// holds the closed form to them).
#[test]
fn a_loop_s_residence_carries_the_closed_form_s_bar_next_to_fan_centres_and_at_small_lambda() {
    for &(lambda, f, species, y0, reference) in &common::MP_REFERENCES {
        let wave = Wave::solve(lambda, 1.85, f).unwrap();
        let tracer = Tracer::new(species, Some(wave), wave.cell);
        let r = loop_residence(&tracer, Some(&wave), y0, 1e-10, StartBar::Required).unwrap();
        let off = (r.period - reference).abs();
        let at = format!("{lambda} {f} {species:?} {y0}");
        assert!(
            off <= r.time_error,
            "{at}: off by {off:e}, bar {:e}",
            r.time_error
        );
        let e = stripes::loops::exact(&tracer, y0, stripes::loops::Measure::Period);
        let (t, bar) = (e.period.unwrap(), e.period_error.unwrap());
        assert!(
            (r.period - t).abs() <= 1e-14 * t,
            "{at}: {} vs {t}",
            r.period
        );
        assert!(
            (r.time_error - bar).abs() <= 1e-6 * bar,
            "{at}: {:e} vs {bar:e}",
            r.time_error
        );
    }
    // The pieces' own bars, which the residence summed before, left some of these out against
    // the references with the lower fan from ξ_2 (`common::MP_REFERENCES` before 2026-12-17);
    // against the corrected references they no longer do, so this test holds the residence to
    // the closed form's whole bar and the references, not to that contrast.
}

#[test]
fn the_rtd_is_a_distribution_whose_mean_is_the_recirculation_time() {
    let m = mixing(1.5, 1.85, 0.7);
    for s in &m.species {
        let r = s.rtd.as_ref().unwrap();
        assert_eq!(r.failed, 0, "{:?}", s.species);
        assert!(r.cumulative.windows(2).all(|c| c[1] >= c[0]));
        assert_eq!(*r.cumulative.last().unwrap(), 1.0);
        let mass: f64 = r
            .edges
            .windows(2)
            .zip(&r.density)
            .map(|(e, d)| d * (e[1].log10() - e[0].log10()))
            .sum();
        assert!((mass - 1.0 + r.cumulative[0]).abs() < 1e-12);
        // The sampled flux is the closed-form one to the accuracy of the sampling.
        assert!(((r.sampled_flux - s.flux) / s.flux).abs() < 1e-3);
        // The mean period over the distribution, from its cumulative curve, is τ_c to the
        // accuracy of 40 bins.
        let mean: f64 = r
            .edges
            .windows(2)
            .zip(r.cumulative.windows(2))
            .map(|(e, c)| 0.5 * (e[0] + e[1]) * (c[1] - c[0]))
            .sum::<f64>()
            + r.edges[0] * r.cumulative[0];
        assert!(
            ((mean - s.mean_recirculation_time) / s.mean_recirculation_time).abs() < 2e-2,
            "{:?}: {mean} vs {}",
            s.species,
            s.mean_recirculation_time
        );
    }
}

#[test]
fn starts_without_a_loop_are_counted_and_keep_the_result_unconverged() {
    // A coarse rk4 run cannot close loops next to the walls: their flux is reported, and the
    // result is not presented as converged.
    let params = Params {
        species: vec![Species::Small],
        solver: Solver::Integrate(stripes::integrate::Settings {
            method: stripes::integrate::Method::Rk4,
            step: 0.05,
            ..Default::default()
        }),
        ..Params::default()
    };
    let m = analyse(&flow(1.5, 1.85, 0.7), Some(1.5), &params, false).unwrap();
    let s = &m.species[0];
    assert!(s.lagrangian.unresolved_flux > 0.0);
    assert!(!s.lagrangian.converged);
    assert!(s.loop_region_mass.is_none());
}

#[test]
fn mixing_command_prints_the_measures_and_refuses_bad_input() {
    let d = tempfile::tempdir().unwrap();
    let o = stripes(&["mixing", "--lambda", "1.5", "--mix", "30:70"], d.path());
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "intensity_of_segregation",
        "surface_small_fraction",
        "base_small_fraction",
    ] {
        assert!(v["field"][key].is_f64(), "{key}");
    }
    for r in ["pure_small", "pure_large", "eye", "fan_upper", "fan_lower"] {
        assert!(v["field"]["regions"][r]["area"].is_f64(), "{r}");
    }
    for sp in ["bulk", "small", "large"] {
        for key in [
            "area",
            "flux",
            "mean_recirculation_time",
            "flux_weighted_mean_period",
            "mean_downslope_speed",
            "flux_weighted_mean_speed",
        ] {
            assert!(v["species"][sp][key].is_f64(), "{sp}.{key}");
        }
        assert!(v["species"][sp]["region_mass"]["eye"].is_f64());
    }
    let tau = v["species"]["bulk"]["mean_recirculation_time"]
        .as_f64()
        .unwrap();
    assert!((tau - 4.0 * 1.85).abs() < 1e-12);
    assert!(v["longitudinal_segregation_rate"].as_f64().unwrap() > 0.0);
    let o = stripes(
        &[
            "mixing", "--lambda", "1.5", "--mix", "50:50", "--format", "csv",
        ],
        d.path(),
    );
    assert!(o.status.success());
    let csv = String::from_utf8(o.stdout).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .starts_with("family,lambda,width")
    );
    for (args, needle) in [
        (
            vec!["--lambda", "1.5", "--mix", "30:70", "--tolerance", "2"],
            "tolerance",
        ),
        (vec!["--lambda", "-1", "--mix", "30:70"], "lambda"),
        (vec!["--lambda", "1.5", "--mix", "0:70"], "mix"),
        (
            vec!["--lambda", "1.5", "--mix", "30:70", "--method", "rk5"],
            "method",
        ),
    ] {
        let mut all = vec!["mixing"];
        all.extend(args);
        let o = stripes(&all, d.path());
        assert!(!o.status.success());
        assert!(text(&o).contains(needle), "{needle}: {}", text(&o));
    }
}

#[test]
fn bad_mixing_blocks_name_their_field() {
    let scene = |block: &str| {
        format!(
            r#"{{"name":"m","flow":{{"lambda":1.5,"width":1.85,"mix":"30:70"}},"mixing":{block}}}"#
        )
    };
    for (block, path) in [
        (r#"{"lambdas":[]}"#, "mixing.lambdas"),
        (r#"{"lambdas":[1.5,-1]}"#, "mixing.lambdas[1]"),
        (r#"{"mixes":["30:70","0:1"]}"#, "mixing.mixes[1]"),
        (r#"{"tolerance":0}"#, "mixing.tolerance"),
        (r#"{"species":[]}"#, "mixing.species"),
        (r#"{"rtd_bins":0}"#, "mixing.rtd_bins"),
        (r#"{"residence_starts":1}"#, "mixing.residence_starts"),
        (r#"{"method":"dopri5","rtol":2}"#, "mixing.rtol"),
        (r#"{"colour":1}"#, "colour"),
    ] {
        let text = scene(block);
        let e = stripes::scenario::Scene::from_json(&text)
            .and_then(|s| s.validate().map(|()| s))
            .unwrap_err();
        assert!(e.to_string().contains(path), "{block}: {e}");
    }
}

#[test]
fn a_mix_family_member_without_a_wave_stops_the_scene_before_any_work() {
    // The flow's own wave exists; a member of its Λ family does not (B of (6.23) leaves the
    // narrow cell).
    let text = r#"{"name":"m","flow":{"lambda":1.5,"width":0.1,"mix":"10:90"},"mixing":{"lambdas":[1.5,0.01]}}"#;
    let scene = stripes::scenario::Scene::from_json(text).unwrap();
    let e = stripes::run::preflight(&scene, 1 << 34, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no steady wave"), "{e}");
}

#[test]
fn midline_fluxes_are_the_species_streamfunction_peaks() {
    // The one-way flux is the largest magnitude of the species streamfunction along the
    // midline. In the 30:70 cell `w_s < 0` throughout the eye, so every small grain crosses
    // upwards in the pure phase left of the centre: Q_s = 1/4, the bulk's; large grains
    // cross upwards only in the eye, and their streamfunction peaks at C: Q_l = -ψ_C. At
    // 50:50, with A left of the centre, Q_s = -ψ_A.
    let a = mixing(1.5, 1.85, 0.7);
    let b = mixing(1.5, 1.85, 0.5);
    let q = |m: &FlowMixing, sp| m.species.iter().find(|s| s.species == sp).unwrap().flux;
    let (wa, wb) = (a.wave.unwrap(), b.wave.unwrap());
    assert!((q(&a, Species::Small) - 0.25).abs() < 1e-15);
    assert!((q(&a, Species::Large) + wa.psi_c).abs() < 1e-15);
    assert!((q(&b, Species::Small) + wb.psi_a).abs() < 1e-15);
    assert!((q(&b, Species::Large) + wb.psi_c).abs() < 1e-15);
}

#[test]
fn the_readme_table_of_mixing_numbers_is_what_the_code_computes() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("<!-- mixing-table").expect("marker");
    let end = readme
        .find("<!-- end mixing-table -->")
        .expect("end marker");
    let rows: Vec<&str> = readme[start..end]
        .lines()
        .filter(|l| l.starts_with("| 30:70") || l.starts_with("| 50:50"))
        .collect();
    assert_eq!(rows.len(), 2);
    for row in rows {
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        let f = stripes::scenario::parse_mix("mix", cells[0]).unwrap();
        let m = mixing(1.5, 1.85, f);
        let get = |sp| m.species.iter().find(|s| s.species == sp).unwrap();
        let expect = [
            format!("{:.4}", get(Species::Bulk).mean_recirculation_time),
            format!("{:.4}", get(Species::Small).mean_recirculation_time),
            format!("{:.4}", get(Species::Large).mean_recirculation_time),
            sci(get(Species::Small).mean_downslope_speed - 0.6),
            sci(get(Species::Large).mean_downslope_speed - 0.6),
            sci(m.longitudinal_segregation_rate),
            format!("{:.4}", m.field.intensity_of_segregation),
            format!("{:.4}", m.field.surface_small_fraction),
            format!("{:.4}", m.field.base_small_fraction),
        ];
        assert_eq!(cells[1..], expect[..], "{row}");
    }
}

/// `%.3e` as Python and the README print it: `-7.517e-05`.
fn sci(x: f64) -> String {
    let s = format!("{x:.3e}");
    let (m, e) = s.split_once('e').unwrap();
    let (sign, digits) = match e.strip_prefix('-') {
        Some(d) => ("-", d),
        None => ("+", e),
    };
    format!("{m}e{sign}{digits:0>2}")
}

#[test]
fn region_methods_time_each_region_as_the_closed_form_does() {
    // The region-aware integrators stop at every located boundary, so their pieces time each
    // region; at rtol 1e-12 they agree with the closed-form pieces of appendices A and B.
    let tight = stripes::integrate::Settings {
        rtol: 1e-12,
        atol: 1e-14,
        ..Default::default()
    };
    for f in [0.7, 0.5] {
        let wave = Wave::solve(1.5, 1.85, f).unwrap();
        for sp in [Species::Small, Species::Large] {
            let tracer = Tracer::new(sp, Some(wave), wave.cell);
            for y0 in tracer.even_starts(9) {
                let exact = stripes::loops::exact(&tracer, y0, stripes::loops::Measure::Period);
                let run = stripes::loops::measure(&tracer, y0, &tight);
                let t = exact.period.unwrap();
                for k in RegionKey::REGIONS {
                    let (a, b) = (exact.time_in.get(k).unwrap(), run.time_in.get(k).unwrap());
                    assert!(
                        (a - b).abs() < 1e-8 * t,
                        "{f} {sp:?} {y0} {}: {a} vs {b}",
                        k.name()
                    );
                }
                assert!(run.time_in.upper_half.is_none());
                let halves = exact.time_in.upper_half.unwrap() + exact.time_in.lower_half.unwrap();
                assert!((halves - t).abs() < 1e-12 * t);
            }
        }
    }
}

#[test]
fn converged_is_a_promise_in_narrow_wide_and_extreme_cells() {
    // Flows where the eye spans the midline, loops stay inside the eye, the wave is a thin
    // sliver (Λ = 100) or the cell is narrow: wherever a species says `converged`, the field
    // and the loops agree to its tolerance; where they do not, it says so.
    let tol = Params::default().tolerance;
    for (l, w, f) in [
        (0.2, 0.3, 0.1),
        (0.2, 1.0, 0.5),
        (0.5, 1.0, 0.1),
        (3.0, 0.3, 0.5),
        (100.0, 1.0, 0.9),
        (100.0, 4.0, 0.5),
        (0.2, 10.0, 0.9),
    ] {
        let m = analyse(&flow(l, w, f), Some(l), &Params::default(), false).unwrap();
        for s in &m.species {
            let tag = format!("Λ={l} W={w} f={f} {:?}", s.species);
            assert!(s.kac_difference.is_finite(), "{tag}");
            if s.converged {
                assert!(s.kac_difference <= tol, "{tag}: {}", s.kac_difference);
            } else {
                assert!(
                    s.kac_difference > tol
                        || s.lagrangian.mass_error > tol * s.lagrangian.mass
                        || s.lagrangian.unresolved_flux > tol * s.lagrangian.flux,
                    "{tag}"
                );
                // Even unconverged, the halving of stretches keeps them close.
                assert!(s.kac_difference < 1e-7, "{tag}: {}", s.kac_difference);
            }
        }
    }
}

#[test]
fn a_species_whose_loops_all_fail_reports_no_means_and_no_convergence() {
    // Every large-grain loop of a nearly all-small cell is out of the closed form's reach
    // (issue 18): the means are absent, not 0, and nothing says converged.
    let params = Params {
        species: vec![Species::Large],
        ..Params::default()
    };
    let m = analyse(
        &flow(1.5, 1.85, 1.0 / (1.0 + 1e-6)),
        Some(1.5),
        &params,
        false,
    )
    .unwrap();
    let s = &m.species[0];
    if s.lagrangian.unresolved_flux >= 0.5 * s.flux {
        assert!(!s.converged);
        assert!(s.lagrangian.mass < 0.5 * s.area);
    }
    if s.lagrangian.mass == 0.0 {
        assert_eq!(s.flux_weighted_mean_period, None);
        assert_eq!(s.flux_weighted_mean_speed, None);
    }
    let json = serde_json::to_string(&m).unwrap();
    assert!(!json.contains("null") || json.contains("\"flux_weighted_mean_period\":null"));
    // Λ = ∞ is written as "inf", not as null.
    let flat = analyse(&flow(1.5, 1.85, 0.7), None, &Params::default(), false).unwrap();
    let v = serde_json::to_value(&flat).unwrap();
    assert_eq!(v["flow"]["lambda"], "inf");
}
