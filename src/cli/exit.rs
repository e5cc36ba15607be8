//! Which failures are the user's input (exit 2) and which are runtime
//! failures (exit 1).

use crate::config::ConfigError;
use crate::dataset::DatasetError;
use crate::imageio::ImageError;
use crate::learn::ModelError;
use crate::learn::features::FeatureError;
use crate::plan::{PlanError, RoadmapError};
use crate::vision::VisionError;

/// An error in what the user asked for (arguments that parse but make no sense).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

fn image_is_bad_input(e: &ImageError) -> bool {
    matches!(
        e,
        ImageError::Decode { .. } | ImageError::Unsupported { .. }
    )
}

/// 2 when any cause in the chain is bad input, else 1.
pub fn code_for(err: &anyhow::Error) -> u8 {
    let bad_input = err.chain().any(|e| {
        if e.is::<BadInput>() {
            return true;
        }
        // An unreadable or invalid config file is the user's input either way.
        if e.is::<ConfigError>() {
            return true;
        }
        if let Some(a) = e.downcast_ref::<visroad_crs::ArmError>() {
            return a.is_bad_input();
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
        // What the query asked for, or the model file given: all but the
        // report graph giving up its search.
        if let Some(p) = e.downcast_ref::<PlanError>() {
            return !matches!(p, PlanError::RepairLimit(_));
        }
        if e.is::<RoadmapError>() {
            return true;
        }
        match e.downcast_ref::<DatasetError>() {
            Some(DatasetError::Io { .. }) | None => false,
            Some(DatasetError::Image(i)) => image_is_bad_input(i),
            Some(_) => true,
        }
    });
    if bad_input { 2 } else { 1 }
}
