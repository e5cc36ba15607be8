//! Moves: the host-side checks before anything is sent, `POINT`/`MOVE`,
//! completion by stable `W2` or `DONE` flags within a deadline from
//! distance and speed, and the stop-and-go stream (one waypoint in flight).
//! Nothing here retries a motion command.

use std::time::{Duration, Instant};

use super::CrsArm;
use crate::arm::{Position, Progress, ProgressSink, StreamReport, Waypoint};
use crate::codec::Command;
use crate::error::ArmError;
use crate::settings::Completion;
use crate::state::State;
use crate::transport::Transport;

/// How often a wait between polls looks for a halt request.
const HALT_CHECK: Duration = Duration::from_millis(5);

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

impl<T: Transport> CrsArm<T> {
    /// Waits until `until`; `true` (and the request taken) as soon as a
    /// halt is asked for, so a poll period never delays a `HALT`.
    fn nap(&self, until: Instant) -> bool {
        loop {
            self.link.beat.beat();
            if self.halt.take() {
                return true;
            }
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            std::thread::sleep(left.min(HALT_CHECK));
        }
    }

    /// The state a move may start from; `NotHomed` and `Limp` say why not.
    fn require_motion_state(&self) -> Result<(), ArmError> {
        match self.state {
            s if s.allows_motion() && self.link.is_open() => Ok(()),
            State::NotHomed => Err(ArmError::NotHomed),
            State::Limp => Err(ArmError::Limp),
            s => Err(ArmError::NotReady(s)),
        }
    }

    /// A position read recently enough to plan a move from.
    fn fresh_position(&self) -> Result<&Position, ArmError> {
        self.position
            .as_ref()
            .filter(|p| p.at.elapsed() <= self.settings.position_max_age)
            .ok_or(ArmError::StalePosition)
    }

    /// Everything refused before a byte is sent: state, fresh position,
    /// each target's limits (also after rounding to whole pulses) and speed.
    pub(super) fn check_motion(&self, targets: &[Waypoint]) -> Result<(), ArmError> {
        self.require_motion_state()?;
        self.fresh_position()?;
        for wp in targets {
            self.model.check(&wp.joints_deg)?;
            let pulses: Vec<i64> = self
                .model
                .pulses
                .to_pulses(&wp.joints_deg)
                .iter()
                .map(|p| p.0)
                .collect();
            self.model.check(&self.model.pulses.to_degrees(&pulses))?;
            if let Some(s) = wp.speed
                && s > self.settings.max_speed
            {
                return Err(ArmError::SpeedCap {
                    asked: s.get(),
                    max: self.settings.max_speed.get(),
                });
            }
        }
        Ok(())
    }

    /// One checked waypoint: `SPEED` if asked, `POINT`, `MOVE`, then watch.
    pub(super) fn do_move(
        &mut self,
        wp: &Waypoint,
        index: usize,
        progress: &mut dyn ProgressSink,
    ) -> Result<Position, ArmError> {
        let from = self.fresh_position()?.joints_deg.clone();
        self.position = None;
        self.state = State::Busy;
        let cfg = self.settings.config_timeout;
        if let Some(s) = wp.speed.filter(|&s| s != self.speed) {
            self.link.exchange(&Command::Speed(s), cfg)?;
            self.speed = s;
        }
        let name = self.next_point_name();
        let pulses = self.model.pulses.to_pulses(&wp.joints_deg);
        // With echo on, the echo of POINT is checked before MOVE is sent, so
        // a point garbled on the way in is never moved to.
        self.link.exchange(
            &Command::Point {
                name: name.clone(),
                pulses,
            },
            cfg,
        )?;
        self.check_unsolicited(progress)?;
        let budget =
            self.settings
                .motion_deadline(&self.model.joints, &from, &wp.joints_deg, self.speed);
        let deadline = Instant::now() + budget;
        // The prompt may return at once or only when the move ends (unknown,
        // docs/crs-protocol.md §6), so it gets the whole motion budget.
        self.link
            .exchange(&Command::Move(name), budget + self.settings.query_timeout)?;
        self.state = State::Moving;
        progress.report(Progress::Accepted { index });
        let pos = self.await_arrival(&wp.joints_deg, deadline, budget, index, progress)?;
        self.state = State::Idle;
        Ok(pos)
    }

    /// Polls until the arm is at `target`, the deadline passes, a halt is
    /// requested or the controller reports a problem.
    fn await_arrival(
        &mut self,
        target: &[f64],
        deadline: Instant,
        budget: Duration,
        index: usize,
        progress: &mut dyn ProgressSink,
    ) -> Result<Position, ArmError> {
        let period = self.settings.poll_period();
        let (tol, stable) = (self.settings.tolerance_deg, self.settings.stable_deg);
        let mut prev: Option<Vec<f64>> = None;
        let mut stalls = 0;
        // Polls start a period apart, however long each reply takes.
        let mut next_poll = Instant::now() + period;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(ArmError::MotionDeadline {
                    target: target.to_vec(),
                    after: budget,
                    last: prev.unwrap_or_default(),
                });
            }
            if self.nap(next_poll.min(deadline)) {
                return Err(ArmError::HaltRequested);
            }
            next_poll = Instant::now() + period;
            match self.settings.completion {
                Completion::StableW2 => {
                    let pos = self.read_w2()?;
                    self.check_unsolicited(progress)?;
                    progress.report(Progress::Polled {
                        index,
                        joints_deg: pos.joints_deg.clone(),
                    });
                    let err = max_abs_diff(&pos.joints_deg, target);
                    let still = prev
                        .as_ref()
                        .is_some_and(|p| max_abs_diff(&pos.joints_deg, p) <= stable);
                    if still && err <= tol {
                        return Ok(pos);
                    }
                    stalls = if still { stalls + 1 } else { 0 };
                    if stalls >= self.settings.stall_polls {
                        self.why_stalled(target, &pos.joints_deg)?;
                        stalls = 0;
                    }
                    prev = Some(pos.joints_deg);
                }
                Completion::DoneFlags => {
                    let status = self.read_status()?;
                    self.check_unsolicited(progress)?;
                    if status.is_limp() {
                        return Err(ArmError::Limp);
                    }
                    if status.all_done() {
                        let pos = self.read_w2()?;
                        if max_abs_diff(&pos.joints_deg, target) <= tol {
                            return Ok(pos);
                        }
                        return Err(ArmError::Stopped {
                            target: target.to_vec(),
                            position: pos.joints_deg,
                        });
                    }
                }
            }
        }
    }

    /// The arm stopped short of its target: ask `STATUS` why.
    fn why_stalled(&mut self, target: &[f64], at: &[f64]) -> Result<(), ArmError> {
        let status = self.read_status()?;
        if status.is_limp() {
            return Err(ArmError::Limp);
        }
        if status.all_done() {
            return Err(ArmError::Stopped {
                target: target.to_vec(),
                position: at.to_vec(),
            });
        }
        Ok(())
    }

    pub(super) fn stream_waypoints(
        &mut self,
        waypoints: &[Waypoint],
        progress: &mut dyn ProgressSink,
    ) -> Result<StreamReport, ArmError> {
        self.check_motion(waypoints)?;
        let mut report = StreamReport {
            reached: 0,
            max_error_deg: 0.0,
            per_waypoint: Vec::with_capacity(waypoints.len()),
        };
        for (index, wp) in waypoints.iter().enumerate() {
            let t0 = Instant::now();
            let r = if self.halt.take() {
                Err(ArmError::HaltRequested)
            } else {
                self.do_move(wp, index, progress)
            };
            match r {
                Ok(position) => {
                    let err = max_abs_diff(&position.joints_deg, &wp.joints_deg);
                    report.max_error_deg = report.max_error_deg.max(err);
                    report.reached += 1;
                    report.per_waypoint.push(t0.elapsed());
                    progress.report(Progress::Reached {
                        index,
                        position,
                        elapsed: t0.elapsed(),
                    });
                }
                Err(e) => {
                    let e = self.halt_after(e);
                    progress.report(Progress::Failed {
                        index,
                        error: e.clone(),
                    });
                    return Err(e);
                }
            }
        }
        Ok(report)
    }

    pub(super) fn home_arm(&mut self) -> Result<Position, ArmError> {
        match self.state {
            State::Idle | State::NotHomed if self.link.is_open() => {}
            State::Limp => return Err(ArmError::Limp),
            s => return Err(ArmError::NotReady(s)),
        }
        let r = (|| {
            self.position = None;
            self.state = State::Busy;
            let budget = self.settings.home_timeout;
            let deadline = Instant::now() + budget;
            self.link.exchange(&Command::Home, budget)?;
            self.state = State::Moving;
            loop {
                if self.halt.take() {
                    return Err(ArmError::HaltRequested);
                }
                let status = self.read_status()?;
                self.check_unsolicited(&mut |_: Progress| {})?;
                if status.is_limp() {
                    return Err(ArmError::Limp);
                }
                if status.is_homed() && status.all_done() {
                    break;
                }
                if Instant::now() >= deadline {
                    return Err(ArmError::Timeout {
                        command: "HOME (until homed and done)".into(),
                        after: budget,
                    });
                }
                if self.nap(Instant::now() + self.settings.poll_period()) {
                    return Err(ArmError::HaltRequested);
                }
            }
            let pos = self.read_w2()?;
            self.state = State::Idle;
            Ok(pos)
        })();
        r.map_err(|e| self.halt_after(e))
    }

    pub(super) fn ready_pose(&mut self) -> Result<Position, ArmError> {
        let target = self.model.ready_deg.clone();
        self.check_motion(&[Waypoint::new(target.clone())])?;
        let r = (|| {
            let from = self.fresh_position()?.joints_deg.clone();
            self.position = None;
            self.state = State::Busy;
            let budget =
                self.settings
                    .motion_deadline(&self.model.joints, &from, &target, self.speed);
            let deadline = Instant::now() + budget;
            self.link
                .exchange(&Command::Ready, budget + self.settings.query_timeout)?;
            self.state = State::Moving;
            let pos = self.await_arrival(&target, deadline, budget, 0, &mut |_: Progress| {})?;
            self.state = State::Idle;
            Ok(pos)
        })();
        r.map_err(|e| self.halt_after(e))
    }
}
