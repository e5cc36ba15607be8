//! Opening the files a user names as input (images, models, recordings,
//! datasets, configurations): regular files only. A FIFO opened for
//! reading waits for a writer that may never come, and a device such as
//! `/dev/zero` never ends, so both are refused, naming what they are,
//! before a byte is read.

use std::fs::{File, OpenOptions};
use std::io::{self, Read};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

/// A path that names something other than a regular file. It travels
/// inside an [`io::Error`], so every typed error that wraps one (and names
/// the path) carries it, and the command line reads it as bad input.
#[derive(Debug, thiserror::Error)]
#[error("not a regular file ({kind}); expected a file")]
pub struct NotRegularFile {
    pub kind: &'static str,
}

fn describe(t: std::fs::FileType) -> &'static str {
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else {
        "not a file"
    }
}

/// `path` opened for reading, refused unless it is a regular file.
pub fn open(path: &Path) -> io::Result<File> {
    // O_NONBLOCK so that opening a FIFO returns at once instead of waiting
    // for a writer; the type is then read from the open descriptor, so it
    // cannot change between the check and the read. Regular files ignore
    // the flag (reads from them never block).
    let file = OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let t = file.metadata()?.file_type();
    if !t.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            NotRegularFile { kind: describe(t) },
        ));
    }
    Ok(file)
}

/// The bytes of the regular file `path`.
pub fn read(path: &Path) -> io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    open(path)?.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// The text of the regular file `path` (UTF-8).
pub fn read_to_string(path: &Path) -> io::Result<String> {
    let mut text = String::new();
    open(path)?.read_to_string(&mut text)?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(path: &Path) -> String {
        let e = read(path).unwrap_err();
        assert!(e.get_ref().is_some_and(|i| i.is::<NotRegularFile>()), "{e}");
        e.to_string()
    }

    #[test]
    fn a_fifo_is_refused_without_waiting_for_a_writer() {
        let tmp = tempfile::tempdir().unwrap();
        let fifo = tmp.path().join("goal.png");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid NUL-terminated path; mkfifo only creates a file.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert_eq!(
            refusal(&fifo),
            "not a regular file (a FIFO); expected a file"
        );
    }

    #[test]
    fn a_directory_and_a_device_are_refused_naming_what_they_are() {
        let tmp = tempfile::tempdir().unwrap();
        assert!(refusal(tmp.path()).contains("(a directory)"));
        assert!(refusal(Path::new("/dev/zero")).contains("(a character device)"));
    }

    #[test]
    fn a_regular_file_reads_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("f");
        std::fs::write(&p, b"abc").unwrap();
        assert_eq!(read(&p).unwrap(), b"abc");
        assert_eq!(read_to_string(&p).unwrap(), "abc");
    }
}
