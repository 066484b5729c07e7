// SPDX-License-Identifier: MIT OR Apache-2.0
//! The one random source of a tracker: a seeded xoshiro256++ stream, drawn sequentially on the
//! calling thread only, so that the boxes depend on the seed and never on the thread count.

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The seeded stream; the same seed gives the same draws on every platform.
#[derive(Debug, Clone)]
pub struct TrackerRng(Xoshiro256PlusPlus);

impl TrackerRng {
    /// The stream of `seed`.
    pub fn new(seed: u64) -> Self {
        TrackerRng(Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f32 {
        self.0.random::<f32>()
    }

    /// Standard normal draw.
    pub fn normal(&mut self) -> f32 {
        self.0.sample::<f32, _>(StandardNormal)
    }

    /// A point uniformly distributed (by area) in the annulus `r_in < r < r_out`; a disc when
    /// `r_in == 0`. Eq. 3 and 5 of the paper.
    pub fn in_annulus(&mut self, r_in: f32, r_out: f32) -> (f32, f32) {
        let u = self.uniform();
        let r = (r_in * r_in + u * (r_out * r_out - r_in * r_in)).sqrt();
        let t = std::f32::consts::TAU * self.uniform();
        (r * t.cos(), r * t.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_annulus_bounds() {
        let mut a = TrackerRng::new(7);
        let mut b = TrackerRng::new(7);
        for _ in 0..100 {
            assert_eq!(a.normal(), b.normal());
        }
        for _ in 0..1000 {
            let (x, y) = a.in_annulus(8.0, 30.0);
            let r = (x * x + y * y).sqrt();
            assert!((8.0 - 1e-3..=30.0 + 1e-3).contains(&r), "r = {r}");
        }
    }
}
