//! What can go wrong with a camera device, each naming the device.

use std::path::PathBuf;

/// A device that cannot be opened, configured or streamed.
#[derive(Debug, thiserror::Error)]
pub enum DeviceError {
    #[error(
        "camera {path}: no such device (is it plugged in? `visroad cameras list` shows what is there)"
    )]
    Missing { path: PathBuf },
    #[error("camera {path}: device is busy (another program is using it)")]
    Busy { path: PathBuf },
    #[error("camera {path}: permission denied (is the user in the `video` group?)")]
    Denied { path: PathBuf },
    #[error("camera {path}: not a V4L2 device")]
    NotV4l2 { path: PathBuf },
    #[error("camera {path}: not a video capture device ({card}, {driver}){hint}")]
    NotCapture {
        path: PathBuf,
        card: String,
        driver: String,
        hint: &'static str,
    },
    #[error("camera {path}: {message}")]
    Format { path: PathBuf, message: String },
    #[error(
        "camera {path}: cannot start streaming: USB bandwidth exhausted (ENOSPC); use MJPEG, a lower frame rate, or put the cameras on separate USB controllers"
    )]
    Bandwidth { path: PathBuf },
    #[error("camera {path}: {op}: {error}")]
    Io {
        path: PathBuf,
        op: &'static str,
        error: std::io::Error,
    },
    #[error(
        "camera {path}: no frame within {timeout_ms} ms, {attempts} reopen attempt(s) failed: {last}"
    )]
    Stalled {
        path: PathBuf,
        timeout_ms: u64,
        attempts: u32,
        last: String,
    },
}

impl DeviceError {
    /// Classifies an I/O error of operation `op` on `path`.
    pub(crate) fn from_io(path: &std::path::Path, op: &'static str, error: std::io::Error) -> Self {
        let path = path.to_path_buf();
        match error.raw_os_error() {
            Some(libc::ENOENT) | Some(libc::ENODEV) | Some(libc::ENXIO) => Self::Missing { path },
            Some(libc::EBUSY) => Self::Busy { path },
            Some(libc::ENOTTY) => Self::NotV4l2 { path },
            Some(libc::EACCES) | Some(libc::EPERM) => Self::Denied { path },
            // Only STREAMON claims USB bandwidth; the crate runs it inside the first dequeue.
            Some(libc::ENOSPC) => Self::Bandwidth { path },
            _ => Self::Io { path, op, error },
        }
    }

    /// Whether the error is in what the user asked for (a wrong path or an
    /// unsupported format) rather than a failure at run time.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Self::Missing { .. }
                | Self::NotV4l2 { .. }
                | Self::NotCapture { .. }
                | Self::Format { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Error;
    use std::path::Path;

    #[test]
    fn errno_maps_to_a_named_cause() {
        let p = Path::new("/dev/v4l/by-id/cam");
        let e = DeviceError::from_io(p, "open", Error::from_raw_os_error(libc::ENOENT));
        assert!(matches!(e, DeviceError::Missing { .. }) && e.is_bad_input());
        assert!(e.to_string().contains("/dev/v4l/by-id/cam"), "{e}");
        let e = DeviceError::from_io(p, "REQBUFS", Error::from_raw_os_error(libc::EBUSY));
        assert!(matches!(e, DeviceError::Busy { .. }) && !e.is_bad_input());
        assert!(e.to_string().contains("busy"), "{e}");
        let e = DeviceError::from_io(p, "STREAMON", Error::from_raw_os_error(libc::ENOSPC));
        assert!(e.to_string().contains("bandwidth"), "{e}");
        let e = DeviceError::from_io(p, "DQBUF", Error::from_raw_os_error(libc::EIO));
        assert!(e.to_string().contains("DQBUF"), "{e}");
    }
}
