//! How a number is shown to a person in a message: as Rust writes it where that is short, in
//! exponent form where it would run to hundreds of digits (`5e-324`, `1e308`).

/// `v` as a message shows it.
pub fn shown(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::shown;

    #[test]
    fn long_numbers_are_shown_short() {
        assert_eq!(shown(1.5), "1.5");
        assert_eq!(shown(0.001), "0.001");
        assert_eq!(shown(5e-324), "5e-324");
        assert_eq!(shown(1e308), "1e308");
        assert_eq!(shown(-2.5e-7), "-2.5e-7");
        assert_eq!(shown(f64::NAN), "NaN");
    }
}
