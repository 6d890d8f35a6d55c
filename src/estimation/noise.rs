//! Sampling of zero-mean Gaussian noise in two dimensions, for simulators and tests.

use nalgebra::{Matrix2, Vector2};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Lower-triangular square root $L$ of a symmetric positive semi-definite 2×2 matrix,
/// $LL^\top = \Sigma$ (a Cholesky factor that tolerates a zero pivot).
pub(crate) fn sqrt_psd2(cov: &Matrix2<f64>) -> Matrix2<f64> {
    let l11 = cov.m11.max(0.0).sqrt();
    let l21 = if l11 > 0.0 { cov.m21 / l11 } else { 0.0 };
    let l22 = (cov.m22 - l21 * l21).max(0.0).sqrt();
    Matrix2::new(l11, 0.0, l21, l22)
}

/// Draws $n \sim \mathcal N(0, \Sigma)$ given the square root $L$ of $\Sigma$.
pub(crate) fn sample_with_sqrt<R: Rng + ?Sized>(sqrt: &Matrix2<f64>, rng: &mut R) -> Vector2<f64> {
    let e = Vector2::new(StandardNormal.sample(rng), StandardNormal.sample(rng));
    sqrt * e
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn square_root_reproduces_the_matrix() {
        for cov in [
            Matrix2::new(2.0, 0.3, 0.3, 0.5),
            Matrix2::new(1.0, 1.0, 1.0, 1.0),
            Matrix2::new(0.0, 0.0, 0.0, 3.0),
        ] {
            let l = sqrt_psd2(&cov);
            assert!((l * l.transpose() - cov).amax() < 1e-12);
        }
    }

    #[test]
    fn sample_covariance_matches() {
        let cov = Matrix2::new(2.0, 0.6, 0.6, 0.5);
        let l = sqrt_psd2(&cov);
        let mut rng = StdRng::seed_from_u64(7);
        let n = 200_000;
        let mut acc = Matrix2::zeros();
        for _ in 0..n {
            let s = sample_with_sqrt(&l, &mut rng);
            acc += s * s.transpose();
        }
        acc /= f64::from(n);
        // Standard error of each entry is about sqrt(2/n)·scale ≈ 0.006.
        assert!((acc - cov).amax() < 0.03, "{acc}");
    }
}
