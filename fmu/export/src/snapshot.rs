//! FMU states (`fmi2GetFMUstate`) and their serialized form.
//!
//! Layout, little-endian: magic `FMUEXST1`, GUID length (u16) and bytes, FMI state
//! (u8), time, start time (f64), stop-time flag (u8) and stop time (f64), number of
//! values (u32), the values (f64 each), then an FNV-1a 64 checksum of all before it.
//! Deserialisation checks every part, so a corrupt or foreign state is an error.

use crate::instance::State;

const MAGIC: &[u8; 8] = b"FMUEXST1";

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Snapshot {
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub values: Vec<f64>,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl Snapshot {
    pub fn serialize(&self, guid: &str) -> Vec<u8> {
        let mut b = Vec::with_capacity(64 + guid.len() + 8 * self.values.len());
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&(guid.len() as u16).to_le_bytes());
        b.extend_from_slice(guid.as_bytes());
        b.push(self.state as u8);
        b.extend_from_slice(&self.time.to_le_bytes());
        b.extend_from_slice(&self.start_time.to_le_bytes());
        b.push(self.stop_time.is_some() as u8);
        b.extend_from_slice(&self.stop_time.unwrap_or(0.0).to_le_bytes());
        b.extend_from_slice(&(self.values.len() as u32).to_le_bytes());
        for v in &self.values {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    pub fn deserialize(bytes: &[u8], guid: &str, n_values: usize) -> Result<Snapshot, String> {
        let corrupt = |what: &str| {
            format!(
                "corrupt serialized FMU state ({} bytes): {what}",
                bytes.len()
            )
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
        let mut r = Reader { b: body, at: 8 };
        let glen = u16::from_le_bytes(
            r.take(2)
                .ok_or_else(|| corrupt("truncated"))?
                .try_into()
                .unwrap(),
        );
        let g = r.take(glen as usize).ok_or_else(|| corrupt("truncated"))?;
        if g != guid.as_bytes() {
            return Err(format!(
                "serialized FMU state belongs to the FMU with GUID {}, not {guid}",
                String::from_utf8_lossy(g)
            ));
        }
        let state = r
            .u8()
            .and_then(State::from_code)
            .ok_or_else(|| corrupt("unknown FMI state"))?;
        let time = r.f64().ok_or_else(|| corrupt("truncated"))?;
        let start_time = r.f64().ok_or_else(|| corrupt("truncated"))?;
        let has_stop = r.u8().ok_or_else(|| corrupt("truncated"))?;
        let stop = r.f64().ok_or_else(|| corrupt("truncated"))?;
        let n = u32::from_le_bytes(
            r.take(4)
                .ok_or_else(|| corrupt("truncated"))?
                .try_into()
                .unwrap(),
        ) as usize;
        if n != n_values {
            return Err(corrupt(&format!("{n} values, this FMU has {n_values}")));
        }
        let values = (0..n)
            .map(|_| r.f64().ok_or_else(|| corrupt("truncated")))
            .collect::<Result<Vec<_>, _>>()?;
        if r.at != body.len() {
            return Err(corrupt("trailing bytes"));
        }
        Ok(Snapshot {
            state,
            time,
            start_time,
            stop_time: (has_stop != 0).then_some(stop),
            values,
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
    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|s| s[0])
    }
    fn f64(&mut self) -> Option<f64> {
        self.take(8)
            .map(|s| f64::from_le_bytes(s.try_into().unwrap()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot {
        Snapshot {
            state: State::StepComplete,
            time: 1.25,
            start_time: 0.0,
            stop_time: Some(10.0),
            values: vec![1.0, -2.5, f64::NAN, 1e300],
        }
    }

    #[test]
    fn round_trip_is_bit_identical() {
        let s = sample();
        let b = s.serialize("{g}");
        let back = Snapshot::deserialize(&b, "{g}", 4).unwrap();
        assert_eq!(back.serialize("{g}"), b);
    }

    #[test]
    fn every_corruption_is_an_error() {
        let b = sample().serialize("{g}");
        // Flip each byte in turn: each must be caught (magic, checksum or fields).
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x5a;
            assert!(Snapshot::deserialize(&c, "{g}", 4).is_err(), "byte {i}");
        }
        for n in 0..b.len() {
            assert!(
                Snapshot::deserialize(&b[..n], "{g}", 4).is_err(),
                "truncated at {n}"
            );
        }
        let e = Snapshot::deserialize(&b, "{other}", 4).unwrap_err();
        assert!(e.contains("GUID {g}"), "{e}");
    }
}
