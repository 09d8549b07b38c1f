//! Reproducible Gaussian measurement noise (xorshift64* and Box-Muller): a seed gives the same
//! sequence on every run, so a noisy test is still deterministic. Not for cryptography.

/// A seeded normal-distribution generator.
#[derive(Clone, Debug)]
pub struct GaussianNoise {
    state: u64,
    spare: Option<f64>,
}

impl GaussianNoise {
    /// A generator from `seed` (0 is replaced by a fixed non-zero constant).
    pub fn new(seed: u64) -> GaussianNoise {
        GaussianNoise { state: if seed == 0 { 0x9E37_79B9_7F4A_7C15 } else { seed }, spare: None }
    }

    fn next_u64(&mut self) -> u64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// One sample of N(0, sigma²).
    pub fn sample(&mut self, sigma: f64) -> f64 {
        if let Some(z) = self.spare.take() {
            return z * sigma;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * a.sin());
        r * a.cos() * sigma
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_deviation_match_sigma() {
        let mut g = GaussianNoise::new(7);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| g.sample(0.5)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((var.sqrt() - 0.5).abs() < 0.02, "sd {}", var.sqrt());
    }

    #[test]
    fn same_seed_same_sequence() {
        let (mut a, mut b) = (GaussianNoise::new(3), GaussianNoise::new(3));
        for _ in 0..10 {
            assert_eq!(a.sample(1.0), b.sample(1.0));
        }
    }
}
