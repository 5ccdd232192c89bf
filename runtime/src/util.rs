//! Small helpers shared by the optimizer, the CLI, the tests, the embed
//! example and the scaling study: one deterministic random generator, one
//! `median` and one did-you-mean for misspelt names.
//!
//! They live here, in the dynamics runtime, because this is the one crate
//! every user of rbdgen already links: `rbdgen-ddp` and the root crate
//! depend on it, and so do the `embed/` example (a crate that embeds a
//! robot links the runtime and nothing else of ours) and the separate
//! `scaling/` workspace. Putting them in `rbdgen-ddp` would make the embed
//! tests and the scaling study pull in an optimizer they do not use; the
//! helpers are a few dozen dependency-free lines, so the runtime stays small.

/// SplitMix64 (Steele, Lea and Flood 2014): a tiny, fast, deterministic
/// generator, so test states and noise realizations are reproducible from a
/// seed without dependencies. Not for cryptography.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The generator whose state is `seed` (the first output is that of
    /// state `seed + γ`).
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Next uniform in `[0, 1)` (53 random bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Next uniform in the open interval `(0, 1)` (53 random bits, centred
    /// in their cell), safe to take the logarithm of.
    pub fn uniform_open(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Next uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// `n` uniforms in `[lo, hi)`.
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(lo, hi)).collect()
    }
}

/// Standard normal samples from [`SplitMix64`] by the Box–Muller transform
/// (each pair of uniforms gives two samples, the cosine one first).
#[derive(Clone, Debug, PartialEq)]
pub struct Normal {
    rng: SplitMix64,
    spare: Option<f64>,
}

impl Normal {
    /// Seeded; nearby seeds give unrelated streams (the seed is scrambled
    /// before it becomes the generator's state).
    pub fn new(seed: u64) -> Self {
        Normal {
            rng: SplitMix64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03),
            spare: None,
        }
    }

    /// One standard normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.rng.uniform_open(), self.rng.uniform_open());
        let r = (-2.0 * u1.ln()).sqrt();
        let t = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * t.sin());
        r * t.cos()
    }
}

/// The median of `v` (sorted in place, NaNs last by `total_cmp`): the
/// middle entry, or the mean of the two middle ones for an even count;
/// `None` for an empty slice.
pub fn median(v: &mut [f64]) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
    }
}

/// The closest of `options` to `word` by edit distance, if close enough to
/// be a misspelling (at most 2 edits, or a third of the option's length);
/// names longer than 64 characters are never matched.
pub fn did_you_mean<'a>(word: &str, options: &[&'a str]) -> Option<&'a str> {
    options
        .iter()
        .map(|o| (edit_distance(word, o), *o))
        .filter(|(d, o)| *d <= 2.max(o.chars().count() / 3))
        .min()
        .map(|(_, o)| o)
}

/// Levenshtein distance (`usize::MAX` beyond 64 characters: bounded work).
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    if a.len() > 64 || b.len() > 64 {
        return usize::MAX;
    }
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
    }

    #[test]
    fn did_you_mean_finds_close_names_only() {
        let keys = ["name", "link", "point", "axes"];
        assert_eq!(did_you_mean("pont", &keys), Some("point"));
        assert_eq!(did_you_mean("lnk", &keys), Some("link"));
        assert_eq!(did_you_mean("velocity", &keys), None);
        assert_eq!(did_you_mean(&"x".repeat(100), &keys), None);
    }

    #[test]
    fn uniforms_stay_in_their_intervals() {
        let mut r = SplitMix64::new(7);
        for _ in 0..1000 {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            let o = r.uniform_open();
            assert!(o > 0.0 && o < 1.0);
        }
        let mut n = Normal::new(1);
        assert!((0..1000).map(|_| n.sample()).all(f64::is_finite));
    }
}
