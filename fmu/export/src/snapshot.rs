//! FMU states (`fmi2GetFMUstate`) and their serialized form.
//!
//! Layout, little-endian:
//! - magic `FMUEXST2`, GUID length (u16) and bytes;
//! - FMI state (u8), time and start time (f64), stop-time flag (u8) and stop time (f64);
//! - number of values (u32) and the values (f64 each);
//! - number of strings (u32), each as length (u32) and UTF-8 bytes;
//! - a flag (u8) for the model state and its postcard encoding (length u32, bytes);
//! - an FNV-1a 64 checksum of all before it.
//!
//! Deserialisation checks every part, so a corrupt or foreign state is an error.

use crate::error::SnapshotError;
use crate::{Model, Values};
use fmi2::rules::CsState;
use std::sync::Arc;

const MAGIC: &[u8; 8] = b"FMUEXST2";

/// The FMI states a snapshot may hold, by their code: never Fatal (fmi2GetFMUstate
/// is not allowed there, so a stored Fatal can only be a forgery), nor the
/// asynchronous states that this kit never enters. New states go at the end, so that
/// a serialized state keeps its meaning.
const STATES: [CsState; 6] = [
    CsState::Instantiated,
    CsState::InitializationMode,
    CsState::StepComplete,
    CsState::Terminated,
    CsState::Error,
    CsState::StepFailed,
];

/// Everything an instance evolves: the FMI state, the times, the values and the
/// model's state. `model` is the model the state was taken with (kept, so that
/// restoring it rebuilds nothing); a deserialized snapshot has none and the
/// instance rebuilds it from the values.
#[derive(Debug)]
pub(crate) struct Snapshot<M: Model> {
    pub state: CsState,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub values: Values,
    pub model: Option<Arc<M>>,
    pub model_state: Option<M::State>,
}

impl<M: Model> Snapshot<M> {
    /// An instance just instantiated (or reset): every variable at its start value,
    /// no model built yet.
    pub fn instantiated() -> Snapshot<M> {
        Snapshot {
            state: CsState::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            values: Values::start(M::VARIABLES),
            model: None,
            model_state: None,
        }
    }
}

impl<M: Model> Clone for Snapshot<M> {
    fn clone(&self) -> Self {
        Snapshot {
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            values: self.values.clone(),
            model: self.model.clone(),
            model_state: self.model_state.clone(),
        }
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn state_code(s: CsState) -> u8 {
    STATES.iter().position(|&x| x == s).unwrap_or(STATES.len()) as u8
}

impl<M: Model> Snapshot<M> {
    pub fn serialize(&self, guid: &str) -> Result<Vec<u8>, SnapshotError> {
        let values = self.values.numbers();
        let mut b = Vec::with_capacity(64 + guid.len() + 8 * values.len());
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&(guid.len() as u16).to_le_bytes());
        b.extend_from_slice(guid.as_bytes());
        b.push(state_code(self.state));
        b.extend_from_slice(&self.time.to_le_bytes());
        b.extend_from_slice(&self.start_time.to_le_bytes());
        b.push(self.stop_time.is_some() as u8);
        b.extend_from_slice(&self.stop_time.unwrap_or(0.0).to_le_bytes());
        b.extend_from_slice(&(values.len() as u32).to_le_bytes());
        for v in values {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let strings = self.values.strings();
        b.extend_from_slice(&(strings.len() as u32).to_le_bytes());
        for s in strings {
            b.extend_from_slice(&(s.len() as u32).to_le_bytes());
            b.extend_from_slice(s.as_bytes());
        }
        match &self.model_state {
            None => b.push(0),
            Some(s) => {
                let encoded = postcard::to_allocvec(s).map_err(|e| {
                    SnapshotError::Inconsistent(format!("the model state cannot be encoded: {e}"))
                })?;
                b.push(1);
                b.extend_from_slice(&(encoded.len() as u32).to_le_bytes());
                b.extend_from_slice(&encoded);
            }
        }
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        Ok(b)
    }

    pub fn deserialize(bytes: &[u8], guid: &str, n_values: usize) -> Result<Self, SnapshotError> {
        let corrupt = |what: &str| SnapshotError::Corrupt {
            len: bytes.len(),
            what: what.to_string(),
        };
        if bytes.len() < MAGIC.len() + 8 || &bytes[..8] != MAGIC {
            return Err(corrupt(
                "it does not start with this exporter's magic number",
            ));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err(corrupt("checksum mismatch"));
        }
        let truncated = || corrupt("truncated");
        let mut r = Reader { b: body, at: 8 };
        let glen = r.u16().ok_or_else(truncated)?;
        let g = r.take(glen as usize).ok_or_else(truncated)?;
        if g != guid.as_bytes() {
            return Err(SnapshotError::ForeignGuid {
                theirs: String::from_utf8_lossy(g).into_owned(),
                ours: guid.to_string(),
            });
        }
        let state = r
            .u8()
            .and_then(|c| STATES.get(c as usize).copied())
            .ok_or_else(|| corrupt("unknown FMI state"))?;
        let time = r.f64().ok_or_else(truncated)?;
        let start_time = r.f64().ok_or_else(truncated)?;
        let has_stop = r.u8().ok_or_else(truncated)?;
        let stop = r.f64().ok_or_else(truncated)?;
        let n = r.u32().ok_or_else(truncated)? as usize;
        if n != n_values {
            return Err(corrupt(&format!("{n} values, this FMU has {n_values}")));
        }
        let numbers = (0..n)
            .map(|_| r.f64().ok_or_else(truncated))
            .collect::<Result<Vec<_>, _>>()?;
        let ns = r.u32().ok_or_else(truncated)? as usize;
        if ns != n_values {
            return Err(corrupt(&format!("{ns} strings, this FMU has {n_values}")));
        }
        let strings = (0..ns)
            .map(|_| {
                let len = r.u32().ok_or_else(truncated)? as usize;
                let s = r.take(len).ok_or_else(truncated)?;
                String::from_utf8(s.to_vec()).map_err(|_| corrupt("a string is not UTF-8"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let model_state = match r.u8().ok_or_else(truncated)? {
            0 => None,
            1 => {
                let len = r.u32().ok_or_else(truncated)? as usize;
                let s = r.take(len).ok_or_else(truncated)?;
                Some(
                    postcard::from_bytes(s)
                        .map_err(|e| corrupt(&format!("the model state does not decode: {e}")))?,
                )
            }
            _ => return Err(corrupt("bad model-state flag")),
        };
        if r.at != body.len() {
            return Err(corrupt("trailing bytes"));
        }
        Ok(Snapshot {
            state,
            time,
            start_time,
            stop_time: (has_stop != 0).then_some(stop),
            values: Values::from_parts(numbers, strings),
            model: None,
            model_state,
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let s = self.b.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        self.take(N).and_then(|s| s.try_into().ok())
    }
    fn u8(&mut self) -> Option<u8> {
        self.array::<1>().map(|[b]| b)
    }
    fn u16(&mut self) -> Option<u16> {
        self.array().map(u16::from_le_bytes)
    }
    fn u32(&mut self) -> Option<u32> {
        self.array().map(u32::from_le_bytes)
    }
    fn f64(&mut self) -> Option<f64> {
        self.array().map(f64::from_le_bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::Delay;

    fn sample() -> Snapshot<Delay> {
        let mut values = Values::start(crate::tests::DELAY_TABLE);
        values[crate::tests::U] = 1.0;
        values.set_string(crate::tests::LABEL, "ü label");
        Snapshot {
            state: CsState::StepComplete,
            time: 1.25,
            start_time: 0.0,
            stop_time: Some(10.0),
            values,
            model: None,
            model_state: Some(crate::tests::DelayState {
                line: vec![1.0, -2.5, f64::NAN, 1e300].into(),
                mode: crate::tests::Mode::Tracking,
            }),
        }
    }

    fn bits(values: &[f64]) -> Vec<u64> {
        values.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn round_trip_is_bit_identical() {
        let s = sample();
        let n = crate::tests::DELAY_TABLE.len();
        let b = s.serialize("{g}").unwrap();
        let back = Snapshot::<Delay>::deserialize(&b, "{g}", n).unwrap();
        // Every field comes back as `sample` wrote it, bit for bit (a field that both
        // directions skipped would pass a re-serialisation check, not this one).
        assert_eq!(back.state, CsState::StepComplete);
        assert_eq!(back.time.to_bits(), 1.25f64.to_bits());
        assert_eq!(back.start_time.to_bits(), 0.0f64.to_bits());
        assert_eq!(back.stop_time.map(f64::to_bits), Some(10.0f64.to_bits()));
        // The values: u as set, the parameters' start values, and the NaN that the
        // outputs start with (Values::start), all in the same bits.
        assert_eq!(back.values[crate::tests::U], 1.0);
        assert_eq!(back.values.get::<i32>(crate::tests::N), 3);
        assert!(back.values[crate::tests::Y].is_nan());
        assert_eq!(bits(back.values.numbers()), bits(s.values.numbers()));
        assert_eq!(back.values.string(crate::tests::LABEL), "ü label");
        assert_eq!(back.values.strings(), s.values.strings());
        // The model state: the delay line (a NaN and 1e300 included) and the mode.
        let state = back.model_state.as_ref().expect("a model state");
        let line: Vec<f64> = state.line.iter().copied().collect();
        assert_eq!(bits(&line), bits(&[1.0, -2.5, f64::NAN, 1e300]));
        assert_eq!(state.mode, crate::tests::Mode::Tracking);
        // A deserialized snapshot carries no model: the instance rebuilds it.
        assert!(back.model.is_none());
        // And it writes the same bytes again.
        assert_eq!(back.serialize("{g}").unwrap(), b);
    }

    #[test]
    fn every_corruption_is_an_error() {
        let n = crate::tests::DELAY_TABLE.len();
        let b = sample().serialize("{g}").unwrap();
        // Flip each byte in turn: each must be caught (magic, checksum or fields).
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x5a;
            assert!(
                Snapshot::<Delay>::deserialize(&c, "{g}", n).is_err(),
                "byte {i}"
            );
        }
        for len in 0..b.len() {
            assert!(
                Snapshot::<Delay>::deserialize(&b[..len], "{g}", n).is_err(),
                "truncated at {len}"
            );
        }
        let e = Snapshot::<Delay>::deserialize(&b, "{other}", n).unwrap_err();
        assert!(e.to_string().contains("GUID {g}"), "{e}");
    }
}
