//! The CRS driver's settings from the program's configuration: the driver
//! crate knows nothing of `Config`, so its arm model, line, driver and
//! simulator settings are built here, and so is the model of how long the
//! driver takes to execute a waypoint, which the planner times paths with.

use std::sync::Arc;
use std::time::Duration;

use anyhow::Context as _;
use visroad_crs::aci::Variant;
use visroad_crs::codec::{Command, PointName};
use visroad_crs::serialport::SerialPort as _;
use visroad_crs::settings::{STATUS_REPLY_BYTES, W2_REPLY_BYTES};
use visroad_crs::sim::{
    EstopOutput, Fault, PromptMode, SimController, SimSettings, Trigger, WorldFn,
};
use visroad_crs::transport::{FlowControl, Parity, StopBits, Transport};
use visroad_crs::{
    AciMode, ArmModel, Completion, Coupling, CrsArm, DeadlineModel, DriverSettings, JointSpec,
    LineSettings, Percent, PulseTable, Pulses, SerialTransport,
};

use crate::config::{
    AciConfig, AciReplyConfig, CompletionConfig, Config, EstopOutputConfig, FlowControlConfig,
    ParityConfig, PromptConfig,
};
use crate::kinematics;
use crate::plan::{ExecutionModel, Polling};

fn percent(v: u8) -> Percent {
    Percent::new(v).expect("validated with the config")
}

fn secs(s: f64) -> Duration {
    crate::config::seconds::from_validated(s)
}

/// Joints, pulse table and READY pose.
pub fn arm_model(cfg: &Config) -> anyhow::Result<ArmModel> {
    let joints = cfg
        .arm
        .joints
        .iter()
        .map(|j| JointSpec {
            name: j.name.clone(),
            min_deg: j.limits_deg[0],
            max_deg: j.limits_deg[1],
            max_speed_deg_s: j.max_speed_deg_s,
            max_accel_deg_s2: j.max_accel_deg_s2,
        })
        .collect();
    let couplings = cfg
        .crs
        .coupling
        .iter()
        .map(|c| Coupling {
            joint: c.joint,
            motor: c.motor,
            ratio: c.ratio,
        })
        .collect();
    let table = PulseTable::new(cfg.crs.pulses_per_deg.clone(), couplings)
        .context("crs.pulses_per_deg / crs.coupling")?;
    ArmModel::new(joints, table, cfg.crs.ready_deg.clone()).context("the CRS arm model")
}

/// How the driver behaves on the line.
pub fn driver_settings(cfg: &Config) -> DriverSettings {
    let c = &cfg.crs;
    let ms = Duration::from_millis;
    DriverSettings {
        baud: cfg.serial.baud,
        speed: percent(c.speed_percent),
        max_speed: percent(c.max_speed_percent),
        tolerance_deg: c.tolerance_deg,
        stable_deg: c.stable_deg,
        completion: match c.completion {
            CompletionConfig::StableW2 => Completion::StableW2,
            CompletionConfig::DoneFlags => Completion::DoneFlags,
        },
        aci: match c.aci {
            AciConfig::Off => AciMode::Off,
            AciConfig::Auto => AciMode::Auto,
            AciConfig::S4 => AciMode::S4,
            AciConfig::S5 => AciMode::S5,
        },
        probe_timeout: ms(c.probe_timeout_ms),
        handshake_step: ms(c.handshake_step_ms),
        query_timeout: ms(c.query_timeout_ms),
        config_timeout: ms(c.config_timeout_ms),
        home_timeout: secs(c.home_timeout_s),
        deadline: DeadlineModel {
            factor: c.deadline_factor,
            slack: secs(c.deadline_slack_s),
            cap: secs(c.deadline_cap_s),
        },
        min_poll: ms(c.min_poll_ms),
        position_max_age: ms(c.position_max_age_ms),
        stall_polls: c.stall_polls,
        halt_on_unsolicited: c.halt_on_unsolicited,
    }
}

/// The serial line, on `port`.
pub fn line_settings(cfg: &Config, port: &str) -> LineSettings {
    let s = &cfg.serial;
    LineSettings {
        port: port.to_string(),
        baud: s.baud,
        parity: match s.parity {
            ParityConfig::None => Parity::None,
            ParityConfig::Odd => Parity::Odd,
            ParityConfig::Even => Parity::Even,
        },
        stop_bits: if s.stop_bits == 2 {
            StopBits::Two
        } else {
            StopBits::One
        },
        flow_control: match s.flow_control {
            FlowControlConfig::None => FlowControl::None,
            FlowControlConfig::Software => FlowControl::Software,
            FlowControlConfig::Hardware => FlowControl::Hardware,
        },
        write_timeout: Duration::from_millis(s.write_timeout_ms),
    }
}

/// The simulated controller as `[crs.sim]` describes it.
pub fn sim_settings(cfg: &Config) -> anyhow::Result<SimSettings> {
    let s = &cfg.crs.sim;
    let mut sim = SimSettings::new(cfg.serial.baud, arm_model(cfg)?);
    sim.home_deg = s.home_deg.clone();
    sim.start_deg = s.start_deg.clone();
    sim.speed = percent(s.speed_percent);
    sim.echo = s.echo;
    sim.prompt = match s.prompt {
        PromptConfig::OnAccept => PromptMode::OnAccept,
        PromptConfig::OnFinish => PromptMode::OnFinish,
    };
    sim.estop_output = match s.estop_output {
        EstopOutputConfig::ErrorLine => EstopOutput::ErrorLine,
        EstopOutputConfig::Silent => EstopOutput::Silent,
    };
    sim.start_homed = s.start_homed;
    sim.start_limp = s.start_limp;
    sim.start_in_aci = s.start_in_aci;
    sim.aci_reply = match s.aci_reply {
        AciReplyConfig::S4 => Variant::S4,
        AciReplyConfig::S5 => Variant::S5,
    };
    sim.version = s.version.clone();
    sim.robot = s.robot.clone();
    sim.max_linear_speed = s.max_linear_speed_mm_s;
    sim.seed = cfg.seeds.crs_sim;
    Ok(sim)
}

/// The driver on the controller at `serial.port` (after any `--port`).
pub fn open_arm(cfg: &Config) -> anyhow::Result<CrsArm<SerialTransport>> {
    open_arm_with(cfg, |t| t)
}

/// [`open_arm`] over `wrap` of the port (e.g. a recording tap).
pub fn open_arm_with<T: Transport>(
    cfg: &Config,
    wrap: impl FnOnce(SerialTransport) -> T,
) -> anyhow::Result<CrsArm<T>> {
    let transport = SerialTransport::open(&line_settings(cfg, &cfg.serial.port))?;
    Ok(CrsArm::new(
        wrap(transport),
        arm_model(cfg)?,
        driver_settings(cfg),
    ))
}

/// The driver on an in-process simulated controller on a pseudo-terminal,
/// homed and powered (ready to move); it runs as long as the returned
/// controller lives.
pub fn sim_arm(cfg: &Config) -> anyhow::Result<(CrsArm<SerialTransport>, SimController)> {
    sim_arm_with(cfg, |t| t)
}

/// [`sim_arm`] over `wrap` of the pseudo-terminal (e.g. a recording tap).
pub fn sim_arm_with<T: Transport>(
    cfg: &Config,
    wrap: impl FnOnce(SerialTransport) -> T,
) -> anyhow::Result<(CrsArm<T>, SimController)> {
    let mut sim = sim_settings(cfg)?;
    sim.start_homed = true;
    sim.start_limp = false;
    sim.start_in_aci = false;
    let (controller, slave) = SimController::pair(sim, Some(world(cfg)))?;
    let silent_after = secs(cfg.crs.sim.silent_after_s);
    if !silent_after.is_zero() {
        controller
            .handle()
            .schedule(Trigger::after("W2", 1, silent_after), Fault::Silence);
    }
    tracing::info!(
        pty = slave.name().unwrap_or_default(),
        "in-process simulated controller"
    );
    let transport = SerialTransport::from_port(slave, line_settings(cfg, "").write_timeout);
    let arm = CrsArm::new(wrap(transport), arm_model(cfg)?, driver_settings(cfg));
    Ok((arm, controller))
}

/// `W2`'s WORLD row for the simulated controller: the tool tip from the
/// simulator's kinematics in mm. The orientation columns print as zero
/// (the forward kinematics gives positions only; the driver reads none of them).
pub fn world(cfg: &Config) -> WorldFn {
    let arm = cfg.arm.clone();
    Arc::new(move |q: &[f64]| {
        let tip = kinematics::forward(&arm, q).tip;
        [
            tip.x * 1000.0,
            tip.y * 1000.0,
            tip.z * 1000.0,
            0.0,
            0.0,
            0.0,
        ]
    })
}

/// How the CRS driver configured in `cfg` executes waypoints: at its SPEED,
/// a `POINT` and a `MOVE` each, then polls a poll period apart until the
/// move counts as done (stable `W2` over two polls, or `STATUS` DONE flags
/// and one `W2`).
pub fn execution_model(cfg: &Config) -> anyhow::Result<ExecutionModel> {
    let settings = driver_settings(cfg);
    let arm = arm_model(cfg)?;
    // The longest POINT line: every joint at its farthest limit.
    let far: Vec<f64> = cfg
        .arm
        .joints
        .iter()
        .map(|j| {
            if j.limits_deg[0].abs() > j.limits_deg[1].abs() {
                j.limits_deg[0]
            } else {
                j.limits_deg[1]
            }
        })
        .collect();
    let name = PointName::new("WP000").expect("static name");
    let pulses: Vec<Pulses> = arm.pulses.to_pulses(&far);
    let point = Command::Point {
        name: name.clone(),
        pulses,
    }
    .encode()
    .context("encoding a POINT for the duration estimate")?;
    let moving = Command::Move(name).encode().context("encoding a MOVE")?;
    // Each command's echo comes back as it is sent; the reply ends "\r\n>>".
    let prompt = 4;
    let secs = |bytes: usize| settings.transfer_time(bytes).as_secs_f64();
    let (read_s, confirm_polls) = match settings.completion {
        Completion::StableW2 => (secs(W2_REPLY_BYTES), 1),
        Completion::DoneFlags => (secs(STATUS_REPLY_BYTES + W2_REPLY_BYTES), 0),
    };
    let polling = Polling {
        command_s: secs(point.len() + moving.len() + 2 * prompt),
        poll_s: settings.poll_period().as_secs_f64(),
        read_s,
        confirm_polls,
    };
    Ok(ExecutionModel::new(
        &cfg.arm,
        f64::from(settings.speed.get()),
        polling,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_config_builds_every_setting() {
        let cfg = Config::embedded().unwrap();
        let model = arm_model(&cfg).unwrap();
        assert_eq!(model.axes(), cfg.arm.joints.len());
        model
            .check(&cfg.arm.full_joints(&[10.0, 20.0, -30.0]))
            .unwrap();
        assert!(
            model
                .check(&cfg.arm.full_joints(&[10.0, 95.0, -30.0]))
                .is_err()
        );
        let d = driver_settings(&cfg);
        assert_eq!((d.baud, d.speed.get(), d.max_speed.get()), (38400, 20, 50));
        assert_eq!(line_settings(&cfg, "/dev/null").parity, Parity::None);
        let sim = sim_settings(&cfg).unwrap();
        assert!(!sim.start_homed && sim.prompt == PromptMode::OnAccept);
        // Straight up: the tip sits above the base at the arm's full height.
        let w = world(&cfg)(&[0.0; 6]);
        let l = &cfg.arm.links;
        let h = (l.base_m + l.upper_arm_m + l.forearm_m + l.tool_m) * 1000.0;
        assert!(w[0].abs() < 1e-9 && (w[2] - h).abs() < 1e-6, "{w:?}");
    }
}
