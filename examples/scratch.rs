use stripes::integrate::{Method, Settings};
use stripes::loops::{even_starts, measure};
use stripes::reference::exact_loop;
use stripes::tracer::{Field, Species};
use stripes::wave::Wave;
fn main() {
    let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
    println!("W-xiA {} xiA {} xiC {}", 1.85 - w.xi_a, w.xi_a, w.xi_c);
    let st = Settings {
        method: Method::Dop853Regions,
        rtol: 1e-12,
        atol: 1e-14,
        ..Default::default()
    };
    let f = Field::new(Species::Small, Some(w), w.cell);
    let mut v: Vec<(f64, f64, u64)> = even_starts(Species::Small, 1.85, Some(&w), 100)
        .into_iter()
        .map(|y0| {
            let e = exact_loop(&f, y0).unwrap().period;
            let r = measure(&f, y0, &st);
            (y0, (r.period.unwrap() - e).abs() / e, r.rhs_evals)
        })
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    for x in &v[..8] {
        println!("{:?}", x);
    }
}
