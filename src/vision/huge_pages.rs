//! Large model buffers that are written at random places every frame (the
//! ViBe samples: 18 MB per camera in colour) spend most of their update
//! time in page walks when mapped in 4 KiB pages: each write lands on a
//! page the TLB does not hold. Asking Linux for transparent huge pages on
//! such a buffer (where the system leaves them to `madvise`) maps it in
//! 2 MiB pages instead. Only a hint: contents and results are unchanged,
//! and elsewhere, or when the kernel declines, the buffer is ordinary.

/// A zeroed buffer of `len` bytes, with huge pages asked for before any
/// of it is touched (a fresh zeroed allocation of this size is an
/// untouched mapping, so the first writes fault in huge pages).
pub fn zeroed(len: usize) -> Vec<u8> {
    let buf = vec![0u8; len];
    advise(&buf);
    buf
}

#[cfg(target_os = "linux")]
fn advise(buf: &[u8]) {
    const HUGE: usize = 2 << 20;
    let begin = buf.as_ptr() as usize;
    // Only whole, aligned huge pages inside the buffer can be huge.
    let (start, end) = (
        begin.next_multiple_of(HUGE),
        (begin + buf.len()) / HUGE * HUGE,
    );
    if end > start {
        // SAFETY: the range lies inside `buf`'s allocation, and
        // MADV_HUGEPAGE only changes how the kernel backs it, never its
        // contents; a refusal (an error return) leaves it as it was.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_: &[u8]) {}

#[cfg(test)]
mod tests {
    #[test]
    fn the_buffer_is_zeroed_and_of_the_length_asked() {
        let buf = super::zeroed(5 << 20);
        assert_eq!(buf.len(), 5 << 20);
        assert!(buf.iter().all(|&b| b == 0));
        assert!(super::zeroed(0).is_empty());
    }
}
