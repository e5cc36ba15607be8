//! The Profile N (RAPL-II terminal mode) codec, free of I/O: framing of the
//! controller's output, the `W2` and `STATUS` readers, and the typed command
//! encoder. Feed it bytes in any chunking; it never panics on garbage.

mod command;
mod number;
mod reply;
mod status;
mod w2;

pub use command::{Command, EncodeError, MAX_LINE, ParseCommandError, PointName};
pub use reply::{ErrorLine, Prompt, RawReply, ReplyParser};
pub use status::{Status, StatusError};
pub use w2::{W2, W2Error};
