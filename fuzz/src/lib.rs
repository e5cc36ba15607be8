//! What the fuzz targets share. Several of the project's readers take a
//! path (they refuse FIFOs and devices before reading, which is part of
//! what is fuzzed), so the bytes go through a scratch file first: one
//! folder per fuzzing process, under `$TMPDIR` (`make fuzz` points that at
//! a folder it removes afterwards).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// This process's scratch folder.
pub fn scratch_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("visroad-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create the fuzz scratch folder");
        dir
    })
}

/// `bytes` written to `name` in the scratch folder.
pub fn scratch_file(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch_dir().join(name);
    std::fs::write(&path, bytes).expect("write a fuzz scratch file");
    path
}

/// Makes a model file's length field and CRC-32 agree with its bytes, so
/// that a mutated model gets past the checksum into the section decoders
/// (a crafted file can do the same).
pub fn seal_model(bytes: &mut [u8]) {
    const HEADER: usize = 24;
    if bytes.len() < HEADER + 4 || !bytes.starts_with(b"VISROADM") {
        return;
    }
    let body = bytes.len() - 4;
    let payload = (body - HEADER) as u64;
    bytes[16..24].copy_from_slice(&payload.to_le_bytes());
    let crc = crc32fast::hash(&bytes[..body]);
    bytes[body..].copy_from_slice(&crc.to_le_bytes());
}

/// Little-endian fields read off the front of a byte string; zero once it
/// runs out, so every input gives a value.
pub struct Fields<'a>(pub &'a [u8]);

impl Fields<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        let n = N.min(self.0.len());
        out[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        out
    }
    pub fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    pub fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    pub fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
}
