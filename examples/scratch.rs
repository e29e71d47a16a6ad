use stripes::integrate::Settings;
use stripes::loops::measure;
use stripes::reference::exact_loop;
use stripes::tracer::{Field, Species};
use stripes::wave::Wave;
fn main() {
    for frac in [0.7, 0.5] {
        let w = Wave::solve(1.5, 1.85, frac).unwrap();
        let st = Settings {
            rtol: 1e-13,
            atol: 1e-15,
            ..Default::default()
        };
        for sp in Species::ALL {
            let f = Field::new(sp, Some(w), w.cell);
            for y0 in stripes::loops::even_starts(sp, 1.85, Some(&w), 12) {
                let e = exact_loop(&f, y0);
                let n = measure(&f, y0, &st);
                match e {
                    Ok(e) => println!(
                        "{frac} {:?} y0={y0:.4} exact={:.14} num={:.14} rel={:.2e}",
                        sp,
                        e.period,
                        n.period.unwrap_or(f64::NAN),
                        (e.period - n.period.unwrap_or(f64::NAN)).abs() / e.period
                    ),
                    Err(x) => println!("{sp:?} {y0} {x}"),
                }
            }
        }
    }
}
