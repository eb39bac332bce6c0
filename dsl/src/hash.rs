//! The hashes that tie a point record to the script that made it.

use std::collections::BTreeMap;

use sha2::{Digest, Sha256};

/// The hash of a script: its text and each module it imported (its path relative to
/// the script's or the library folder, and its text). A record made by another
/// version of either is not reused. 16 hex digits of SHA-256.
pub fn script_hash(script_text: &[u8], modules: &BTreeMap<String, String>) -> String {
    let mut h = Sha256::new();
    h.update(b"runner script v1\0");
    h.update((script_text.len() as u64).to_le_bytes());
    h.update(script_text);
    for (path, digest) in modules {
        h.update(path.as_bytes());
        h.update(b"\0");
        h.update(digest.as_bytes());
        h.update(b"\0");
    }
    hex(&h.finalize()[..8])
}

/// SHA-256 of `bytes` in hex: how a module's text enters [`script_hash`].
pub fn digest(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// `bytes` as lowercase hex digits.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashes_cover_script_and_modules() {
        let mut m = BTreeMap::new();
        let a = script_hash(b"let x = 1;", &m);
        assert_eq!(a, script_hash(b"let x = 1;", &m));
        assert_ne!(a, script_hash(b"let x = 2;", &m));
        m.insert("lib/ot.rhai".to_string(), digest(b"fn f() { 1 }"));
        let b = script_hash(b"let x = 1;", &m);
        assert_ne!(a, b);
        m.insert("lib/ot.rhai".to_string(), digest(b"fn f() { 2 }"));
        assert_ne!(b, script_hash(b"let x = 1;", &m));
        assert_eq!(a.len(), 16);
    }
}
