//! The simulated controller's interpreter, free of I/O: bytes in at their
//! arrival times, bytes out, time-driven motion. Speaks Profile N: echo,
//! `\r\n`-led output lines, the `\r\n>>` prompt, and the captured `W2` and
//! `STATUS` layouts (through the same codec the driver reads them with).

use std::collections::{HashMap, VecDeque};
use std::time::{Duration, Instant};

use super::aci::AciSide;
use super::faults::{ByteFaults, Fault, Trigger};
use super::joints::JointMotion;
use super::{EstopOutput, PromptMode, SimSettings, WorldFn};
use crate::codec::{Command, ErrorLine, MAX_LINE, PointName, Status, W2};
use crate::fixtures::errors;
use crate::motion::SyncMove;
use crate::units::Percent;

/// One line the controller received.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    /// When the line was executed (later than its arrival while the
    /// prompt was held back).
    pub at: Instant,
    /// When its CR arrived.
    pub arrived: Instant,
    pub line: String,
    /// The line as a command, when it is one.
    pub command: Option<Command>,
    /// False when the controller was silent (the line was read, not run).
    pub executed: bool,
}

/// Why the prompt is held back.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Block {
    Until(Instant),
    MotionDone,
}

type Outcome = Result<Vec<String>, (u16, &'static str)>;

pub struct Machine {
    s: SimSettings,
    world: Option<WorldFn>,
    aci: Option<AciSide>,
    joints: Vec<JointMotion>,
    homing: bool,
    homed: bool,
    limp: bool,
    speed: Percent,
    points: HashMap<PointName, Vec<i64>>,
    last_error: Option<ErrorLine>,
    line: Vec<u8>,
    blocked: Option<Block>,
    /// Bytes typed ahead while the prompt is held, with their arrival.
    held: VecDeque<(u8, Instant)>,
    out: Vec<u8>,
    unsolicited: VecDeque<String>,
    timed: Vec<(Instant, Fault)>,
    triggers: Vec<(Trigger, Fault)>,
    counts: HashMap<String, usize>,
    log: Vec<Received>,
    pub faults: ByteFaults,
}

impl Machine {
    pub fn new(s: SimSettings, world: Option<WorldFn>, now: Instant) -> Self {
        let joints = s
            .start_deg
            .iter()
            .map(|&p| JointMotion::hold(now, p))
            .collect();
        Self {
            aci: s.start_in_aci.then(AciSide::new),
            joints,
            homing: false,
            homed: s.start_homed,
            limp: s.start_limp,
            speed: s.speed,
            points: HashMap::new(),
            last_error: None,
            line: Vec::new(),
            blocked: None,
            held: VecDeque::new(),
            out: Vec::new(),
            unsolicited: VecDeque::new(),
            timed: Vec::new(),
            triggers: Vec::new(),
            counts: HashMap::new(),
            log: Vec::new(),
            faults: ByteFaults::default(),
            world,
            s,
        }
    }

    /// The true joint angles at `now`, degrees.
    pub fn joints_deg(&self, now: Instant) -> Vec<f64> {
        self.joints.iter().map(|j| j.position(now)).collect()
    }

    /// Each joint's `DONE` flag at `now`.
    pub fn done(&self, now: Instant) -> Vec<bool> {
        self.joints.iter().map(|j| j.done(now)).collect()
    }

    pub fn homed(&self) -> bool {
        self.homed
    }

    pub fn limp(&self) -> bool {
        self.limp
    }

    pub fn log(&self) -> &[Received] {
        &self.log
    }

    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    /// Whether anything time-driven is pending (motion, held prompt, faults).
    pub fn active(&self, now: Instant) -> bool {
        self.blocked.is_some()
            || !self.timed.is_empty()
            || !self.unsolicited.is_empty()
            || self.joints.iter().any(|j| !j.done(now))
    }

    pub fn schedule(&mut self, trigger: Trigger, fault: Fault) {
        self.triggers.push((trigger, fault));
    }

    pub fn apply(&mut self, fault: Fault, now: Instant) {
        tracing::debug!(?fault, "simulated controller: fault");
        match fault {
            Fault::EStop => self.estop(now),
            Fault::DropBytes(p) => self.faults.drop_out = p,
            Fault::GarbleOutput(p) => self.faults.garble_out = p,
            Fault::GarbleInput(p) => self.faults.garble_in = p,
            Fault::Silence => self.faults.silent = true,
            Fault::Unsolicited(text) => self.unsolicited.push_back(text),
            Fault::SlowPrompt(d) => self.faults.prompt_delay = d,
            Fault::LatePromptOnce(d) => self.faults.prompt_delay_once = d,
            Fault::NotHomed => {
                self.homed = false;
                self.homing = false;
            }
            Fault::Clear => self.faults = ByteFaults::default(),
        }
    }

    fn estop(&mut self, now: Instant) {
        for j in &mut self.joints {
            *j = j.stop(now);
        }
        self.limp = true;
        self.homing = false;
        self.set_error(errors::ESTOP);
        if self.s.estop_output == EstopOutput::ErrorLine {
            let line = self.last_error.as_ref().expect("just set").to_string();
            if self.blocked == Some(Block::MotionDone) {
                self.emit_line(&line);
            } else {
                self.unsolicited.push_back(line);
            }
        }
    }

    fn set_error(&mut self, (code, text): (u16, &str)) {
        self.last_error = Some(ErrorLine {
            code,
            text: text.to_string(),
        });
    }

    fn emit_line(&mut self, line: &str) {
        self.out.extend_from_slice(b"\r\n");
        self.out.extend_from_slice(line.as_bytes());
    }

    fn prompt(&mut self) {
        self.out.extend_from_slice(b"\r\n>>");
    }

    /// One received byte, at its arrival time.
    pub fn on_byte(&mut self, b: u8, at: Instant) {
        if let Some(aci) = &mut self.aci {
            if aci.on_byte(b, self.s.aci_reply, &mut self.out) {
                self.aci = None;
            }
            return;
        }
        if self.blocked.is_some() {
            self.held.push_back((b, at));
            if b == b'\r' {
                self.halt_if_held_halt(at);
            }
            return;
        }
        self.take_byte(b, at, at);
    }

    /// While the prompt is held for a move, a typed-ahead `HALT` still
    /// stops the arm (assumption: confirm on hardware).
    fn halt_if_held_halt(&mut self, at: Instant) {
        let text: Vec<u8> = self.held.iter().map(|&(b, _)| b).collect();
        let last = text[..text.len() - 1]
            .rsplit(|&c| c == b'\r')
            .next()
            .unwrap_or_default();
        if String::from_utf8_lossy(last)
            .trim()
            .eq_ignore_ascii_case("HALT")
        {
            self.brake_all(at);
        }
    }

    fn take_byte(&mut self, b: u8, at: Instant, arrived: Instant) {
        match b {
            b'\r' => {
                let text = String::from_utf8_lossy(&self.line).into_owned();
                self.line.clear();
                self.execute(&text, at, arrived);
            }
            0x08 | 0x7f => self.backspace(),
            0x20..=0x7e if self.line.len() < 2 * MAX_LINE => {
                self.line.push(b);
                if self.s.echo && !self.faults.silent {
                    self.out.push(b);
                }
            }
            _ => {}
        }
    }

    /// Rubs out the last typed character, on screen too.
    fn backspace(&mut self) {
        if self.line.pop().is_some() && self.s.echo && !self.faults.silent {
            self.out.extend_from_slice(b"\x08 \x08");
        }
    }

    fn execute(&mut self, text: &str, at: Instant, arrived: Instant) {
        let command = Command::parse(text).ok();
        let executed = !self.faults.silent;
        self.log.push(Received {
            at,
            arrived,
            line: text.to_string(),
            command: command.clone(),
            executed,
        });
        if !executed {
            return;
        }
        let word = text
            .split_whitespace()
            .next()
            .unwrap_or("")
            .to_ascii_uppercase();
        let n = {
            let c = self.counts.entry(word.clone()).or_default();
            *c += 1;
            *c
        };
        let fired: Vec<Fault> = self
            .triggers
            .iter()
            .filter(|(t, _)| t.word == word && t.nth == n)
            .map(|(t, f)| {
                self.timed.push((at + t.delay, f.clone()));
                f.clone()
            })
            .collect();
        if !fired.is_empty() {
            self.triggers
                .retain(|(t, _)| !(t.word == word && t.nth == n));
        }
        let outcome = if text.len() > MAX_LINE {
            Err(errors::COMMAND)
        } else {
            match &command {
                Some(c) => self.run(c, at),
                None => Err(errors::COMMAND),
            }
        };
        match outcome {
            Ok(lines) => {
                for l in &lines {
                    self.emit_line(l);
                }
            }
            Err(e) => {
                self.set_error(e);
                let line = self.last_error.as_ref().expect("just set").to_string();
                self.emit_line(&line);
            }
        }
        let waits_for_motion = self.s.prompt == PromptMode::OnFinish
            && command.as_ref().is_some_and(Command::moves)
            && !self.done(at).iter().all(|&d| d);
        if waits_for_motion {
            self.blocked = Some(Block::MotionDone);
        } else {
            self.finish_prompt(at);
        }
    }

    fn finish_prompt(&mut self, at: Instant) {
        let delay = self.faults.take_prompt_delay();
        if delay.is_zero() {
            self.prompt();
        } else {
            self.blocked = Some(Block::Until(at + delay));
        }
    }

    fn run(&mut self, c: &Command, now: Instant) -> Outcome {
        match c {
            Command::Empty | Command::Nohelp => Ok(vec![]),
            Command::Status => Ok(self.status(now).lines()),
            Command::W2 => Ok(self.w2(now).lines()),
            Command::Speed(p) => {
                self.speed = *p;
                Ok(vec![])
            }
            Command::Joint { axis, delta } => {
                let j = usize::from(*axis);
                if j == 0 || j > self.joints.len() {
                    return Err(errors::COMMAND);
                }
                let mut target = self.joints_deg(now);
                target[j - 1] = self.joints[j - 1].position(now) + delta.0;
                self.start_move(&target, now, true)
            }
            Command::Point { name, pulses } => {
                if pulses.len() != self.joints.len() {
                    return Err(errors::COMMAND);
                }
                self.points
                    .insert(name.clone(), pulses.iter().map(|p| p.0).collect());
                Ok(vec![])
            }
            Command::Move(name) => {
                let pulses = self.points.get(name).ok_or(errors::NO_POINT)?;
                let target = self.s.model.pulses.to_degrees(pulses);
                self.start_move(&target, now, true)
            }
            Command::Ready => {
                let target = self.s.model.ready_deg.clone();
                self.start_move(&target, now, true)
            }
            Command::Home => {
                if self.limp {
                    return Err(errors::ARM_POWER);
                }
                let target = self.s.home_deg.clone();
                self.homing = true;
                self.start_move(&target, now, false)
            }
            Command::Limp => {
                for j in &mut self.joints {
                    *j = j.stop(now);
                }
                self.limp = true;
                self.homing = false;
                Ok(vec![])
            }
            Command::Nolimp => {
                // Assumption: restoring arm power also clears an e-stop.
                self.limp = false;
                Ok(vec![])
            }
            Command::Halt => {
                self.brake_all(now);
                Ok(vec![])
            }
        }
    }

    fn brake_all(&mut self, now: Instant) {
        for (j, spec) in self.joints.iter_mut().zip(&self.s.model.joints) {
            *j = j.brake(now, spec.max_accel_deg_s2);
        }
        self.homing = false;
    }

    fn start_move(&mut self, target: &[f64], now: Instant, needs_home: bool) -> Outcome {
        if self.limp {
            return Err(errors::ARM_POWER);
        }
        if needs_home && !self.homed {
            return Err(errors::NOT_HOMED);
        }
        if self.s.model.check(target).is_err() {
            return Err(errors::JOINT_LIMIT);
        }
        // The C500 interpolates a move's joints together (crate::motion).
        let f = self.speed.fraction();
        let specs = &self.s.model.joints;
        let speed: Vec<f64> = specs.iter().map(|j| j.max_speed_deg_s * f).collect();
        let accel: Vec<f64> = specs.iter().map(|j| j.max_accel_deg_s2).collect();
        let from = self.joints_deg(now);
        let profiles = SyncMove::new(&from, target, &speed, &accel).joint_profiles();
        for (j, p) in self.joints.iter_mut().zip(profiles) {
            *j = j.along(now, p);
        }
        Ok(vec![])
    }

    fn w2(&self, now: Instant) -> W2 {
        let table = &self.s.model.pulses;
        let pulses: Vec<i64> = table
            .to_pulses(&self.joints_deg(now))
            .iter()
            .map(|p| p.0)
            .collect();
        // A controller prints the angles its encoders give, not the truth.
        let joints_deg = table.to_degrees(&pulses);
        let world = match &self.world {
            Some(f) => f(&joints_deg).to_vec(),
            None => vec![0.0; 6],
        };
        W2 {
            pulses,
            joints_deg,
            world,
        }
    }

    fn status(&self, now: Instant) -> Status {
        let n = self.joints.len();
        let zero = "+000.0000";
        Status {
            version: self.s.version.clone(),
            robot: self.s.robot.clone(),
            last_error: self.last_error.clone(),
            speed_percent: i64::from(self.speed.get()),
            max_linear_speed: Some(self.s.max_linear_speed),
            program: Vec::new(),
            joint_limit_check: Some(true),
            controller_homed: Some(self.homed),
            tool_transform: Some(format!("NULL      {}", [zero; 6].join(" "))),
            gripper: Some("SERVO".into()),
            lock: vec![false; n],
            done: self.done(now),
            limp: vec![self.limp; n],
            homed: vec![self.homed; n],
            requested_config: Some("UPRIGHT/REACH FORWARD/ELBOW UP/WRIST FREE".into()),
            current_config: Some("UPRIGHT/REACH FORWARD/ELBOW UP/WRIST FREE".into()),
            manual_mode: Some(false),
            units: Some("METRIC UNITS.".into()),
            other: Vec::new(),
        }
    }

    /// Advances time: due faults, homing, held prompts, held input,
    /// unsolicited lines.
    pub fn tick(&mut self, now: Instant) {
        let due: Vec<Fault> = {
            let (due, later): (Vec<_>, Vec<_>) = self.timed.drain(..).partition(|(t, _)| *t <= now);
            self.timed = later;
            due.into_iter().map(|(_, f)| f).collect()
        };
        for f in due {
            self.apply(f, now);
        }
        let all_done = self.done(now).iter().all(|&d| d);
        if self.homing && all_done {
            self.homing = false;
            self.homed = true;
        }
        let release = match self.blocked {
            Some(Block::Until(t)) => now >= t,
            Some(Block::MotionDone) => all_done,
            None => false,
        };
        if release {
            let was = self.blocked.take();
            let delay = if was == Some(Block::MotionDone) {
                self.faults.take_prompt_delay()
            } else {
                Duration::ZERO
            };
            if delay.is_zero() {
                self.prompt();
            } else {
                self.blocked = Some(Block::Until(now + delay));
            }
        }
        while self.blocked.is_none() {
            let Some((b, arrived)) = self.held.pop_front() else {
                break;
            };
            self.take_byte(b, now, arrived);
        }
        if self.blocked.is_none() && self.line.is_empty() && !self.faults.silent {
            while let Some(text) = self.unsolicited.pop_front() {
                self.emit_line(&text);
                self.prompt();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{ReplyParser, W2};
    use crate::model::{JointSpec, PulseTable};

    fn machine() -> (Machine, Instant) {
        let joints = (0..3)
            .map(|k| JointSpec {
                name: format!("j{k}"),
                min_deg: -90.0,
                max_deg: 90.0,
                max_speed_deg_s: 100.0,
                max_accel_deg_s2: 1000.0,
            })
            .collect();
        let table = PulseTable::new(vec![100.0; 3], vec![]).unwrap();
        let model = crate::model::ArmModel::new(joints, table, vec![0.0; 3]).unwrap();
        let now = Instant::now();
        (Machine::new(SimSettings::new(9600, model), None, now), now)
    }

    /// Types `line` and CR at `at`; returns the framed reply.
    fn send(m: &mut Machine, line: &str, at: Instant) -> crate::codec::RawReply {
        for b in line.bytes().chain([b'\r']) {
            m.on_byte(b, at);
        }
        m.tick(at);
        let mut p = ReplyParser::new();
        p.push(&m.take_output());
        p.next_reply().expect("a prompt")
    }

    #[test]
    fn relative_joint_moves_and_limits() {
        let (mut m, t0) = machine();
        let r = send(&mut m, "joint 2,+10.000", t0);
        assert_eq!((r.head.as_str(), r.lines.len()), ("joint 2,+10.000", 0));
        let later = t0 + Duration::from_secs(1);
        assert_eq!(m.joints_deg(later), vec![0.0, 10.0, 0.0]);
        let r = send(&mut m, "JOINT 2,+85", later);
        assert_eq!(r.errors().next().unwrap().code, errors::JOINT_LIMIT.0);
        let r = send(&mut m, "JOINT 9,+1", later);
        assert_eq!(r.errors().next().unwrap().code, errors::COMMAND.0);
        let w = W2::parse(&send(&mut m, "W2", later).lines).unwrap();
        assert_eq!(
            (w.pulses, w.joints_deg),
            (vec![0, 1000, 0], vec![0.0, 10.0, 0.0])
        );
    }

    #[test]
    fn halt_brakes_and_limp_refuses_motion() {
        let (mut m, t0) = machine();
        send(&mut m, "POINT #A,+8000,+0,+0", t0);
        send(&mut m, "MOVE #A", t0);
        let mid = t0 + Duration::from_millis(300);
        send(&mut m, "HALT", mid);
        let stopped = m.joints_deg(mid + Duration::from_secs(2))[0];
        assert!(stopped > 10.0 && stopped < 79.0, "{stopped}");
        assert!(m.done(mid + Duration::from_secs(2)).iter().all(|&d| d));
        send(&mut m, "LIMP", mid);
        let r = send(&mut m, "MOVE #A", mid);
        assert_eq!(r.errors().next().unwrap().code, errors::ARM_POWER.0);
        send(&mut m, "NOLIMP", mid);
        assert!(send(&mut m, "MOVE #A", mid).errors().next().is_none());
        let r = send(&mut m, "MOVE #B", mid);
        assert_eq!(r.errors().next().unwrap().code, errors::NO_POINT.0);
    }

    #[test]
    fn backspace_and_long_lines() {
        let (mut m, t0) = machine();
        let r = send(&mut m, "W3\x082", t0);
        assert!(r.head.ends_with("W3\x08 \x082"), "{:?}", r.head);
        assert!(W2::parse(&r.lines).is_ok());
        let r = send(&mut m, &"X".repeat(90), t0);
        assert_eq!(r.errors().next().unwrap().code, errors::COMMAND.0);
    }
}
