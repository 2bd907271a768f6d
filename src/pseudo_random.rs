//! Deterministic pseudo-random numbers: a 64-bit linear congruential
//! generator (Knuth's MMIX multiplier and increment), the top 53 bits of its
//! state as a uniform number in [0, 1). The band eigensolver's start block
//! (`blade::band`) and the tests' and benches' random cases draw from it, so
//! every machine sees the same numbers. Not for statistics.

use faer::Mat;

/// The generator; its field is the state (the seed before the first draw).
#[derive(Debug, Clone)]
pub struct Lcg(pub u64);

impl Lcg {
    /// The next number, uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The next number, uniform in [−½, ½).
    pub fn centered(&mut self) -> f64 {
        self.unit() - 0.5
    }

    /// The next number, uniform in [−1, 1).
    pub fn uniform(&mut self) -> f64 {
        self.unit() * 2.0 - 1.0
    }

    /// An r × c matrix of numbers uniform in [−scale, scale), column by column.
    pub fn mat(&mut self, r: usize, c: usize, scale: f64) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| scale * self.uniform())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: the generator's recurrence by hand for the first draw from
    /// seed 0 (the state becomes the increment), and the ranges' bounds.
    #[test]
    fn draws_follow_the_recurrence_and_stay_in_range() {
        let mut r = Lcg(0);
        assert_eq!(
            r.unit(),
            (1442695040888963407u64 >> 11) as f64 / (1u64 << 53) as f64
        );
        let mut r = Lcg(42);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for _ in 0..10_000 {
            let u = r.uniform();
            assert!((-1.0..1.0).contains(&u));
            lo = lo.min(u);
            hi = hi.max(u);
        }
        // ten thousand draws cover the range to within a few thousandths
        assert!(lo < -0.99 && hi > 0.99, "{lo} {hi}");
    }
}
