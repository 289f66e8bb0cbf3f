//! Symmetric Gauss rules on the reference triangle, as barycentric points and weights that sum
//! to one (multiply by the triangle's area).

/// A rule: barycentric coordinates `(λ0, λ1, λ2)` and weights summing to one.
#[derive(Clone, Copy, Debug)]
pub struct TriangleRule {
    pub points: &'static [[f64; 3]],
    pub weights: &'static [f64],
}

impl TriangleRule {
    /// Exact for polynomials of degree 2.
    pub const DEGREE_2: TriangleRule = TriangleRule {
        points: &[
            [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0],
            [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
            [1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
        ],
        weights: &[1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    };

    /// Exact for polynomials of degree 4 (Dunavant's six points).
    pub const DEGREE_4: TriangleRule = TriangleRule {
        points: &[
            [
                0.108_103_018_168_070,
                0.445_948_490_915_965,
                0.445_948_490_915_965,
            ],
            [
                0.445_948_490_915_965,
                0.108_103_018_168_070,
                0.445_948_490_915_965,
            ],
            [
                0.445_948_490_915_965,
                0.445_948_490_915_965,
                0.108_103_018_168_070,
            ],
            [
                0.816_847_572_980_459,
                0.091_576_213_509_771,
                0.091_576_213_509_771,
            ],
            [
                0.091_576_213_509_771,
                0.816_847_572_980_459,
                0.091_576_213_509_771,
            ],
            [
                0.091_576_213_509_771,
                0.091_576_213_509_771,
                0.816_847_572_980_459,
            ],
        ],
        weights: &[
            0.223_381_589_678_011,
            0.223_381_589_678_011,
            0.223_381_589_678_011,
            0.109_951_743_655_322,
            0.109_951_743_655_322,
            0.109_951_743_655_322,
        ],
    };

    /// Exact for polynomials of degree 5 (Radon's seven points).
    pub const DEGREE_5: TriangleRule = TriangleRule {
        points: &[
            [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
            [
                0.059_715_871_789_770,
                0.470_142_064_105_115,
                0.470_142_064_105_115,
            ],
            [
                0.470_142_064_105_115,
                0.059_715_871_789_770,
                0.470_142_064_105_115,
            ],
            [
                0.470_142_064_105_115,
                0.470_142_064_105_115,
                0.059_715_871_789_770,
            ],
            [
                0.797_426_985_353_087,
                0.101_286_507_323_456,
                0.101_286_507_323_456,
            ],
            [
                0.101_286_507_323_456,
                0.797_426_985_353_087,
                0.101_286_507_323_456,
            ],
            [
                0.101_286_507_323_456,
                0.101_286_507_323_456,
                0.797_426_985_353_087,
            ],
        ],
        weights: &[
            0.225,
            0.132_394_152_788_506,
            0.132_394_152_788_506,
            0.132_394_152_788_506,
            0.125_939_180_544_827,
            0.125_939_180_544_827,
            0.125_939_180_544_827,
        ],
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ λ0^a λ1^b λ2^c over the triangle / area = 2 a! b! c! / (a+b+c+2)!.
    fn exact(a: u32, b: u32, c: u32) -> f64 {
        let f = |n: u32| (1..=n).map(f64::from).product::<f64>();
        2.0 * f(a) * f(b) * f(c) / f(a + b + c + 2)
    }

    fn integrate(rule: TriangleRule, a: u32, b: u32, c: u32) -> f64 {
        rule.points
            .iter()
            .zip(rule.weights)
            .map(|(p, w)| w * p[0].powi(a as i32) * p[1].powi(b as i32) * p[2].powi(c as i32))
            .sum()
    }

    #[test]
    fn rules_integrate_monomials_of_their_degree_exactly() {
        for (rule, degree) in [
            (TriangleRule::DEGREE_2, 2),
            (TriangleRule::DEGREE_4, 4),
            (TriangleRule::DEGREE_5, 5),
        ] {
            for a in 0..=degree {
                for b in 0..=degree - a {
                    let c = degree - a - b;
                    let err = (integrate(rule, a, b, c) - exact(a, b, c)).abs();
                    // The tabulated points carry 15 digits.
                    assert!(err < 1e-13, "degree {degree}: λ^({a},{b},{c}) off by {err}");
                }
            }
        }
    }
}
