//! Bracketed root finding to the last representable digit, shared by the wave construction
//! (points C and A of §6.4) and the closed-form path crossings of appendices A and B.

/// Bisection of `f` on a bracket `[a, b]` with `f(a)` and `f(b)` of opposite sign (or zero).
/// Runs until the bracket cannot shrink further in floating point, so the root is correct to one
/// ulp of the bracket; about 60 evaluations for an O(1) interval. Returns `None` without a
/// sign change or when `f` returns a non-finite value.
pub fn bisect<F: Fn(f64) -> f64>(f: F, mut a: f64, mut b: f64) -> Option<f64> {
    let mut fa = f(a);
    let fb = f(b);
    if !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    loop {
        let m = 0.5 * (a + b);
        if m <= a.min(b) || m >= a.max(b) {
            return Some(if fa.abs() < fb.abs() { a } else { b });
        }
        let fm = f(m);
        if !fm.is_finite() {
            return None;
        }
        if fm == 0.0 {
            return Some(m);
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
}

/// The first root of `f` to the right of `a` on `(a, b]`, where `f(a) != 0`: scans points spaced
/// geometrically from `a + first` (so that roots just beside `a`, as for a thin wave at large `Λ`,
/// are not stepped over), then bisects the first sign change.
pub fn first_root<F: Fn(f64) -> f64>(
    f: F,
    a: f64,
    b: f64,
    first: f64,
    samples: usize,
) -> Option<f64> {
    let fa = f(a);
    if !fa.is_finite() {
        return None;
    }
    let span = b - a;
    // An empty, reversed or NaN interval has no root in it (and would make the clamp below
    // panic).
    if span.is_nan() || span <= 0.0 || first.is_nan() {
        return None;
    }
    let first = first.clamp(span * 1e-14, span);
    let ratio = (span / first).powf(1.0 / samples as f64);
    let mut lo = a;
    let mut step = first;
    for _ in 0..=samples {
        let hi = (a + step).min(b);
        let fh = f(hi);
        if !fh.is_finite() {
            return None;
        }
        if fh == 0.0 || fh.signum() != fa.signum() {
            return bisect(&f, lo, hi);
        }
        if hi >= b {
            return None;
        }
        lo = hi;
        step *= ratio;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisect_reaches_the_last_digit() {
        let r = bisect(|x| x * x - 2.0, 0.0, 2.0).unwrap();
        assert!((r - std::f64::consts::SQRT_2).abs() <= 2.0 * f64::EPSILON);
        assert!(bisect(|x| x * x + 1.0, 0.0, 2.0).is_none());
    }

    #[test]
    fn first_root_of_an_empty_or_reversed_interval_is_none() {
        // A reversed span once made the clamp of the first step panic (the large-grain exact
        // loop at Λ = 100, W = 1, 10:90, from inside `stripes mixing`).
        assert!(first_root(|x: f64| x - 0.5, 1.0, 0.0, 1e-3, 10).is_none());
        assert!(first_root(|x: f64| x - 0.5, 1.0, 1.0, 1e-3, 10).is_none());
        assert!(first_root(|x: f64| x - 0.5, 0.0, f64::NAN, 1e-3, 10).is_none());
    }

    #[test]
    fn first_root_takes_the_nearest_of_several() {
        // sin has roots at π, 2π, 3π in (0.1, 10]; the first must be π.
        let r = first_root(|x: f64| x.sin(), 0.1, 10.0, 1e-3, 200).unwrap();
        assert!((r - std::f64::consts::PI).abs() < 1e-14);
    }
}
