//! Property tests: any chunking of a transcript (with NULs sprinkled in,
//! as the ACI reply carries) frames to the same replies; random bytes never
//! panic the framer or the readers; every encodable command is printable,
//! within 80 characters, free of 0x1A and parses back to itself.

use proptest::prelude::*;
use visroad_crs::codec::{Command, MAX_LINE, PointName, RawReply, ReplyParser, Status, W2};
use visroad_crs::fixtures::{STATUS_G3000, W2_G3000};
use visroad_crs::{Degrees, Percent, Pulses};

fn transcript() -> Vec<u8> {
    let mut b = b"\r\n>>NOHELP\r\n>>".to_vec();
    for (echo, lines) in [("W2", W2_G3000), ("STATUS", STATUS_G3000)] {
        b.extend_from_slice(echo.as_bytes());
        for l in lines {
            b.extend_from_slice(b"\r\n");
            b.extend_from_slice(l.as_bytes());
        }
        b.extend_from_slice(b"\r\n>>");
    }
    b.extend_from_slice(b"\r\n099-EMERGENCY STOP.\r\nO>");
    b
}

fn frame(chunks: &[&[u8]]) -> Vec<RawReply> {
    let mut p = ReplyParser::new();
    let mut out = Vec::new();
    for c in chunks {
        p.push(c);
        while let Some(r) = p.next_reply() {
            out.push(r);
        }
    }
    out
}

fn split_at(bytes: &[u8], cuts: &[usize]) -> Vec<Vec<u8>> {
    let mut cuts: Vec<usize> = cuts.iter().map(|c| c % (bytes.len() + 1)).collect();
    cuts.sort_unstable();
    let mut out = Vec::new();
    let mut start = 0;
    for c in cuts {
        out.push(bytes[start..c].to_vec());
        start = c;
    }
    out.push(bytes[start..].to_vec());
    out
}

fn command() -> impl Strategy<Value = Command> {
    let name = "[A-Z][A-Z0-9]{0,6}".prop_map(|s| PointName::new(&s).unwrap());
    prop_oneof![
        Just(Command::Empty),
        Just(Command::Nohelp),
        Just(Command::Status),
        Just(Command::W2),
        Just(Command::Ready),
        Just(Command::Home),
        Just(Command::Halt),
        (1u8..=100).prop_map(|p| Command::Speed(Percent::new(p).unwrap())),
        (1u8..=8, -1e6f64..1e6).prop_map(|(axis, d)| Command::Joint {
            axis,
            delta: Degrees((d * 1000.0).round() / 1000.0)
        }),
        (name.clone(), prop::collection::vec(any::<i64>(), 1..9)).prop_map(|(name, p)| {
            Command::Point {
                name,
                pulses: p.into_iter().map(Pulses).collect(),
            }
        }),
        name.prop_map(Command::Move),
    ]
}

proptest! {
    #[test]
    fn any_chunking_gives_the_same_replies(cuts in prop::collection::vec(any::<usize>(), 0..40)) {
        let bytes = transcript();
        let whole = frame(&[&bytes]);
        prop_assert_eq!(whole.len(), 5);
        let parts = split_at(&bytes, &cuts);
        let refs: Vec<&[u8]> = parts.iter().map(Vec::as_slice).collect();
        prop_assert_eq!(frame(&refs), whole.clone());
        // Replies read the same however they were chunked.
        prop_assert!(W2::parse(&whole[2].lines).is_ok());
        prop_assert!(Status::parse(&whole[3].lines).is_ok());
    }

    #[test]
    fn nul_bytes_change_nothing(at in prop::collection::vec(any::<usize>(), 1..20)) {
        let bytes = transcript();
        let mut with_nul = bytes.clone();
        let mut at: Vec<usize> = at.iter().map(|a| a % (bytes.len() + 1)).collect();
        at.sort_unstable_by(|a, b| b.cmp(a));
        for a in at {
            with_nul.insert(a, 0);
        }
        prop_assert_eq!(frame(&[&with_nul]), frame(&[&bytes]));
    }

    #[test]
    fn random_bytes_never_panic(chunks in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..64), 0..16)) {
        let mut p = ReplyParser::new();
        for c in &chunks {
            p.push(c);
            while let Some(r) = p.next_reply() {
                let _ = W2::parse(&r.lines);
                let _ = Status::parse(&r.lines);
                let _ = r.errors().count();
                let _ = Command::parse(&r.head);
            }
        }
        let _ = p.take_pending();
    }

    #[test]
    fn garbled_transcript_never_panics(flips in prop::collection::vec((any::<usize>(), any::<u8>()), 1..30)) {
        let mut bytes = transcript();
        let n = bytes.len();
        for (i, b) in flips {
            bytes[i % n] = b;
        }
        for r in frame(&[&bytes]) {
            let _ = W2::parse(&r.lines);
            let _ = Status::parse(&r.lines);
        }
    }

    #[test]
    fn encoded_commands_are_safe_and_round_trip(c in command()) {
        match c.encode() {
            Ok(bytes) => {
                prop_assert!(bytes.len() <= MAX_LINE + 1);
                prop_assert_eq!(bytes.last(), Some(&b'\r'));
                prop_assert!(!bytes.contains(&0x1a));
                prop_assert!(bytes[..bytes.len() - 1].iter().all(|b| (0x20..0x7f).contains(b)));
                let line = String::from_utf8(bytes[..bytes.len() - 1].to_vec()).unwrap();
                prop_assert_eq!(line.to_ascii_uppercase(), line.clone());
                prop_assert_eq!(Command::parse(&line).unwrap(), c);
            }
            Err(_) => prop_assert!(c.to_string().len() > MAX_LINE),
        }
    }
}
