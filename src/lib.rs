//! `stripes`: particle paths and mixing through the exact steady breaking size-segregation wave
//! of a bidisperse granular avalanche with secondary vortices (see `README.md`).
//!
//! Modules in the order data flows: [`scenario`] (scene files) → [`flow`] (the vortex) →
//! [`wave`] (the exact field) → [`tracer`] (species, velocities, start domains) → [`integrate`]
//! (methods, events, sampling) → [`loops`], [`reference`](mod@reference), [`study`], [`paths`] (measurements)
//! → [`line`](mod@line) (the released line over time) → [`field`] (figure data) → [`export`] (CSV, JSON, MCAP, SVG) ; [`run`] ties a scene to its
//! files, and [`cost`] counts its work before it starts.
//!
//! ```
//! use stripes::integrate::Settings;
//! use stripes::loops::measure;
//! use stripes::tracer::{Species, Tracer};
//! use stripes::wave::Wave;
//!
//! // The steady wave of a 30:70 mix at Λ = 3/2 in the paper's cell, W = 1.85 (§6.4) ...
//! let wave = Wave::solve(1.5, 1.85, 0.7).unwrap();
//! assert!((wave.mass() - 0.7).abs() < 1e-12);
//! assert!(wave.xi_a < wave.xi_b && wave.xi_b < wave.xi_d && wave.xi_d < wave.xi_c);
//! // ... and the period of one small-grain loop through it (figure 15a).
//! let small = Tracer::new(Species::Small, Some(wave), wave.cell);
//! let r = measure(&small, 0.3, &Settings::default());
//! assert!(r.period.unwrap() > 4.8 && r.closure_error.unwrap() < 1e-9);
//! ```

pub mod scenario;

pub mod flow;
pub mod number;
pub mod roots;
pub mod wave;
pub mod zone;

pub mod tracer;

pub mod integrate;

pub mod line;
pub mod loops;
pub mod mixing;
pub mod paths;
pub mod reference;
pub mod study;

pub mod export;
pub mod field;

pub mod cost;
pub mod observe;
pub mod run;
