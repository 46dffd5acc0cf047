//! A batch split across processes or machines: `garvey batch --shard I/N` runs shard I of
//! N, and `garvey batch --merge` puts the shards' JSON back together
//! ([`crate::batch_report::merge`]).
//!
//! Shard I of N holds the seeds at positions I-1, I-1+N, I-1+2N, ... of the suite's seed
//! list (after `--limit`), so every seed is in exactly one shard whatever N is, and
//! neighbouring seeds, whose worlds differ as much as any, spread over all shards alike.
//! The assignment depends only on the list and N, never on the machine or on timing.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// One shard of a batch: `index` of `count`, counted from 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, 1..=count.
    pub index: usize,
    /// How many shards the batch is split into.
    pub count: usize,
}

/// Why a `--shard` value was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not of the form I/N.
    #[error("`{0}` is not a shard: write I/N, e.g. 1/4 for the first of four shards")]
    Malformed(String),
    /// Shards count from 1.
    #[error("shard `{0}`: shards count from 1, so the first of N is 1/N")]
    Zero(String),
    /// N is 0.
    #[error("shard `{0}`: a batch is split into at least 1 shard")]
    NoShards(String),
    /// I is past N.
    #[error("shard `{given}`: there is no shard {index} of {count}; I goes from 1 to {count}")]
    PastLast {
        /// The text given.
        given: String,
        /// I.
        index: usize,
        /// N.
        count: usize,
    },
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let malformed = || ShardError::Malformed(s.to_string());
        let (i, n) = s.trim().split_once('/').ok_or_else(malformed)?;
        let parse = |t: &str| t.trim().parse::<usize>().map_err(|_| malformed());
        let (index, count) = (parse(i)?, parse(n)?);
        if count == 0 {
            return Err(ShardError::NoShards(s.to_string()));
        }
        if index == 0 {
            return Err(ShardError::Zero(s.to_string()));
        }
        if index > count {
            return Err(ShardError::PastLast {
                given: s.to_string(),
                index,
                count,
            });
        }
        Ok(Self { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// This shard's seeds, in the order of `seeds`.
    pub fn seeds(&self, seeds: &[u64]) -> Vec<u64> {
        seeds
            .iter()
            .enumerate()
            .filter(|(k, _)| k % self.count == self.index - 1)
            .map(|(_, &s)| s)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_bad_ones_say_why() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
        assert_eq!("1/1".parse::<Shard>().unwrap().to_string(), "1/1");
        for (text, says) in [
            ("0/4", "count from 1"),
            ("5/4", "no shard 5 of 4"),
            ("1/0", "at least 1 shard"),
            ("3", "write I/N"),
            ("a/4", "write I/N"),
            ("-1/4", "write I/N"),
            ("1/4/2", "write I/N"),
            ("", "write I/N"),
        ] {
            let e = text.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(says), "{text}: {e}");
        }
    }

    #[test]
    fn every_seed_is_in_exactly_one_shard() {
        let seeds: Vec<u64> = (11..=20).collect();
        let shard = |index| Shard { index, count: 3 }.seeds(&seeds);
        assert_eq!(shard(1), vec![11, 14, 17, 20]);
        assert_eq!(shard(2), vec![12, 15, 18]);
        assert_eq!(shard(3), vec![13, 16, 19]);
        let mut all: Vec<u64> = (1..=3).flat_map(shard).collect();
        all.sort();
        assert_eq!(all, seeds);
        // More shards than seeds: the last ones are empty.
        assert!(Shard { index: 4, count: 4 }.seeds(&[1, 2]).is_empty());
    }
}
