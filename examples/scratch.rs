use stripes::reference::exact_loop;
use stripes::tracer::{Field, Species};
use stripes::wave::Wave;
fn main() {
    let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
    for sp in Species::ALL {
        let f = Field::new(sp, Some(w), w.cell);
        for y0 in [0.3, 0.6, 1.2, 1.4, 1.7] {
            if let Ok(e) = exact_loop(&f, y0) {
                println!("{sp:?} {y0} T={:.10} drift={:.10}", e.period, e.drift);
            }
        }
    }
}
