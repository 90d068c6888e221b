//! Powers with the same bits on every machine.
//!
//! The models' power laws, from which the displacement tables and with them every terrain
//! are computed, must not depend on the platform's `pow` (NumPy's and the C library's may
//! differ in the last bit between CPUs), so they are computed here with the pure-Rust `libm`.

/// `base[i] ^ exponent` for every element, with `libm::pow`.
pub fn power(base: &[f64], exponent: f64) -> Vec<f64> {
    base.iter().map(|&x| libm::pow(x, exponent)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_cases_are_exact() {
        // Squares, square roots of squares and powers of two are representable: pow must hit
        // them exactly.
        assert_eq!(
            power(&[9.0, 0.25, 2.0, 1.0], 0.5),
            [3.0, 0.5, 2f64.sqrt(), 1.0]
        );
        assert_eq!(power(&[2.0, 3.0, -2.0], 10.0), [1024.0, 59049.0, 1024.0]);
        assert_eq!(power(&[0.0, 7.5], 0.0), [1.0, 1.0]);
        assert!(power(&[], 2.0).is_empty());
    }

    #[test]
    fn power_laws_compose() {
        // (x^a)^(1/a) returns x to within a few ulps, for the exponents the models use (2H).
        for a in [0.2, 0.7, 1.3, 1.9] {
            let xs = [1e-6, 0.01, 0.5, 3.0, 1e4];
            let back = power(&power(&xs, a), 1.0 / a);
            for (x, y) in xs.iter().zip(&back) {
                assert!((x - y).abs() <= 1e-14 * x, "{x} ^ {a}: {y}");
            }
        }
        assert!(power(&[-1.0], 0.5)[0].is_nan());
    }
}
