//! Where the daemon's threads hand what they see and do, for whoever
//! listens: the recording (`--record`), the live view (`live.address`) and
//! the ROS 2 bridge (`ros2.enabled`). Any may be absent; nothing here ever
//! blocks the caller.

use visroad_camera::GrayImage;
use visroad_camera::clock::monotonic_ns;
use visroad_camera::pairing::Pair;
use visroad_crs::Waypoint;
use visroad_ipc::{GoalResponse, StatusMsg};

use super::estimator::Estimate;
use super::live::{LiveFeed, LiveItem};
use super::recorder::{RecordItem, Recorder};
use super::ros2::Ros2Feed;
use super::serial::Reading;
use super::session::Event;

/// The listeners, cheap to clone into every thread.
#[derive(Debug, Clone, Default)]
pub struct Taps {
    pub recorder: Option<Recorder>,
    pub live: Option<LiveFeed>,
    pub ros2: Option<Ros2Feed>,
}

impl Taps {
    /// A frame pair and the silhouettes made of it: the live view takes a
    /// copy when it is due one, the recording the frames themselves.
    pub fn pair(&self, pair: Pair, masks: [&GrayImage; 2]) {
        if let Some(live) = &self.live {
            let t_ns = pair.frames[0].t_ns.max(pair.frames[1].t_ns);
            if live.wants_pair(t_ns) {
                live.send(LiveItem::Pair {
                    frames: Box::new(pair.frames.clone()),
                    masks: Box::new(masks.map(Clone::clone)),
                    t_ns,
                });
            }
        }
        if let Some(r) = &self.recorder {
            let [f0, f1] = pair.frames;
            r.record(RecordItem::Frame { cam: 0, frame: f0 });
            r.record(RecordItem::Frame { cam: 1, frame: f1 });
        }
    }

    /// `event`, to each listener.
    fn event(&self, event: Event) {
        if let Some(ros2) = &self.ros2 {
            ros2.send(&event);
        }
        if let Some(live) = &self.live {
            live.send(LiveItem::Event(event.clone()));
        }
        if let Some(r) = &self.recorder {
            r.record(RecordItem::Event(event));
        }
    }

    pub fn estimate(&self, e: &Estimate) {
        self.event(Event::Estimate(e.clone()));
    }

    /// A position reading of every axis.
    pub fn joints(&self, reading: &Reading) {
        self.event(Event::Joints(reading.clone()));
    }

    /// A plan as it goes to the controller.
    pub fn plan(&self, plan_id: u64, waypoints: &[Waypoint]) {
        self.event(Event::Plan {
            t_ns: monotonic_ns(),
            plan_id,
            waypoints: waypoints.to_vec(),
        });
    }

    /// A response to a goal, as it goes to the client.
    pub fn goal(&self, response: &GoalResponse) {
        self.event(Event::Goal {
            t_ns: monotonic_ns(),
            response: Box::new(*response),
        });
    }

    pub fn status(&self, status: &StatusMsg) {
        self.event(Event::Status(Box::new(*status)));
    }
}
