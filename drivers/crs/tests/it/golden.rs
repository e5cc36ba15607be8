//! Golden tests: the protocol note's captured `W2` and `STATUS` replies
//! parse to the captured values and print back byte for byte; the ACI
//! handshake bytes match both captures.

use visroad_crs::aci::{self, Variant};
use visroad_crs::codec::{ErrorLine, ReplyParser, Status, W2};
use visroad_crs::fixtures::{self, STATUS_G3000, W2_G3000, aci_s4, aci_s5};

/// The bytes a controller sends for `echo` and `lines`: the echo after the
/// prompt, each line led by CR LF, then the next prompt.
fn transcript(echo: &str, lines: &[&str]) -> Vec<u8> {
    let mut b = echo.as_bytes().to_vec();
    for l in lines {
        b.extend_from_slice(b"\r\n");
        b.extend_from_slice(l.as_bytes());
    }
    b.extend_from_slice(b"\r\n>>");
    b
}

fn non_empty(lines: &[&str]) -> Vec<String> {
    lines
        .iter()
        .filter(|l| !l.is_empty())
        .map(|l| l.to_string())
        .collect()
}

#[test]
fn w2_capture_parses_to_its_values() {
    let w = W2::parse(W2_G3000).unwrap();
    assert_eq!(w.pulses, vec![-1, -1, -1, -1, -1, -114]);
    assert_eq!(
        w.joints_deg,
        vec![0.015, 0.015, 0.015, 0.0071, 0.0036, 0.8126]
    );
    assert_eq!(
        w.world,
        vec![0.0198, 0.0149, -76.1849, 0.0, 89.9964, 0.8198]
    );
    assert_eq!(w.lines(), W2_G3000);
}

#[test]
fn status_capture_parses_to_its_values() {
    let s = Status::parse(STATUS_G3000).unwrap();
    assert_eq!(
        (s.version.as_str(), s.robot.as_str()),
        ("2.60", "G3000 Robot")
    );
    assert_eq!(
        s.last_error,
        Some(ErrorLine {
            code: 12,
            text: "COMMAND ERROR".into()
        })
    );
    assert_eq!(s.speed_percent, 50);
    assert_eq!(s.max_linear_speed, Some(990.6));
    assert_eq!(s.program, vec!["[00]AUTOEXEC#00005 :019-LINE NOT FOUND."]);
    assert_eq!(s.joint_limit_check, Some(false));
    assert_eq!(s.controller_homed, Some(false));
    assert_eq!(s.gripper.as_deref(), Some("SERVO"));
    assert_eq!(s.axes(), 6);
    assert_eq!(s.lock, vec![false; 6]);
    assert_eq!(s.done, vec![true; 6]);
    assert_eq!(s.limp, vec![true; 6]);
    assert_eq!(s.homed, vec![false; 6]);
    assert!(!s.is_homed() && s.is_limp() && s.all_done());
    assert_eq!(
        s.current_config.as_deref(),
        Some("UPRIGHT/REACH FORWARD/ELBOW DOWN/WRIST FREE")
    );
    assert_eq!(s.manual_mode, Some(false));
    assert_eq!(s.units.as_deref(), Some("METRIC UNITS."));
    assert!(s.other.is_empty(), "{:?}", s.other);
    assert_eq!(s.lines(), STATUS_G3000);
}

#[test]
fn transcripts_frame_into_echo_and_lines() {
    let mut p = ReplyParser::new();
    p.push(&transcript("W2", W2_G3000));
    p.push(&transcript("STATUS", STATUS_G3000));
    let w = p.next_reply().unwrap();
    assert_eq!((w.head.as_str(), &w.lines), ("W2", &non_empty(W2_G3000)));
    let s = p.next_reply().unwrap();
    assert_eq!(
        (s.head.as_str(), &s.lines),
        ("STATUS", &non_empty(STATUS_G3000))
    );
    assert!(p.next_reply().is_none() && !p.has_pending());
    // The captured STATUS names its last error inline; that is not an error line.
    assert_eq!(s.errors().count(), 0);
}

#[test]
fn aci_handshake_bytes_match_both_captures() {
    assert_eq!(Variant::S4.enquiry(), aci_s4::ENQ);
    assert_eq!(Variant::S4.header(), aci_s4::HEADER);
    assert_eq!(Variant::S4.finish(), aci_s4::FINISH);
    assert_eq!(Variant::S5.enquiry(), aci_s5::ENQ);
    assert_eq!(Variant::S5.header(), aci_s5::HEADER);
    assert_eq!(Variant::S5.finish(), aci_s5::FINISH);
    // The LRCs the note checked by hand.
    assert_eq!(aci_s4::HEADER[12], 0x8A);
    assert_eq!(aci_s5::HEADER[12], 0x69);
    for h in [aci_s4::HEADER, aci_s5::HEADER] {
        assert!(aci::is_to_terminal_header(h));
    }
    let mut bad = aci_s4::HEADER.to_vec();
    bad[12] ^= 1;
    assert!(!aci::is_to_terminal_header(&bad));
    // Either captured controller reply is accepted.
    assert!(aci::is_header_reply(aci_s4::HEADER_REPLY));
    assert!(aci::is_header_reply(aci_s5::HEADER_REPLY));
    assert!(!aci::is_header_reply(&[aci::NAK]));
    assert_eq!(fixtures::ACI_ENQ_REPLY, b"R!\x06");
}
