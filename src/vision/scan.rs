//! Scanning mask rows, which are mostly background: zero bytes are skipped
//! eight at a time.

/// First index at or after `x` whose byte is non-zero, or `row.len()`.
#[inline]
pub fn next_nonzero(row: &[u8], mut x: usize) -> usize {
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

#[cfg(test)]
mod tests {
    use super::next_nonzero;

    #[test]
    fn finds_the_next_set_byte_across_words() {
        let mut row = vec![0u8; 37];
        assert_eq!(next_nonzero(&row, 0), 37);
        row[3] = 1;
        row[20] = 255;
        row[36] = 9;
        assert_eq!(next_nonzero(&row, 0), 3);
        assert_eq!(next_nonzero(&row, 4), 20);
        assert_eq!(next_nonzero(&row, 20), 20);
        assert_eq!(next_nonzero(&row, 21), 36);
        assert_eq!(next_nonzero(&row, 37), 37);
    }
}
