//! The crate's one pseudo-random generator, for seeded sampling (IK starts, workspace samples,
//! the sampling search) and the tests.

/// SplitMix64: a tiny, fast, well-mixed deterministic generator (no dependency).
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// A generator for stream `index` of `seed`, decorrelated from every other stream.
    pub fn stream(seed: u64, index: u64) -> Self {
        let mut g = Self(seed ^ 0x6A09_E667_F3BC_C909);
        let a = g.next_u64();
        Self(a ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15))
    }
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [a, b).
    #[inline]
    pub fn uniform_in(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// A direction uniform on the unit sphere (z uniform in [−1, 1), azimuth in [0, 2π)).
    pub fn direction(&mut self) -> nalgebra::Vector3<f64> {
        let z = self.uniform_in(-1.0, 1.0);
        let a = self.uniform_in(0.0, 2.0 * std::f64::consts::PI);
        let r = (1.0 - z * z).sqrt();
        nalgebra::Vector3::new(r * a.cos(), r * a.sin(), z)
    }
}
