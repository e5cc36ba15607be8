//! Checks the length prefixes of a record's strings against the record's own
//! length before the mcap crate parses it. The crate reserves a string's
//! declared length before reading it (binrw's `reserve_exact`), so one
//! corrupt length in a 100-byte record asks for up to 4 GiB: cargo fuzz's
//! recording target died of it. A record whose strings do not fit in it is
//! corrupt, and is reported as such without allocating anything.

use mcap::records::op;

/// A field of a record's fixed layout, up to its last string.
#[derive(Clone, Copy)]
enum Field {
    /// A fixed-size integer of this many bytes.
    Fixed(usize),
    /// A u32 byte length and that many bytes of UTF-8.
    Str,
    /// A u32 byte length and that many bytes of (string, string) pairs.
    StrMap,
    /// A u32 byte length and that many bytes of fixed-size pairs.
    IntMap,
}

use Field::{Fixed, IntMap, Str, StrMap};

/// The fields of each record type with strings, as the MCAP specification
/// lays them out; what follows the last string is not checked here.
fn layout(opcode: u8) -> &'static [Field] {
    match opcode {
        op::HEADER => &[Str, Str],
        op::SCHEMA => &[Fixed(2), Str, Str],
        op::CHANNEL => &[Fixed(2), Fixed(2), Str, Str, StrMap],
        op::CHUNK => &[Fixed(8), Fixed(8), Fixed(8), Fixed(4), Str],
        op::CHUNK_INDEX => &[
            Fixed(8),
            Fixed(8),
            Fixed(8),
            Fixed(8),
            IntMap,
            Fixed(8),
            Str,
        ],
        op::ATTACHMENT => &[Fixed(8), Fixed(8), Str, Str],
        op::ATTACHMENT_INDEX => &[Fixed(8), Fixed(8), Fixed(8), Fixed(8), Fixed(8), Str, Str],
        op::STATISTICS => &[
            Fixed(8),
            Fixed(2),
            Fixed(4),
            Fixed(4),
            Fixed(4),
            Fixed(4),
            Fixed(8),
            Fixed(8),
            IntMap,
        ],
        op::METADATA => &[Str, StrMap],
        op::METADATA_INDEX => &[Fixed(8), Fixed(8), Str],
        _ => &[],
    }
}

/// Whether every length prefix in `data`, a record of type `opcode`, fits in
/// what is left of the record; the error says which does not.
pub(super) fn check(opcode: u8, data: &[u8]) -> Result<(), String> {
    let mut at = 0usize;
    for field in layout(opcode) {
        match *field {
            Fixed(n) => at = skip(data, at, n, opcode)?,
            Str | IntMap => {
                let n = prefix(data, at, opcode)?;
                at = skip(data, at + 4, n, opcode)?;
            }
            StrMap => {
                let n = prefix(data, at, opcode)?;
                let end = skip(data, at + 4, n, opcode)?;
                let map = &data[..end];
                at += 4;
                while at < end {
                    for _ in 0..2 {
                        let n = prefix(map, at, opcode)?;
                        at = skip(map, at + 4, n, opcode)?;
                    }
                }
            }
        }
    }
    Ok(())
}

fn prefix(data: &[u8], at: usize, opcode: u8) -> Result<usize, String> {
    let bytes = data
        .get(at..at + 4)
        .ok_or_else(|| too_long(opcode, 4, at, data.len()))?;
    Ok(u32::from_le_bytes(bytes.try_into().expect("4 bytes")) as usize)
}

fn skip(data: &[u8], at: usize, n: usize, opcode: u8) -> Result<usize, String> {
    match at.checked_add(n) {
        Some(end) if end <= data.len() => Ok(end),
        _ => Err(too_long(opcode, n, at, data.len())),
    }
}

fn too_long(opcode: u8, n: usize, at: usize, len: usize) -> String {
    format!(
        "record of type 0x{opcode:02X} ({len} bytes) declares a field of {n} bytes at its byte {at}"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &str) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s.as_bytes());
        v
    }

    fn metadata(name: &str, pairs: &[(&str, &str)]) -> Vec<u8> {
        let map: Vec<u8> = pairs
            .iter()
            .flat_map(|(k, v)| [string(k), string(v)].concat())
            .collect();
        [string(name), (map.len() as u32).to_le_bytes().to_vec(), map].concat()
    }

    #[test]
    fn a_well_formed_record_passes() {
        check(
            op::METADATA,
            &metadata("visroad", &[("a", "1"), ("bb", "")]),
        )
        .unwrap();
        check(op::METADATA, &metadata("", &[])).unwrap();
        // Records without strings and unknown opcodes are not looked at.
        check(op::MESSAGE, &[]).unwrap();
        check(0x80, &[1, 2, 3]).unwrap();
    }

    #[test]
    fn a_string_longer_than_its_record_is_refused_naming_its_length() {
        let mut rec = metadata("visroad", &[("config", "x = 1")]);
        // The value's length prefix, as the fuzzer found it: close to 4 GiB.
        let at = 4 + 7 + 4 + 4 + 6;
        rec[at..at + 4].copy_from_slice(&0xFFFF_FF00u32.to_le_bytes());
        let e = check(op::METADATA, &rec).unwrap_err();
        assert!(e.contains("0x0C") && e.contains("4294967040 bytes"), "{e}");
        // The map's own length running past the record.
        let mut rec = metadata("visroad", &[("a", "1")]);
        rec[11..15].copy_from_slice(&1000u32.to_le_bytes());
        assert!(
            check(op::METADATA, &rec)
                .unwrap_err()
                .contains("1000 bytes")
        );
        // A record cut inside a length prefix.
        let e = check(op::CHANNEL, &[1, 0, 1, 0, 3]).unwrap_err();
        assert!(e.contains("0x04"), "{e}");
    }

    #[test]
    fn a_pair_may_not_run_past_the_end_of_its_map() {
        // The map says 9 bytes; its one pair takes 10, the record has more.
        let mut rec = metadata("", &[("k", "v")]);
        rec[4..8].copy_from_slice(&9u32.to_le_bytes());
        rec.extend_from_slice(&[0; 16]);
        assert!(check(op::METADATA, &rec).is_err());
    }
}
