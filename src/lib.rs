//! visroad: moves a CRS robot arm by sight.
//!
//! Two fixed cameras watch the arm; silhouettes of each frame pair are
//! projected to a feature vector, reduced, and regressed to joint angles; a
//! roadmap of seen configurations plans the path, and the CRS driver
//! executes it while the cameras watch.
//!
//! Layout, one module per stage:
//! - [`config`]: the TOML configuration and its validation;
//! - [`kinematics`]: the arm model (forward kinematics, collisions);
//! - [`sim`]: the simulator (rendered camera views, motion profiles);
//! - [`dataset`]: the image-folder dataset format and synthesis;
//! - [`plan`]: roadmaps, obstacles and waypoints;
//! - [`imageio`]: PNG in and out;
//! - [`input_file`]: the files a user names, opened only when regular;
//! - [`learn`]: reducers, GP regression, the model file;
//! - [`record`]: MCAP recordings (write, read, play back, convert to datasets);
//! - [`vision`]: frames to silhouettes to the feature vector `y`;
//! - [`rig`]: the arm and the cameras, real or simulated, opened in one place;
//! - [`bundle`]: a model file as planning uses it (model, config, roadmap);
//! - [`experiment`]: fitting and scoring methods on dataset splits (`eval`, `train`);
//! - [`daemon`]: the online daemon (threads, IPC, supervision).
//!
//! Modules import downward in this list: drivers (the `visroad-*` crates)
//! know nothing of this crate; the command line is the binary's own
//! (`src/cli`), and nothing here imports it.

pub mod bundle;
pub mod config;
pub mod cpu_clock;
pub mod daemon;
pub mod dataset;
pub mod error;
pub mod experiment;
pub mod imageio;
pub mod input_file;
pub mod kinematics;
pub mod learn;
pub mod plan;
pub mod record;
pub mod rig;
pub mod sim;
pub mod vision;
