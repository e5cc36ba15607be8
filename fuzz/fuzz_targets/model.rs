//! The model loader as the daemon calls it (`visroad::bundle::load`): the
//! file's header and checksum, every section decoder, the stored
//! configuration, the node bounds and the roadmap (read from its section,
//! or built when the file has none). The first byte chooses whether the
//! length field and CRC are made to agree with the mutated bytes first, so
//! the decoders behind the checksum are reached. Nothing may panic.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, bytes)) = data.split_first() else {
        return;
    };
    let mut bytes = bytes.to_vec();
    if mode & 1 == 1 {
        visroad_fuzz::seal_model(&mut bytes);
    }
    let path = visroad_fuzz::scratch_file("model.vrm", &bytes);
    let _ = visroad::bundle::load(&path);
});
