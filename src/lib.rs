//! `stripes`: particle paths and mixing through the exact steady breaking size-segregation wave
//! of a bidisperse granular avalanche with secondary vortices (see `README.md`).

pub mod field;
pub mod flow;
pub mod integrate;
pub mod loops;
pub mod observe;
pub mod output;
pub mod paths;
pub mod plot;
pub mod record;
pub mod reference;
pub mod roots;
pub mod run;
pub mod scenario;
pub mod study;
pub mod tracer;
pub mod wave;
