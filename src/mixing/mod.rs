//! Mixing measures of one flow: how fast each species recirculates, where it spends its time,
//! how fast the species part downslope, and how segregated the field itself is. Each measure
//! is computed twice, from the field ([`field`], Eulerian) and from the loops ([`kac`],
//! Lagrangian), and the two must agree by Kac's lemma (see `README.md`, "Mixing").

pub mod field;
pub mod kac;
pub mod residence;

use serde::Serialize;

pub use crate::zone::{RegionKey, Regional};

pub mod rtd;

use crate::flow::{Flow, bagnold_column};
use crate::loops::Solver;
use crate::tracer::{Species, Tracer};
use crate::wave::{Wave, WaveError};
use field::{FieldMeasures, RegionContent, SpeciesField};
use kac::Lagrangian;

/// How a mixing analysis is made, with documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// The species whose loops are followed. Default all three.
    pub species: Vec<Species>,
    /// The relative error bar asked of the Lagrangian integrals over the starts, in
    /// `[1e-13, 1e-3]`; a species is `converged` only when its error bar and the share of its
    /// flux through starts without a loop are both within it. Default 1e-10.
    pub tolerance: f64,
    /// How each loop is measured: only `exact` gives residence by region. Default exact.
    pub solver: Solver,
    /// Starts sampled per stretch of the midline for the RTD, in `[2, 10000]`. Default 48.
    pub rtd_samples: usize,
    /// Bins of the RTD density, in `[1, 1000]`. Default 40.
    pub rtd_bins: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            species: Species::all(),
            tolerance: 1e-10,
            solver: Solver::Exact {
                t_max: f64::INFINITY,
            },
            rtd_samples: 48,
            rtd_bins: 40,
        }
    }
}

/// The error bars [`Params::validate`] allows: below 1e-13 the field's own integrals
/// (`FIELD_TOLERANCE`) cannot follow, above 1e-3 the measures' differences (a few 1e-4) are lost.
pub const TOLERANCE_RANGE: (f64, f64) = (1e-13, 1e-3);

/// A bad parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value}: {allowed}")]
pub struct ParamsError {
    pub name: &'static str,
    pub value: String,
    pub allowed: &'static str,
}

impl Params {
    pub fn validate(&self) -> Result<(), ParamsError> {
        let bad = |name, value: String, allowed| {
            Err(ParamsError {
                name,
                value,
                allowed,
            })
        };
        if self.species.is_empty() {
            return bad("species", "[]".into(), "must name at least one species");
        }
        let (lo, hi) = TOLERANCE_RANGE;
        if !(self.tolerance >= lo && self.tolerance <= hi) {
            return bad(
                "tolerance",
                crate::number::shown(self.tolerance),
                "must lie in [1e-13, 1e-3]",
            );
        }
        if !(2..=10_000).contains(&self.rtd_samples) {
            return bad(
                "rtd_samples",
                self.rtd_samples.to_string(),
                "must be 2 to 10000",
            );
        }
        if !(1..=1000).contains(&self.rtd_bins) {
            return bad("rtd_bins", self.rtd_bins.to_string(), "must be 1 to 1000");
        }
        Ok(())
    }
}

/// One species' measures, Eulerian and Lagrangian side by side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeciesMixing {
    pub species: Species,
    /// `A_c = ∫ c dA`.
    pub area: f64,
    /// `Q_c = ½ ∫ c|w_c| dy` on the midline (closed form).
    pub flux: f64,
    /// `τ_c = A_c / Q_c`.
    pub mean_recirculation_time: f64,
    /// `½ ∫ T c|w_c| dy0 / Q_c`: equal to `τ_c` by Kac's lemma (absent when no loop could
    /// be computed).
    pub flux_weighted_mean_period: Option<f64>,
    /// `ū_c = ∫ c u dA / A_c`.
    pub mean_downslope_speed: f64,
    /// `½ ∫ (∫u dt) c|w_c| dy0 / ½ ∫ T c|w_c| dy0`: equal to `ū_c` by Kac's lemma.
    pub flux_weighted_mean_speed: Option<f64>,
    /// `∫_R c dA` from the field.
    pub region_mass: Regional<f64>,
    /// `½ ∫ t_R c|w_c| dy0` from the loops (absent when the solver gives no regions).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loop_region_mass: Option<Regional<f64>>,
    /// The largest relative difference between the Eulerian and the Lagrangian side over the
    /// area, the downslope flux and (where measured) every region's mass, relative to `A_c`.
    pub kac_difference: f64,
    /// The promise: the loops' integrals are within `tolerance` by their own error bar and
    /// flux left out, and they agree with the field to `tolerance` (`kac_difference`), the
    /// identity checked rather than assumed.
    pub converged: bool,
    pub lagrangian: Lagrangian,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtd: Option<rtd::Rtd>,
}

/// The mixing measures of one flow.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlowMixing {
    /// `flow.lambda` is written `"inf"` for `Λ = ∞`.
    #[serde(serialize_with = "flow_json")]
    pub flow: Flow,
    /// `None` for `Λ = ∞`: no vortex, the flat interface of figure 11(a).
    pub wave: Option<Wave>,
    pub field: FieldMeasures,
    /// Per species (none for `Λ = ∞`, where nothing recirculates).
    #[serde(serialize_with = "by_species")]
    pub species: Vec<SpeciesMixing>,
    /// `ΔU = ū_l - ū_s` from the field: the rate at which the species part downslope.
    pub longitudinal_segregation_rate: f64,
}

fn flow_json<S: serde::Serializer>(f: &Flow, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct;
    let mut m = s.serialize_struct("Flow", 3)?;
    if f.lambda.is_finite() {
        m.serialize_field("lambda", &f.lambda)?;
    } else {
        m.serialize_field("lambda", "inf")?;
    }
    m.serialize_field("width", &f.width)?;
    m.serialize_field("small_fraction", &f.small_fraction)?;
    m.end()
}

fn by_species<S: serde::Serializer>(v: &[SpeciesMixing], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(v.len()))?;
    for sp in v {
        m.serialize_entry(sp.species.name(), sp)?;
    }
    m.end()
}

/// Why an analysis could not run.
#[derive(Debug, thiserror::Error)]
pub enum MixingError {
    #[error(transparent)]
    Params(#[from] ParamsError),
    #[error(transparent)]
    Wave(#[from] WaveError),
}

/// The quadrature target of the Eulerian integrals, relative to the cell's area.
const FIELD_TOLERANCE: f64 = 1e-13;

/// The mixing measures of `flow` (`lambda = None` for `Λ = ∞`) with `params`; `with_rtd`
/// adds the distributions (the families leave them out).
pub fn analyse(
    flow: &Flow,
    lambda: Option<f64>,
    params: &Params,
    with_rtd: bool,
) -> Result<FlowMixing, MixingError> {
    params.validate()?;
    let Some(lambda) = lambda else {
        return Ok(flat(flow));
    };
    let wave = Wave::solve(lambda, flow.width, flow.small_fraction)?;
    let flow = Flow { lambda, ..*flow };
    let e = field::eulerian(&wave, &params.species, FIELD_TOLERANCE);
    let species = e
        .species
        .iter()
        .map(|(sp, ef)| species_mixing(&wave, *sp, ef, params, with_rtd))
        .collect();
    Ok(FlowMixing {
        flow,
        wave: Some(wave),
        longitudinal_segregation_rate: e.large_speed - e.small_speed,
        field: e.field,
        species,
    })
}

fn species_mixing(
    wave: &Wave,
    sp: Species,
    ef: &SpeciesField,
    params: &Params,
    with_rtd: bool,
) -> SpeciesMixing {
    let tracer = Tracer::new(sp, Some(*wave), wave.cell);
    let l = kac::lagrangian(
        &tracer,
        Some(wave),
        &params.solver,
        params.tolerance,
        ef.area,
    );
    // NaN (a side that could not be computed) counts as the largest difference.
    let mut diffs = vec![
        (l.mass - ef.area) / ef.area,
        (l.downslope_flux - ef.downslope_flux) / ef.area,
    ];
    if let Some(lr) = &l.region_mass {
        diffs.extend(RegionKey::ALL.map(|k| (lr.get(k) - ef.region_mass.get(k)) / ef.area));
    }
    let diff = diffs.iter().fold(0.0f64, |m, d| {
        if d.is_nan() {
            f64::INFINITY
        } else {
            m.max(d.abs())
        }
    });
    let rtd = with_rtd.then(|| {
        rtd::rtd(
            &tracer,
            Some(wave),
            &kac::stretches_cuts(&tracer, Some(wave)),
            params.rtd_samples,
            params.rtd_bins,
        )
    });
    SpeciesMixing {
        species: sp,
        area: ef.area,
        flux: ef.flux,
        mean_recirculation_time: ef.mean_recirculation_time,
        flux_weighted_mean_period: l.flux_weighted_mean_period,
        mean_downslope_speed: ef.mean_downslope_speed,
        flux_weighted_mean_speed: l.flux_weighted_mean_speed,
        region_mass: ef.region_mass,
        loop_region_mass: l.region_mass,
        kac_difference: diff,
        converged: l.converged && diff <= params.tolerance,
        lagrangian: l,
        rtd,
    }
}

/// `Λ = ∞` (figure 11a): no recirculation, small grains below `z = f`, large above. Its field
/// measures are closed-form; nothing recirculates, so no species has loops.
fn flat(flow: &Flow) -> FlowMixing {
    let (f, w) = (flow.small_fraction, flow.width);
    let zero = RegionContent {
        area: 0.0,
        small_mass: 0.0,
        large_mass: 0.0,
    };
    // The halves: the interface at z = f cuts one of them.
    let small_in = |lo: f64, hi: f64| w * (hi.min(f) - lo.min(f)).max(0.0);
    let half = |lo: f64, hi: f64| RegionContent {
        area: w * (hi - lo),
        small_mass: small_in(lo, hi),
        large_mass: w * (hi - lo) - small_in(lo, hi),
    };
    let regions = Regional {
        pure_small: RegionContent {
            area: f * w,
            small_mass: f * w,
            large_mass: 0.0,
        },
        pure_large: RegionContent {
            area: (1.0 - f) * w,
            small_mass: 0.0,
            large_mass: (1.0 - f) * w,
        },
        eye: zero,
        fan_upper: zero,
        fan_lower: zero,
        upper_half: half(0.5, 1.0),
        lower_half: half(0.0, 0.5),
    };
    // (7.4) over each layer.
    let small_speed = bagnold_column(0.0, f) / f;
    let large_speed = bagnold_column(f, 1.0) / (1.0 - f);
    FlowMixing {
        flow: Flow {
            lambda: f64::INFINITY,
            ..*flow
        },
        wave: None,
        field: FieldMeasures {
            intensity_of_segregation: 1.0,
            surface_small_fraction: 0.0,
            base_small_fraction: 1.0,
            mean_small_fraction: f,
            regions,
            error_estimate: 0.0,
        },
        species: Vec::new(),
        longitudinal_segregation_rate: large_speed - small_speed,
    }
}

/// The residence of loops from evenly spaced starts of one species (the companion of
/// figure 15 in `residence.svg`), by the closed form.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeciesResidence {
    pub species: Species,
    pub y0: Vec<f64>,
    /// `None` where the closed form gives no loop.
    pub loops: Vec<Option<residence::LoopResidence>>,
}

/// A `mixing` block: the flow's measures, the residence of single loops, and the families.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub params: Params,
    /// Evenly spaced starts per species for the residence of single loops.
    pub residence_starts: usize,
    /// The `Λ` family (`None` for `Λ = ∞`), at the flow's mix.
    pub lambdas: Vec<Option<f64>>,
    /// The mix family, `("LARGE:SMALL", small fraction)`, at the flow's `Λ`.
    pub mixes: Vec<(String, f64)>,
}

/// Everything a `mixing` block produces.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MixingData {
    #[serde(flatten)]
    pub flow: FlowMixing,
    pub residence: Vec<SpeciesResidence>,
    pub lambda_family: Vec<FlowMixing>,
    pub mix_family: Vec<MixMember>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MixMember {
    pub mix: String,
    #[serde(flatten)]
    pub mixing: FlowMixing,
}

impl Plan {
    /// Every wave the plan needs, built (so that a scene is refused before any work).
    pub fn check(&self, flow: &Flow) -> Result<(), MixingError> {
        self.params.validate()?;
        Wave::solve(flow.lambda, flow.width, flow.small_fraction)?;
        for l in self.lambdas.iter().flatten() {
            Wave::solve(*l, flow.width, flow.small_fraction)?;
        }
        for (_, f) in &self.mixes {
            Wave::solve(flow.lambda, flow.width, *f)?;
        }
        Ok(())
    }

    pub fn run(
        &self,
        flow: &Flow,
        observer: &dyn crate::observe::Observer,
    ) -> Result<MixingData, MixingError> {
        self.check(flow)?;
        let members = 1 + self.lambdas.len() + self.mixes.len();
        observer.begin("mixing", members as u64);
        let main = analyse(flow, Some(flow.lambda), &self.params, true)?;
        observer.advance(1);
        let wave = main.wave.expect("a finite Λ has a wave");
        let residence = self
            .params
            .species
            .iter()
            .map(|&sp| {
                let tracer = Tracer::new(sp, Some(wave), wave.cell);
                let y0 = tracer.even_starts(self.residence_starts);
                let loops = {
                    use rayon::prelude::*;
                    y0.par_iter()
                        .map(|&y| {
                            residence::loop_residence(
                                &tracer,
                                Some(&wave),
                                y,
                                1e-10,
                                residence::StartBar::Required,
                            )
                            .ok()
                        })
                        .collect()
                };
                SpeciesResidence {
                    species: sp,
                    y0,
                    loops,
                }
            })
            .collect();
        let mut lambda_family = Vec::new();
        for l in &self.lambdas {
            lambda_family.push(analyse(flow, *l, &self.params, false)?);
            observer.advance(1);
        }
        let mut mix_family = Vec::new();
        for (mix, f) in &self.mixes {
            let member = Flow {
                small_fraction: *f,
                ..*flow
            };
            mix_family.push(MixMember {
                mix: mix.clone(),
                mixing: analyse(&member, Some(flow.lambda), &self.params, false)?,
            });
            observer.advance(1);
        }
        observer.end();
        Ok(MixingData {
            flow: main,
            residence,
            lambda_family,
            mix_family,
        })
    }
}
