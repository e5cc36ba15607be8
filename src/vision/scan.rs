//! Scanning mask rows for runs: uniform stretches are skipped eight bytes
//! at a time, since a silhouette row is mostly background with a few runs
//! of arm.

/// First index at or after `x` whose byte is non-zero, or `row.len()`.
#[inline]
pub fn next_nonzero(row: &[u8], mut x: usize) -> usize {
    // 64 bytes per step: the OR of a chunk vectorises to a few instructions.
    while let Some(chunk) = row.get(x..x + 64) {
        if chunk.iter().fold(0, |a, &b| a | b) != 0 {
            break;
        }
        x += 64;
    }
    while let Some(word) = row.get(x..x + 8) {
        if u64::from_ne_bytes(word.try_into().expect("8 bytes")) != 0 {
            break;
        }
        x += 8;
    }
    while x < row.len() && row[x] == 0 {
        x += 1;
    }
    x
}

/// First index at or after `x` whose byte is zero, or `row.len()`.
#[inline]
pub fn next_zero(row: &[u8], mut x: usize) -> usize {
    const LOW: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    while let Some(word) = row.get(x..x + 8) {
        let v = u64::from_ne_bytes(word.try_into().expect("8 bytes"));
        // Non-zero exactly when some byte of v is zero.
        if v.wrapping_sub(LOW) & !v & HIGH != 0 {
            break;
        }
        x += 8;
    }
    while x < row.len() && row[x] != 0 {
        x += 1;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::{next_nonzero, next_zero};

    #[test]
    fn finds_the_next_zero_byte_across_words() {
        let mut row = vec![255u8; 37];
        assert_eq!(next_zero(&row, 0), 37);
        row[5] = 0;
        row[30] = 0;
        row[9] = 1; // 0x01 bytes must not look like zeros
        assert_eq!(next_zero(&row, 0), 5);
        assert_eq!(next_zero(&row, 6), 30);
        assert_eq!(next_zero(&row, 31), 37);
    }

    #[test]
    fn finds_the_next_set_byte_across_words() {
        let mut row = vec![0u8; 201];
        assert_eq!(next_nonzero(&row, 0), 201);
        for i in [3, 20, 36, 150, 200] {
            row[i] = 1 + i as u8;
        }
        assert_eq!(next_nonzero(&row, 0), 3);
        assert_eq!(next_nonzero(&row, 4), 20);
        assert_eq!(next_nonzero(&row, 20), 20);
        assert_eq!(next_nonzero(&row, 21), 36);
        assert_eq!(next_nonzero(&row, 37), 150);
        assert_eq!(next_nonzero(&row, 151), 200);
        assert_eq!(next_nonzero(&row, 201), 201);
    }
}
