//! Fuzzes the reply side of the codec: arbitrary bytes, cut into chunks at
//! positions the input chooses, go through the framer; every framed reply
//! goes through the `W2`, `STATUS`, error-line and command readers. Nothing
//! may panic, and the chunking must not change what is framed.

#![no_main]

use libfuzzer_sys::fuzz_target;
use visroad_crs::codec::{Command, ErrorLine, RawReply, ReplyParser, Status, W2};

fn frame(data: &[u8], cuts: &[usize]) -> (Vec<RawReply>, Vec<String>) {
    let mut p = ReplyParser::new();
    let mut out = Vec::new();
    let mut start = 0;
    for &c in cuts.iter().chain(std::iter::once(&data.len())) {
        let c = c.clamp(start, data.len());
        p.push(&data[start..c]);
        start = c;
        while let Some(r) = p.next_reply() {
            out.push(r);
        }
    }
    (out, p.take_pending())
}

fuzz_target!(|data: &[u8]| {
    // The first byte picks the chunk size; the rest is the stream.
    let Some((&step, bytes)) = data.split_first() else {
        return;
    };
    let step = usize::from(step.max(1));
    let cuts: Vec<usize> = (step..bytes.len()).step_by(step).collect();
    let (chunked, rest) = frame(bytes, &cuts);
    let whole = frame(bytes, &[]);
    assert_eq!((&chunked, &rest), (&whole.0, &whole.1));
    for r in &chunked {
        let _ = W2::parse(&r.lines);
        let _ = Status::parse(&r.lines);
        let _ = Command::parse(&r.head);
        for l in &r.lines {
            let _ = ErrorLine::parse(l);
        }
        if let Ok(s) = Status::parse(&r.lines) {
            let _ = Status::parse(&s.lines());
        }
        if let Ok(w) = W2::parse(&r.lines) {
            let _ = W2::parse(&w.lines());
        }
    }
});
