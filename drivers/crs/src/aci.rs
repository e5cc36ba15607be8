//! The fixed ACI → terminal handshake of a RAPL-II C500 (docs/crs-protocol.md
//! §3.1), in the two captured variants. Built here from its fields; the
//! golden tests check the bytes against the captures.

/// Start of a header packet.
pub const SOH: u8 = 0x01;
/// End of a header packet, before its LRC.
pub const ETX: u8 = 0x03;
/// Acknowledge.
pub const ACK: u8 = 0x06;
/// Negative acknowledge.
pub const NAK: u8 = 0x15;
/// Enquiry.
pub const ENQ: u8 = 0x05;
/// `'R'`: starts every enquiry.
pub const ACI_START: u8 = b'R';
/// Slave 1 (IDs carry +0x20).
pub const SLAVE_ID: u8 = 0x21;
/// The ACI write action.
pub const ACI_WRITE: u8 = 0x00;
/// The write code that switches to terminal mode.
pub const ACI_TO_TERM: u8 = b'H';
/// A header packet's length, SOH to LRC.
pub const HEADER_LEN: usize = 13;

/// Which captured host sequence to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// S4 (C++, G3000): master id 0x21, finishes with EOT.
    S4,
    /// S5 (MATLAB, A465): master id 0xFF, byte 7 = 1, finishes with ACK ETX ETX.
    S5,
}

/// Low byte of the sum of the bytes strictly between SOH and ETX.
pub fn lrc(between: &[u8]) -> u8 {
    between.iter().fold(0u8, |acc, &b| acc.wrapping_add(b))
}

impl Variant {
    /// `R!` ENQ.
    pub fn enquiry(self) -> [u8; 3] {
        [ACI_START, SLAVE_ID, ENQ]
    }

    /// The write-`H` header packet.
    pub fn header(self) -> [u8; HEADER_LEN] {
        let (master, flag) = match self {
            Variant::S4 => (0x21, 0x00),
            Variant::S5 => (0xFF, 0x01),
        };
        let mut h = [
            SOH,
            SLAVE_ID,
            master,
            ACI_WRITE,
            ACI_TO_TERM,
            0x00,
            flag,
            0x00,
            0x00,
            0x00,
            0x00,
            ETX,
            0,
        ];
        h[HEADER_LEN - 1] = lrc(&h[1..HEADER_LEN - 2]);
        h
    }

    /// What the host sends after the controller's EOT.
    pub fn finish(self) -> &'static [u8] {
        match self {
            Variant::S4 => &[0x04],
            Variant::S5 => &[ACK, ETX, ETX],
        }
    }

    /// The controller's reply to the header, as each capture shows it.
    pub fn header_reply(self) -> &'static [u8] {
        match self {
            Variant::S4 => crate::fixtures::aci_s4::HEADER_REPLY,
            Variant::S5 => crate::fixtures::aci_s5::HEADER_REPLY,
        }
    }
}

/// Whether `h` is a well-formed write-`H` header (either variant).
pub fn is_to_terminal_header(h: &[u8]) -> bool {
    h.len() == HEADER_LEN
        && h[0] == SOH
        && h[1] == SLAVE_ID
        && h[3] == ACI_WRITE
        && h[4] == ACI_TO_TERM
        && h[HEADER_LEN - 2] == ETX
        && h[HEADER_LEN - 1] == lrc(&h[1..HEADER_LEN - 2])
}

/// Whether `reply` is an acceptable answer to the header: ACK STX, then ETX
/// somewhere (S4 expects 4 bytes, S5 saw 5; both are taken).
pub fn is_header_reply(reply: &[u8]) -> bool {
    reply.len() >= 3 && reply[0] == ACK && reply[1] == 0x02 && reply[2..].contains(&ETX)
}
