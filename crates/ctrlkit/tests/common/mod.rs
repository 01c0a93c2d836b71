//! Helpers shared by the random-case tests of the core: a deterministic generator and the
//! expansion of a polynomial from its roots (each test file includes what it uses).
#![allow(dead_code)]

use ctrlkit::C64;

/// A small deterministic generator (SplitMix64): the cases are the same on every run.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Log-uniform in [lo, hi].
    pub fn log(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + self.next() * (hi.ln() - lo.ln())).exp()
    }
}

/// Descending coefficients of lead·Π (s − p) (real parts: the roots come in conjugate
/// pairs).
pub fn from_roots(roots: &[C64], lead: f64) -> Vec<f64> {
    let mut c = vec![C64::new(lead, 0.0)];
    for &p in roots {
        let mut next = vec![C64::new(0.0, 0.0); c.len() + 1];
        for (i, &a) in c.iter().enumerate() {
            next[i] += a;
            next[i + 1] -= a * p;
        }
        c = next;
    }
    c.iter().map(|z| z.re).collect()
}
