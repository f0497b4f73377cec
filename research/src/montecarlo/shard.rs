//! `--shard K/N`: shard K of N (1-based) runs the cases `i` with `i mod N = K - 1`
//! (round robin, not contiguous blocks: every shard gets the same mix of scenarios,
//! frames and noise levels, and about the same run time, whatever the case count).

use std::fmt;
use std::str::FromStr;

/// One share of a campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1 ..= `count`.
    pub index: u64,
    /// Number of shards, at least 1.
    pub count: u64,
}

impl Shard {
    /// The whole campaign, `1/1`.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Does case `i` (0-based) belong to this shard?
    pub fn contains(&self, i: u64) -> bool {
        i % self.count == self.index - 1
    }

    /// The case indices of this shard among `0..n`.
    pub fn cases(&self, n: u64) -> impl Iterator<Item = u64> + '_ {
        (self.index - 1..n).step_by(self.count as usize)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why a `--shard` was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("bad shard {text:?}: {why} (expected K/N with 1 <= K <= N, e.g. 2/8)")]
pub struct ShardError {
    /// The argument.
    pub text: String,
    /// What is wrong.
    pub why: &'static str,
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(text: &str) -> Result<Shard, ShardError> {
        let bad = |why| ShardError {
            text: text.to_string(),
            why,
        };
        let (k, n) = text.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let k: u64 = k.trim().parse().map_err(|_| bad("K is not a number"))?;
        let n: u64 = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        if n == 0 {
            return Err(bad("N is 0"));
        }
        if k == 0 {
            return Err(bad("K is 0 (shards count from 1)"));
        }
        if k > n {
            return Err(bad("K is larger than N"));
        }
        Ok(Shard { index: k, count: n })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_robin_partition() {
        let shards: Vec<Shard> = (1..=3).map(|k| Shard { index: k, count: 3 }).collect();
        for i in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.contains(i)).count(), 1);
        }
        assert_eq!(shards[1].cases(8).collect::<Vec<_>>(), vec![1, 4, 7]);
        assert_eq!(Shard::WHOLE.cases(3).count(), 3);
    }
}
