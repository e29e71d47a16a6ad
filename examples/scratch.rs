use std::time::Instant;
fn main() {
    let w = stripes::wave::Wave::solve(1.5, 1.85, 0.7).unwrap();
    let n = 2_000_000;
    let t = Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let y = 1.85 * (i % 1000) as f64 / 1000.0;
        acc += w.phi(y, 0.3 + (i % 7) as f64 * 0.05);
    }
    println!("phi {:?} {acc}", t.elapsed());
    #[derive(serde::Serialize)]
    struct T {
        id: usize,
        x: f64,
        y: f64,
        z: f64,
        phi: Option<f64>,
    }
    let v: Vec<T> = (0..1000)
        .map(|i| T {
            id: i,
            x: 1.2345678901234 * i as f64,
            y: 0.123456789012345,
            z: 0.98765432109876,
            phi: Some(0.5719930487650039),
        })
        .collect();
    let t = Instant::now();
    let mut total = 0;
    for _ in 0..2000 {
        let b = serde_json::to_vec(&v).unwrap();
        total += b.len();
    }
    println!("json {:?} {total}", t.elapsed());
    let data = vec![7u8; total];
    let t = Instant::now();
    let c = zstd::bulk::compress(&data[..50_000_000], 0).unwrap();
    println!("zstd 50MB {:?} {}", t.elapsed(), c.len());
}
