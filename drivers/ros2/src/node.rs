//! One ROS 2 node with the daemon's topics under a namespace:
//! `joint_states` and `estimate` (JointState out), `goal` (JointTrajectory
//! in) and `goal_status` (String out). Publishing never blocks the caller
//! for long: the topics keep the last few messages (reliable, volatile, as
//! ROS 2's defaults), and a subscriber that falls behind loses the oldest.

use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};

use crate::msgs::{JointState, JointTrajectory};

/// What went wrong creating or using the node.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    #[error("ROS 2 {what}: {message}")]
    Dds { what: &'static str, message: String },
    #[error("ROS 2 namespace `{0}`: expected an absolute name such as /visroad")]
    Namespace(String),
}

/// For `map_err`: the crate's error, named by what was being done.
fn dds<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> Ros2Error {
    move |e| Ros2Error::Dds {
        what,
        message: format!("{e:?}"),
    }
}

/// Where the node lives.
#[derive(Debug, Clone)]
pub struct Ros2Options {
    /// The DDS domain (`ROS_DOMAIN_ID`), 0..=232.
    pub domain_id: u16,
    /// The node's and its topics' namespace, such as `/visroad`.
    pub namespace: String,
    /// The node's name.
    pub node_name: String,
}

/// The topics' full names, for logs and documentation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    pub joint_states: String,
    pub estimate: String,
    pub goal: String,
    pub goal_status: String,
}

impl Topics {
    pub fn under(namespace: &str) -> Self {
        let ns = namespace.trim_end_matches('/');
        Self {
            joint_states: format!("{ns}/{}", JOINT_STATES.0),
            estimate: format!("{ns}/{}", ESTIMATE.0),
            goal: format!("{ns}/{}", GOAL.0),
            goal_status: format!("{ns}/{}", GOAL_STATUS.0),
        }
    }
}

/// A node with the daemon's publishers and its goal subscription.
pub struct Ros2Node {
    joint_states: Publisher<JointState>,
    estimate: Publisher<JointState>,
    goal_status: Publisher<String>,
    goal: Subscription<JointTrajectory>,
    topics: Topics,
    // Dropped last: dropping the node shuts the participant down.
    _node: Node,
}

/// The other side, for a client program (and the tests): subscribes to
/// what [`Ros2Node`] publishes and publishes goals.
pub struct Ros2Client {
    joint_states: Subscription<JointState>,
    estimate: Subscription<JointState>,
    goal_status: Subscription<String>,
    goal: Publisher<JointTrajectory>,
    topics: Topics,
    _node: Node,
}

fn qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// The topics: base name, message package and type.
const JOINT_STATES: (&str, &str, &str) = ("joint_states", "sensor_msgs", "JointState");
const ESTIMATE: (&str, &str, &str) = ("estimate", "sensor_msgs", "JointState");
const GOAL_STATUS: (&str, &str, &str) = ("goal_status", "std_msgs", "String");
const GOAL: (&str, &str, &str) = ("goal", "trajectory_msgs", "JointTrajectory");

/// A node in `options`' domain and namespace, making the topics' endpoints.
struct Endpoints {
    node: Node,
    ns: String,
}

impl Endpoints {
    fn new(options: &Ros2Options) -> Result<Self, Ros2Error> {
        let ns = options.namespace.trim_end_matches('/').to_string();
        if !ns.starts_with('/') || ns.len() < 2 {
            return Err(Ros2Error::Namespace(options.namespace.clone()));
        }
        let context = Context::with_options(ContextOptions::new().domain_id(options.domain_id))
            .map_err(dds("domain participant"))?;
        let name = NodeName::new(&ns, &options.node_name).map_err(dds("node name"))?;
        let node = context
            .new_node(name, NodeOptions::new().enable_rosout(false))
            .map_err(dds("node"))?;
        Ok(Self { node, ns })
    }

    fn name(&self, base: &str) -> Result<Name, Ros2Error> {
        Name::new(&self.ns, base).map_err(dds("topic name"))
    }

    fn publisher<D: serde::Serialize>(
        &mut self,
        (base, pkg, ty): (&str, &str, &str),
    ) -> Result<Publisher<D>, Ros2Error> {
        let name = self.name(base)?;
        let topic = self
            .node
            .create_topic(&name, MessageTypeName::new(pkg, ty), &qos())
            .map_err(dds("topic"))?;
        self.node
            .create_publisher(&topic, None)
            .map_err(dds("publisher"))
    }

    fn subscription<D: 'static>(
        &mut self,
        (base, pkg, ty): (&str, &str, &str),
    ) -> Result<Subscription<D>, Ros2Error> {
        let name = self.name(base)?;
        let topic = self
            .node
            .create_topic(&name, MessageTypeName::new(pkg, ty), &qos())
            .map_err(dds("topic"))?;
        self.node
            .create_subscription(&topic, None)
            .map_err(dds("subscription"))
    }
}

fn take<D: serde::de::DeserializeOwned + 'static>(
    s: &Subscription<D>,
    what: &'static str,
) -> Result<Option<D>, Ros2Error> {
    s.take().map(|m| m.map(|(msg, _)| msg)).map_err(dds(what))
}

fn publish<D: serde::Serialize + std::fmt::Debug>(
    p: &Publisher<D>,
    msg: D,
    what: &'static str,
) -> Result<(), Ros2Error> {
    p.publish(msg).map_err(dds(what))
}

impl Ros2Node {
    /// Joins `options.domain_id` and creates the topics.
    pub fn new(options: &Ros2Options) -> Result<Self, Ros2Error> {
        let mut e = Endpoints::new(options)?;
        Ok(Self {
            joint_states: e.publisher(JOINT_STATES)?,
            estimate: e.publisher(ESTIMATE)?,
            goal_status: e.publisher(GOAL_STATUS)?,
            goal: e.subscription(GOAL)?,
            topics: Topics::under(&e.ns),
            _node: e.node,
        })
    }

    pub fn topics(&self) -> &Topics {
        &self.topics
    }

    /// The controller's reading.
    pub fn publish_joint_states(&self, msg: JointState) -> Result<(), Ros2Error> {
        publish(&self.joint_states, msg, "publishing joint_states")
    }

    /// The cameras' estimate.
    pub fn publish_estimate(&self, msg: JointState) -> Result<(), Ros2Error> {
        publish(&self.estimate, msg, "publishing estimate")
    }

    /// A goal's progress, one JSON document per message.
    pub fn publish_goal_status(&self, text: String) -> Result<(), Ros2Error> {
        publish(&self.goal_status, text, "publishing goal_status")
    }

    /// The next goal received, if any (never waits).
    pub fn take_goal(&self) -> Result<Option<JointTrajectory>, Ros2Error> {
        take(&self.goal, "reading goal")
    }
}

impl Ros2Client {
    /// Joins `options.domain_id` and subscribes to the daemon's topics.
    pub fn new(options: &Ros2Options) -> Result<Self, Ros2Error> {
        let mut e = Endpoints::new(options)?;
        Ok(Self {
            joint_states: e.subscription(JOINT_STATES)?,
            estimate: e.subscription(ESTIMATE)?,
            goal_status: e.subscription(GOAL_STATUS)?,
            goal: e.publisher(GOAL)?,
            topics: Topics::under(&e.ns),
            _node: e.node,
        })
    }

    pub fn topics(&self) -> &Topics {
        &self.topics
    }

    /// The next controller reading received, if any (never waits).
    pub fn take_joint_states(&self) -> Result<Option<JointState>, Ros2Error> {
        take(&self.joint_states, "reading joint_states")
    }

    /// The next estimate received, if any (never waits).
    pub fn take_estimate(&self) -> Result<Option<JointState>, Ros2Error> {
        take(&self.estimate, "reading estimate")
    }

    /// The next goal status received, if any (never waits).
    pub fn take_goal_status(&self) -> Result<Option<String>, Ros2Error> {
        take(&self.goal_status, "reading goal_status")
    }

    /// Sends a goal (the daemon takes the last point; no points: halt).
    pub fn publish_goal(&self, goal: JointTrajectory) -> Result<(), Ros2Error> {
        publish(&self.goal, goal, "publishing goal")
    }
}
