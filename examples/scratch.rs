use stripes::integrate::{Settings, run_loop};
use stripes::tracer::{Field, Species};
use stripes::wave::Wave;
fn main() {
    let w = Wave::solve(1.5, 1.85, 0.5).unwrap();
    let f = Field::new(Species::Small, Some(w), w.cell);
    for d in [1e-2, 1e-3, 1e-4, 1e-5, -1e-2, -1e-3, -1e-4, -1e-5] {
        let r = run_loop::<2, 3>(&f, w.xi_a - d, &Settings::default());
        println!(
            "{d}: {:?} t={} y={} z={} {:?}",
            r.status, r.t, r.state[0], r.state[1], r.stats
        );
    }
}
