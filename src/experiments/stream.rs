//! Per-trial random streams: results independent of thread count and scheduling.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The random stream of one trial: ChaCha8 seeded from `seed`, on stream
/// `configuration << 48 | level << 32 | trial`.
///
/// # Method
/// `seed_from_u64` expands the seed to a ChaCha key; `set_stream` selects one of 2^64
/// independent streams of that key. Each (configuration, level, trial) owns one, so a
/// trial's draws do not depend on which thread runs it, and a run with fewer trials is a
/// prefix of a run with more.
///
/// # Degenerate cases
/// Requires `configuration < 2^16`, `level < 2^16`, `trial < 2^32`; the spec limits are
/// far below.
pub fn trial_rng(seed: u64, configuration: usize, level: usize, trial: usize) -> ChaCha8Rng {
    debug_assert!(configuration < 1 << 16 && level < 1 << 16 && (trial as u64) < 1 << 32);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream((configuration as u64) << 48 | (level as u64) << 32 | trial as u64);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_differ_per_trial_and_repeat_per_seed() {
        let draw = |c, l, t| trial_rng(9, c, l, t).random::<u64>();
        assert_eq!(draw(1, 2, 3), draw(1, 2, 3));
        let distinct: std::collections::BTreeSet<u64> =
            [draw(0, 0, 0), draw(1, 0, 0), draw(0, 1, 0), draw(0, 0, 1)].into();
        assert_eq!(distinct.len(), 4);
        assert_ne!(
            trial_rng(9, 0, 0, 0).random::<u64>(),
            trial_rng(10, 0, 0, 0).random::<u64>()
        );
    }
}
