//! The integration tests, one binary so that `make test` links once: the
//! `visroad` binary on the simulator (datasets, learning, planning,
//! recordings, the daemon over IPC, the arm on a pseudo-terminal) and the
//! installed systemd units. Shared set-up is in [`common`].

mod arm_cli;
mod bad_input;
mod cli_config;
mod cli_dataset;
mod cli_docs;
mod cli_learn;
mod cli_plan;
mod cli_record;
mod collect;
mod common;
mod crs_conformance;
mod daemon_bridge;
mod daemon_gating;
mod daemon_halts;
mod daemon_ipc;
mod daemon_live;
mod daemon_obstacle;
mod daemon_ros2;
mod daemon_sim;
mod daemon_view;
mod frame_sources;
mod hardening;
mod live_obstacles;
mod motion_timing;
mod python_client;
mod sim_coverage;
mod systemd_units;
