//! Whether a camera still sees the scene its background model was built
//! for. A moved camera turns every edge of the room into foreground, a
//! covered or blinded one the whole frame; either way the silhouette says
//! nothing about the arm and the estimate built on it must not steer it.
//! The verdict is a small sans-IO state machine over each frame's
//! foreground share, the foreground share of the background's textured
//! pixels (where a shift of a few pixels shows first: [`EdgeProbe`]), and
//! the capture time, like the daemon's `DivergenceWatch`.

use std::fmt;

use super::planes::Planes;
use crate::config::HealthConfig;

/// Every STEP-th pixel is a candidate probe.
const PROBE_STEP: usize = 5;
/// A probe's background must change by more than this (sum over channels
/// per channel, central differences) across it.
const PROBE_GRADIENT: u32 = 24;

/// The textured pixels of a background frame: an arm covers about its own
/// share of them, a moved camera nearly all.
#[derive(Debug, Clone, Default)]
pub struct EdgeProbe {
    pixels: Vec<u32>,
}

impl EdgeProbe {
    /// Probes of `background`: sampled pixels whose horizontal plus
    /// vertical central difference exceeds the threshold.
    pub fn new(background: &Planes) -> Self {
        let (w, h) = (background.width() as usize, background.height() as usize);
        let ch = background.channels() as u32;
        let at = |x: usize, y: usize| background.sum_at(y * w + x) as i64;
        let pixels = (0..w * h)
            .step_by(PROBE_STEP)
            .filter(|&i| {
                let (x, y) = (i % w, i / w);
                if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                    return false;
                }
                let g = (at(x + 1, y) - at(x - 1, y)).abs() + (at(x, y + 1) - at(x, y - 1)).abs();
                g as u32 > PROBE_GRADIENT * ch
            })
            .map(|i| i as u32)
            .collect();
        Self { pixels }
    }

    /// Share of the probes set in `mask` (0 without probes).
    pub fn share(&self, mask: &[u8]) -> f64 {
        if self.pixels.is_empty() {
            return 0.0;
        }
        let set = self
            .pixels
            .iter()
            .filter(|&&i| mask[i as usize] != 0)
            .count();
        set as f64 / self.pixels.len() as f64
    }
}

/// Why a view is not to be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DisturbanceReason {
    /// Most of the frame is foreground (covered, blinded, moved far).
    Flooded,
    /// More foreground than any arm silhouette, over the frame or over its
    /// textured pixels, for longer than `hold_s` (moved a little, a person
    /// in view).
    ImplausibleSilhouette,
}

/// One camera's verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViewHealth {
    Healthy,
    Disturbed {
        reason: DisturbanceReason,
        /// Foreground share (of the frame, or of its textured pixels,
        /// whichever decided it; 0..1).
        foreground: f64,
        /// Capture time (ns) of the first frame of the disturbance.
        since_ns: u64,
    },
}

impl ViewHealth {
    pub fn is_healthy(&self) -> bool {
        matches!(self, Self::Healthy)
    }
}

impl fmt::Display for ViewHealth {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Healthy => write!(f, "healthy"),
            Self::Disturbed {
                reason, foreground, ..
            } => {
                let pct = 100.0 * foreground;
                match reason {
                    DisturbanceReason::Flooded => write!(
                        f,
                        "{pct:.0}% of the view is foreground: camera covered, blinded or moved"
                    ),
                    DisturbanceReason::ImplausibleSilhouette => write!(
                        f,
                        "{pct:.0}% of the view (or of its textured part) is foreground, more than the arm covers, for longer than vision.health.hold_s: camera moved or view obstructed"
                    ),
                }
            }
        }
    }
}

/// The state machine of one camera.
#[derive(Debug, Clone)]
pub struct HealthMonitor {
    cfg: HealthConfig,
    state: ViewHealth,
    /// Start of the current run of frames above `max_silhouette`.
    over_since: Option<u64>,
    /// Start of the current run of sane frames while disturbed.
    sane_since: Option<u64>,
}

impl HealthMonitor {
    pub fn new(cfg: &HealthConfig) -> Self {
        Self {
            cfg: *cfg,
            state: ViewHealth::Healthy,
            over_since: None,
            sane_since: None,
        }
    }

    pub fn state(&self) -> ViewHealth {
        self.state
    }

    /// The verdict after a frame captured at `t_ns` whose silhouette covers
    /// `foreground` of the view and `textured` of its textured pixels.
    pub fn observe_frame(&mut self, foreground: f64, textured: f64, t_ns: u64) -> ViewHealth {
        if foreground > self.cfg.max_foreground {
            self.observe(foreground, t_ns)
        } else {
            self.observe(foreground.max(textured.min(self.cfg.max_foreground)), t_ns)
        }
    }

    /// The verdict after a frame captured at `t_ns` whose silhouette covers
    /// `foreground` of the view.
    pub fn observe(&mut self, foreground: f64, t_ns: u64) -> ViewHealth {
        let hold_ns = (self.cfg.hold_s * 1e9) as u64;
        let disturbed = |reason, since_ns| ViewHealth::Disturbed {
            reason,
            foreground,
            since_ns,
        };
        let since = match self.state {
            ViewHealth::Disturbed { since_ns, .. } => since_ns,
            ViewHealth::Healthy => t_ns,
        };
        if foreground > self.cfg.max_foreground {
            self.sane_since = None;
            self.over_since.get_or_insert(t_ns);
            self.state = disturbed(DisturbanceReason::Flooded, since);
        } else if foreground > self.cfg.max_silhouette {
            self.sane_since = None;
            let start = *self.over_since.get_or_insert(t_ns);
            if t_ns - start.min(t_ns) >= hold_ns || !self.state.is_healthy() {
                let since = if self.state.is_healthy() {
                    start
                } else {
                    since
                };
                self.state = disturbed(DisturbanceReason::ImplausibleSilhouette, since);
            }
        } else {
            self.over_since = None;
            if !self.state.is_healthy() {
                let start = *self.sane_since.get_or_insert(t_ns);
                if t_ns - start.min(t_ns) >= hold_ns {
                    self.state = ViewHealth::Healthy;
                    self.sane_since = None;
                }
            }
        }
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn monitor() -> HealthMonitor {
        HealthMonitor::new(&HealthConfig {
            max_foreground: 0.6,
            max_silhouette: 0.3,
            hold_s: 0.5,
        })
    }

    #[test]
    fn a_flooded_view_is_disturbed_at_once_and_recovers_after_the_hold() {
        let mut m = monitor();
        assert!(m.observe(0.1, 0).is_healthy());
        let v = m.observe(0.9, 33 * MS);
        assert!(matches!(
            v,
            ViewHealth::Disturbed {
                reason: DisturbanceReason::Flooded,
                since_ns,
                ..
            } if since_ns == 33 * MS
        ));
        assert!(v.to_string().contains("90%"), "{v}");
        // Sane again, but not for long enough yet.
        assert!(!m.observe(0.1, 100 * MS).is_healthy());
        assert!(!m.observe(0.1, 500 * MS).is_healthy());
        assert!(m.observe(0.1, 600 * MS).is_healthy());
    }

    #[test]
    fn a_large_silhouette_must_last_before_it_counts() {
        let mut m = monitor();
        for t in 0..15 {
            assert!(m.observe(0.4, t * 33 * MS).is_healthy(), "frame {t}");
        }
        let v = m.observe(0.4, 16 * 33 * MS);
        assert!(matches!(
            v,
            ViewHealth::Disturbed {
                reason: DisturbanceReason::ImplausibleSilhouette,
                since_ns: 0,
                ..
            }
        ));
        // A short spike resets nothing once sane frames start again.
        let mut m = monitor();
        for t in 0..10 {
            m.observe(0.4, t * 33 * MS);
        }
        assert!(m.observe(0.1, 330 * MS).is_healthy());
        assert!(m.observe(0.4, 363 * MS).is_healthy());
    }
}
