//! What a sweep keeps of each point: its [`PointRecord`] (index, id, values, outcome,
//! wall time), and the hashes that tie records to points. Where records are kept on
//! disk is `journal`; how a sweep holds them in memory, `rows`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

/// How one sweep point ended: what the function returned, or why it failed, and how
/// long it took. A worker process answers its supervisor with one of these.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub ok: bool,
    /// What the function returned (ok points).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<Value>,
    /// Why the point failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Wall time of the point (records and `timing.json` are the only places of
    /// timings: `summary.json` and the CSV files are the same on every run).
    pub seconds: f64,
}

impl Outcome {
    pub fn new(outcome: Result<Value, String>, seconds: f64) -> Outcome {
        Outcome {
            ok: outcome.is_ok(),
            error: outcome.as_ref().err().cloned(),
            result: outcome.ok(),
            seconds,
        }
    }
}

/// The record of one sweep point, as a journal line holds it. The sweep's name and
/// the script hash are in the journal's header, once for all its records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    pub index: usize,
    /// A hash of the point's values ([`point_id`]): the same point has the same id in
    /// every run.
    pub id: String,
    pub point: Value,
    pub ok: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    pub seconds: f64,
}

impl PointRecord {
    /// The record of point `index` whose values are `point`.
    pub fn new(index: usize, point: Value, outcome: Outcome) -> PointRecord {
        PointRecord {
            index,
            id: point_id(&point),
            point,
            ok: outcome.ok,
            result: outcome.result,
            error: outcome.error,
            seconds: outcome.seconds,
        }
    }

    /// The record's outcome (its values and index left behind).
    pub fn into_outcome(self) -> Outcome {
        Outcome {
            ok: self.ok,
            result: self.result,
            error: self.error,
            seconds: self.seconds,
        }
    }
}

/// The first 12 hex digits of the SHA-256 of `text`.
fn short_hash(hash: Sha256) -> String {
    crate::hash::hex(&hash.finalize()[..6])
}

/// The id of a point: the short SHA-256 of its JSON text (map keys sorted, so equal
/// points have equal text).
pub fn point_id(point: &Value) -> String {
    short_hash(Sha256::new_with_prefix(
        serde_json::to_string(point).unwrap_or_default(),
    ))
}

/// A hash of a sweep's whole point list (the JSON text of the list), fed point by
/// point: a worker process checks that it made the same points as its supervisor.
pub struct PointsHash {
    hash: Sha256,
    points: usize,
}

impl Default for PointsHash {
    fn default() -> Self {
        PointsHash {
            hash: Sha256::new_with_prefix(b"["),
            points: 0,
        }
    }
}

impl PointsHash {
    /// Feeds the next point.
    pub fn push(&mut self, point: &Value) {
        if self.points > 0 {
            self.hash.update(b",");
        }
        self.hash
            .update(serde_json::to_string(point).unwrap_or_default());
        self.points += 1;
    }

    pub fn finish(mut self) -> String {
        self.hash.update(b"]");
        short_hash(self.hash)
    }
}

/// The [`PointsHash`] of `points`.
pub fn points_hash(points: &[Value]) -> String {
    let mut hash = PointsHash::default();
    points.iter().for_each(|p| hash.push(p));
    hash.finish()
}

/// Whether `name` may name a sweep or a file: letters, digits, `_`, `-` and `.`, not
/// starting with `.`, so it makes a file name everywhere.
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// The folder of the records of sweep `name` in the results folder `results`.
pub fn sweep_dir(results: &Path, name: &str) -> PathBuf {
    results.join("sweeps").join(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn ids_depend_on_values_only() {
        let a = json!({"x": 1.0, "gear": 3});
        let b = json!({"gear": 3, "x": 1.0});
        assert_eq!(point_id(&a), point_id(&b));
        assert_ne!(point_id(&a), point_id(&json!({"x": 2.0, "gear": 3})));
        assert_eq!(point_id(&a).len(), 12);
        assert_ne!(
            points_hash(std::slice::from_ref(&a)),
            points_hash(&[a.clone(), a.clone()])
        );
        // Fed point by point, the hash is that of the list's text.
        for list in [vec![], vec![a.clone(), json!({"n": "x"})]] {
            let text = serde_json::to_string(&list).unwrap();
            assert_eq!(
                points_hash(&list),
                short_hash(Sha256::new_with_prefix(text))
            );
        }
    }
}
