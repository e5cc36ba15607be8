//! The MCAP recording reader (`RecordingReader`, what `record export`,
//! `collect` and the daemon's playback read through): open, then every
//! entry to the end of the file, each frame converted as the exporter does.
//! Nothing may panic; a damaged file ends in an error.

#![no_main]

use libfuzzer_sys::fuzz_target;
use visroad::record::{Entry, RecordingReader};

fuzz_target!(|data: &[u8]| {
    let path = visroad_fuzz::scratch_file("recording.mcap", data);
    let Ok(mut reader) = RecordingReader::open(&path) else {
        return;
    };
    let _ = reader.info();
    while let Ok(Some(entry)) = reader.next_entry() {
        if let Entry::Frame { frame, .. } = entry {
            let _ = visroad::vision::to_picture(&frame);
        }
    }
});
