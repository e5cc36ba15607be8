//! The controller's side of the ACI → terminal handshake: answers either
//! captured host sequence with the configured capture's reply bytes.

use crate::aci::{self, Variant};
use crate::fixtures::{ACI_ENQ_REPLY, ACI_EOT, TERMINAL_GREETING};

/// The step the handshake is waiting in.
#[derive(Debug, Clone, PartialEq)]
pub enum AciSide {
    Enquiry { recent: Vec<u8> },
    Header { buf: Vec<u8> },
    Ack,
    Finish,
}

impl AciSide {
    pub fn new() -> Self {
        AciSide::Enquiry { recent: Vec::new() }
    }

    /// Takes one byte; appends any answer to `out`; `true` once the
    /// controller is in terminal mode.
    pub fn on_byte(&mut self, b: u8, reply: Variant, out: &mut Vec<u8>) -> bool {
        match self {
            AciSide::Enquiry { recent } => {
                recent.push(b);
                if recent.len() > 3 {
                    recent.remove(0);
                }
                if recent.as_slice() == Variant::S4.enquiry() {
                    out.extend_from_slice(ACI_ENQ_REPLY);
                    *self = AciSide::Header { buf: Vec::new() };
                }
            }
            AciSide::Header { buf } => {
                if !buf.is_empty() || b == aci::SOH {
                    buf.push(b);
                }
                if buf.len() == aci::HEADER_LEN {
                    if aci::is_to_terminal_header(buf) {
                        out.extend_from_slice(reply.header_reply());
                        *self = AciSide::Ack;
                    } else {
                        out.push(aci::NAK);
                        *self = AciSide::new();
                    }
                }
            }
            AciSide::Ack => {
                if b == aci::ACK {
                    out.push(ACI_EOT);
                    *self = AciSide::Finish;
                } else {
                    *self = AciSide::new();
                }
            }
            AciSide::Finish => {
                if b == ACI_EOT || b == aci::ACK {
                    out.extend_from_slice(TERMINAL_GREETING);
                    return true;
                }
            }
        }
        false
    }
}
