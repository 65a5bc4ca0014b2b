//! The content hash every result records of the files it was made from.

/// FNV-1a 64 of `bytes`, as `fnv1a64:<16 hex digits>`.
pub fn hash_bytes(bytes: &[u8]) -> String {
    format!("fnv1a64:{:016x}", fnv1a64(bytes))
}

/// FNV-1a 64 of `bytes` as a number (seeds derived from labels).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_known_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(hash_bytes(b""), "fnv1a64:cbf29ce484222325");
        assert_eq!(hash_bytes(b"a"), "fnv1a64:af63dc4c8601ec8c");
        assert_eq!(hash_bytes(b"foobar"), "fnv1a64:85944171f73967e8");
    }
}
