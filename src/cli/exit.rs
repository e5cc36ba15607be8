//! Which failures are the user's input (exit 2) and which are runtime
//! failures (exit 1), and the one line that reports a failure.

use visroad_camera::FrameError;

use visroad::config::ConfigError;
use visroad::dataset::DatasetError;
pub use visroad::error::BadInput;
use visroad::imageio::ImageError;
use visroad::input_file::NotRegularFile;
use visroad::learn::ModelError;
use visroad::learn::features::FeatureError;
use visroad::plan::{PlanError, RoadmapError};
use visroad::record::{ConvertError, RecordError};
use visroad::vision::VisionError;

fn image_is_bad_input(e: &ImageError) -> bool {
    match e {
        ImageError::Io { source, .. } => io_is_bad_input(source),
        ImageError::Decode { .. } | ImageError::Unsupported { .. } => true,
        ImageError::Encode { .. } => false,
    }
}

/// A missing, damaged or unexpected recording is the user's input; other
/// I/O failures are not.
fn record_is_bad_input(e: &RecordError) -> bool {
    match e {
        RecordError::Io { error, .. } => io_is_bad_input(error),
        RecordError::Write { .. } => false,
        _ => true,
    }
}

/// A missing device or unusable format is the user's input, and so are
/// frames that do not decode; a busy or failing device is not.
fn frame_is_bad_input(e: &FrameError) -> bool {
    match e {
        FrameError::Device(d) => d.is_bad_input(),
        FrameError::Source { .. } => false,
        _ => true,
    }
}

fn dataset_is_bad_input(e: &DatasetError) -> bool {
    match e {
        DatasetError::Io { source, .. } => io_is_bad_input(source),
        DatasetError::Image(i) => image_is_bad_input(i),
        _ => true,
    }
}

/// A path the user named that does not exist, may not be opened by this
/// user, or is not the kind of file asked for: whichever typed error
/// carries it, the input is at fault, not the machine.
fn io_is_bad_input(e: &std::io::Error) -> bool {
    use std::io::ErrorKind::*;
    matches!(
        e.kind(),
        NotFound | PermissionDenied | IsADirectory | NotADirectory
    ) || e
        .get_ref()
        .is_some_and(|inner| inner.is::<NotRegularFile>())
}

/// The failure as one line: each cause of the chain after the last, except
/// a cause whose text the one before already holds (a typed error that
/// prints its `source` in its own message, as `ModelError::Io` does), so
/// the OS error is not printed twice.
pub fn message(err: &anyhow::Error) -> String {
    let mut line = String::new();
    let mut previous = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if !previous.is_empty() && previous.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
        previous = text;
    }
    line
}

/// 2 when any cause in the chain is bad input, else 1.
pub fn code_for(err: &anyhow::Error) -> u8 {
    let bad_input = err.chain().any(|e| {
        if e.is::<BadInput>() || e.is::<NotRegularFile>() {
            return true;
        }
        if let Some(io) = e.downcast_ref::<std::io::Error>() {
            return io_is_bad_input(io);
        }
        // An unreadable or invalid config file is the user's input either way.
        if e.is::<ConfigError>() {
            return true;
        }
        if let Some(a) = e.downcast_ref::<visroad_crs::ArmError>() {
            return a.is_bad_input();
        }
        // A serial port that does not exist was named by the user (or the
        // config), as a missing camera is; one that exists but fails is not.
        if let Some(visroad_crs::TransportError::Open { port, .. }) =
            e.downcast_ref::<visroad_crs::TransportError>()
        {
            return !std::path::Path::new(port).exists();
        }
        // Frames of the wrong size or format, corrupt MJPEG: the input's fault.
        if e.is::<VisionError>() {
            return true;
        }
        // A model file that is missing, corrupt or of another version was given by the user.
        if let Some(m) = e.downcast_ref::<ModelError>() {
            return !matches!(m, ModelError::Write { .. });
        }
        if matches!(
            e.downcast_ref::<FeatureError>(),
            Some(FeatureError::NoMasks { .. })
        ) {
            return true;
        }
        if let Some(i) = e.downcast_ref::<ImageError>() {
            return image_is_bad_input(i);
        }
        if let Some(r) = e.downcast_ref::<RecordError>() {
            return record_is_bad_input(r);
        }
        // What the query asked for, or the model file given: all but the
        // report graph giving up its search.
        if let Some(p) = e.downcast_ref::<PlanError>() {
            return !matches!(p, PlanError::RepairLimit(_));
        }
        if e.is::<RoadmapError>() {
            return true;
        }
        if let Some(f) = e.downcast_ref::<FrameError>() {
            return frame_is_bad_input(f);
        }
        match e.downcast_ref::<ConvertError>() {
            Some(ConvertError::Record(r)) => return record_is_bad_input(r),
            Some(ConvertError::Dataset(d)) => return dataset_is_bad_input(d),
            Some(ConvertError::Frame { error, .. }) => return frame_is_bad_input(error),
            Some(ConvertError::Vision { .. }) => return true,
            None => {}
        }
        e.downcast_ref::<DatasetError>()
            .is_some_and(dataset_is_bad_input)
    });
    if bad_input { 2 } else { 1 }
}
