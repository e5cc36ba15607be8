//! The numeric codes carried in messages. Every code arrives as a `u32`
//! from an untrusted peer, so each enum converts with `TryFrom<u32>` and an
//! unknown value is an error, never a guess.

/// A code that travels as a `u32`.
pub trait WireCode: TryFrom<u32, Error = u32> + Copy {
    /// The value's name, for logs and printed output.
    fn name(self) -> &'static str;

    /// The name of `code`, or `unknown N` for a value this version does not know.
    fn describe(code: u32) -> String {
        Self::try_from(code).map_or_else(|c| format!("unknown {c}"), |v| v.name().to_string())
    }
}

macro_rules! wire_enum {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $variant:ident = $value:expr),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u32)]
        pub enum $name { $($(#[$vm])* $variant = $value),+ }

        impl TryFrom<u32> for $name {
            type Error = u32;
            fn try_from(v: u32) -> Result<Self, u32> {
                match v { $($value => Ok(Self::$variant),)+ other => Err(other) }
            }
        }

        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$(Self::$variant),+];
            /// The value's name, for logs and printed output.
            pub fn name(self) -> &'static str {
                match self { $(Self::$variant => stringify!($variant)),+ }
            }
        }

        impl WireCode for $name {
            fn name(self) -> &'static str {
                $name::name(self)
            }
        }
    };
}

wire_enum! {
    /// What a goal request carries.
    GoalKind { Images = 1, Joints = 2 }
}

wire_enum! {
    /// Pixel layouts of goal images.
    PixelCode { Gray8 = 1, Rgb8 = 2, Yuyv = 3, Mjpeg = 4 }
}

wire_enum! {
    /// The stages of a goal's life, one per response.
    GoalEvent { Accepted = 1, Rejected = 2, Progress = 3, Done = 4, Aborted = 5 }
}

wire_enum! {
    /// Why a goal was not accepted.
    RejectReason {
        /// Version, kind, sizes, format or lengths inconsistent.
        BadRequest = 1,
        /// The goal estimate's predictive σ is above the configured threshold.
        Uncertain = 2,
        /// The goal lies outside the joint limits.
        OutOfLimits = 3,
        /// No collision-free path through the roadmap.
        NoPath = 4,
        /// The daemon is taking another goal (e.g. a newer one replaced this one before it started).
        Busy = 5,
        /// The daemon cannot watch the arm now: the cameras are not streaming yet, or are lost, or it is stopping.
        Unavailable = 6,
        /// The link to the controller is down (reconnecting) or no fresh position could be read.
        DriverFault = 7,
        /// A camera's view is disturbed (occluded, moved, badly lit), so the arm cannot be watched.
        ViewDisturbed = 8,
        /// The goal images look like several poses: the training pairs nearest to them disagree.
        Ambiguous = 9,
        /// The goal lies where the cameras never filmed the arm: far from every training input or roadmap node.
        Unseen = 10,
        /// An obstacle the cameras see blocks every way to the goal.
        Blocked = 11,
    }
}

wire_enum! {
    /// Why an accepted goal ended before `Done`.
    AbortReason {
        Halted = 1,
        Diverged = 2,
        CameraLost = 3,
        DriverFault = 4,
        Preempted = 5,
        /// A camera's view became disturbed during the motion.
        ViewDisturbed = 6,
        /// An obstacle the cameras see came to lie on the path, and no way around it was found.
        Blocked = 7,
    }
}

wire_enum! {
    /// How the daemon runs.
    Mode { Live = 1, Sim = 2, DryRun = 3 }
}

wire_enum! {
    /// The arm as the daemon sees it.
    ArmState { Disconnected = 1, Idle = 2, Moving = 3, Halted = 4, Fault = 5 }
}

wire_enum! {
    /// The cameras as the daemon sees them.
    CameraState { Starting = 1, Streaming = 2, Lost = 3 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_round_trip_and_unknown_values_are_refused() {
        for &r in RejectReason::ALL {
            assert_eq!(RejectReason::try_from(r as u32), Ok(r));
        }
        for &a in AbortReason::ALL {
            assert_eq!(AbortReason::try_from(a as u32), Ok(a));
        }
        assert_eq!(GoalKind::try_from(0), Err(0));
        assert_eq!(GoalEvent::try_from(99), Err(99));
        assert_eq!(PixelCode::Mjpeg.name(), "Mjpeg");
    }
}
