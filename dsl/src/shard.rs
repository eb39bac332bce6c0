//! Sweeps beyond one machine. A run can be one shard of N (`runner run --shard K/N`,
//! or the index of a Slurm or Kubernetes array job). It can resume the point records
//! an earlier run left. A merge reruns the script over the records of every shard.
//! All three meet in one question at each sweep. Which points already have a record
//! that this script would have written? Which does this run compute?
//!
//! - Point index i of every sweep belongs to shard i mod N (a stable partition; shard
//!   sizes differ by at most one point).
//! - A record is reused when its sweep name, index, point id and script hash match
//!   (the script hash covers the script's text and every module it imported:
//!   [`crate::hash`]).
//! - A sweep is complete when every point has such a record; a complete sweep returns
//!   all its rows and the script goes on. At the first incomplete sweep a shard stops
//!   the script after computing its part (a [`Stop`]); `runner merge` runs the rest.
//!
//! This module names a shard; `plan` decides which points a sweep computes, `manifest`
//! describes a results folder for the merge, and `merge` joins test shards.

use std::fmt;

use serde::{Deserialize, Serialize};

/// A shard that cannot be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("the shard count N must be at least 1")]
    NoCount,
    #[error("the shard index {index} is not below the count {count}")]
    IndexPastCount { index: usize, count: usize },
    /// `--shard` as given: `why` it is not K/N.
    #[error(
        "--shard {text}: {why}; it is K/N with 0 <= K < N (K counts from 0), such as 0/3, 1/3, 2/3"
    )]
    Unreadable { text: String, why: String },
}

/// Shard `index` of `count` (0 <= index < count).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// `K/N`, K counting from 0.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let bad = |why: String| ShardError::Unreadable {
            text: text.to_string(),
            why,
        };
        let (k, n) = text.split_once('/').ok_or_else(|| bad("no '/'".into()))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number".into()))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number".into()))?;
        Shard::new(k, n).map_err(|e| bad(e.to_string()))
    }

    pub fn new(index: usize, count: usize) -> Result<Shard, ShardError> {
        if count == 0 {
            return Err(ShardError::NoCount);
        }
        if index >= count {
            return Err(ShardError::IndexPastCount { index, count });
        }
        Ok(Shard { index, count })
    }

    /// Item `i` of a sorted list (a sweep point, a scenario file) is this shard's.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Where a run's shard came from, for its output and manifest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Assigned {
    pub shard: Shard,
    /// `--shard 1/3`, or the environment variables read.
    pub source: String,
}

/// A run stopped at an incomplete sweep (a shard's part done).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stop {
    pub sweep: String,
    /// Points with a record.
    pub points: usize,
    /// Points in the sweep.
    pub of: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        let s = Shard::parse("1/3").unwrap();
        assert_eq!(s, Shard { index: 1, count: 3 });
        assert_eq!(s.to_string(), "1/3");
        let mine: Vec<usize> = (0..10).filter(|&i| s.owns(i)).collect();
        assert_eq!(mine, [1, 4, 7]);
        // Every index in exactly one shard; sizes differ by at most one.
        let sizes: Vec<usize> = (0..3)
            .map(|k| {
                (0..80)
                    .filter(|&i| Shard { index: k, count: 3 }.owns(i))
                    .count()
            })
            .collect();
        assert_eq!(sizes, [27, 27, 26]);
        for bad in ["3/3", "1", "-1/3", "a/3", "0/0", "1/x"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(
                e.contains("K/N") && e.contains("counts from 0"),
                "{bad}: {e}"
            );
        }
    }
}
