//! One test per transition of the control plane, with injected time:
//! nothing here sleeps or reads a clock.

use visroad_crs::ArmError;

use super::*;
use crate::config::GraphKind;
use crate::plan::Waypoint as PlanWaypoint;

const MS: u64 = 1_000_000;

/// Two waypoints, the midpoint and the goal; no path beyond 100° on joint 0.
/// For the live obstacle tests: the arm explains none of the foreground, an
/// obstacle blocks every path it is asked about, and walls off goals with
/// joint 2 below zero.
struct Line;

impl GoalPlanner for Line {
    fn plan(
        &self,
        start: &[f64],
        goal: &[f64],
        obstacle: Option<&VisualObstacle>,
    ) -> Result<Plan, Refusal> {
        if goal[0] > 100.0 {
            return Err(Refusal::new(RejectReason::NoPath, "nothing out there"));
        }
        if obstacle.is_some() && goal[2] < 0.0 {
            return Err(Refusal::new(RejectReason::NoPath, "walled off"));
        }
        let mid: Vec<f64> = start.iter().zip(goal).map(|(a, b)| (a + b) / 2.0).collect();
        Ok(Plan {
            graph: GraphKind::Knn,
            nodes: vec![],
            path: vec![start.to_vec(), goal.to_vec()],
            waypoints: vec![
                PlanWaypoint {
                    joints_deg: mid,
                    t_s: 0.5,
                },
                PlanWaypoint {
                    joints_deg: goal.to_vec(),
                    t_s: 1.0,
                },
            ],
            length_deg: 0.0,
            duration_s: 1.0,
        })
    }

    fn arm_silhouette(&self, _pose: &[f64]) -> Option<[PackedMask; 2]> {
        Some([0, 1].map(|_| PackedMask::empty(40, 30).unwrap()))
    }

    fn path_blocked(&self, _obstacle: &VisualObstacle, _path: &[Vec<f64>]) -> Option<usize> {
        Some(0)
    }
}

fn settings() -> ControlSettings {
    ControlSettings {
        mode: Mode::Sim,
        supervise: true,
        max_goal_sigma_deg: 2.0,
        divergence_deg: 6.0,
        divergence: Duration::from_millis(500),
        estimate_stale: Duration::from_millis(500),
        position_fresh: Duration::from_millis(500),
        heartbeat_max_age: Duration::from_secs(2),
        fault_exit: Duration::from_secs(10),
        obstacles: None,
    }
}

struct T {
    core: ControlCore<Line>,
    arm: ArmConfig,
    seq: u64,
}

impl T {
    /// A core whose cameras stream, with a fresh reading at the origin, at 1 s.
    fn streaming() -> Self {
        let mut t = Self::new();
        let e = t.estimate([0.0; 3], 1000 * MS);
        let fx = t.on(Input::Estimate(e), 1000 * MS);
        assert_eq!(fx, vec![Effect::Ready]);
        t.on(t.position([0.0; 3], 1000 * MS), 1000 * MS);
        t
    }

    fn new() -> Self {
        let arm = Config::embedded().unwrap().arm;
        Self {
            core: ControlCore::new(settings(), arm.clone(), Line),
            arm,
            seq: 0,
        }
    }

    fn on(&mut self, i: Input, now: u64) -> Vec<Effect> {
        self.core.on(i, now)
    }

    fn reading(&self, q: [f64; 3], t_ns: u64) -> Reading {
        Reading {
            joints_deg: self.arm.full_joints(&q),
            t_ns,
        }
    }

    fn position(&self, q: [f64; 3], t_ns: u64) -> Input {
        Input::Arm(ArmEvent::Position(self.reading(q, t_ns)))
    }

    fn estimate(&mut self, q: [f64; 3], t_ns: u64) -> Estimate {
        self.seq += 1;
        Estimate {
            seq: self.seq,
            mean: q.to_vec(),
            sigma: vec![0.2; 3],
            t_cam_ns: [t_ns; 2],
            latency_ns: 0,
            refused: None,
            foreground: None,
        }
    }

    /// Goal `ticket` (also its request id) to `q`.
    fn goal(&self, ticket: u64, q: [f64; 3]) -> Input {
        Input::Goal(Goal {
            ticket,
            request_id: ticket,
            angles: GoalAngles {
                mean: q.to_vec(),
                sigma: vec![0.0; 3],
            },
        })
    }

    /// Starts goal `ticket` from a fresh reading; returns its plan id.
    fn moving(&mut self, ticket: u64, now: u64) -> u64 {
        self.on(self.position([0.0; 3], now), now);
        let fx = self.on(self.goal(ticket, [10.0, 5.0, -5.0]), now);
        assert_eq!(
            answers(&fx),
            vec![(ticket, GoalEvent::Accepted, 0, false)],
            "{fx:?}"
        );
        executed(&fx).expect("the plan goes to the serial thread")
    }
}

/// Every response: ticket, event, reason, last.
fn answers(fx: &[Effect]) -> Vec<(u64, GoalEvent, u32, bool)> {
    fx.iter()
        .filter_map(|e| match e {
            Effect::Respond {
                ticket,
                response,
                last,
            } => Some((
                *ticket,
                GoalEvent::try_from(response.event).unwrap(),
                response.reason,
                *last,
            )),
            _ => None,
        })
        .collect()
}

fn executed(fx: &[Effect]) -> Option<u64> {
    fx.iter().find_map(|e| match e {
        Effect::Arm(ArmOut::Execute { plan_id, .. }) => Some(*plan_id),
        _ => None,
    })
}

fn halts(fx: &[Effect]) -> Vec<(Option<u64>, &'static str, u64)> {
    fx.iter()
        .filter_map(|e| match e {
            Effect::Halt {
                plan_id,
                reason,
                token,
            } => Some((*plan_id, *reason, *token)),
            _ => None,
        })
        .collect()
}

/// The words of the last goal response in `fx`.
fn detail(fx: &[Effect]) -> Option<String> {
    fx.iter().rev().find_map(|e| match e {
        Effect::Respond { response, .. } => response.detail.get().map(str::to_string),
        _ => None,
    })
}

fn rejected(fx: &[Effect], ticket: u64) -> RejectReason {
    match answers(fx).as_slice() {
        [(t, GoalEvent::Rejected, reason, true)] if *t == ticket => {
            RejectReason::try_from(*reason).unwrap()
        }
        other => panic!("expected goal {ticket} rejected, got {other:?}"),
    }
}

fn finished(plan_id: u64, result: Result<(), ArmError>) -> Input {
    let halted = matches!(result, Err(ArmError::HaltRequested));
    Input::Arm(ArmEvent::Finished {
        plan_id,
        result,
        halted,
    })
}

#[test]
fn control_accepts_a_goal_streams_it_and_reports_progress_and_done() {
    let mut t = T::streaming();
    let plan = t.moving(1, 1100 * MS);
    let waypoints = |fx: &[Effect]| {
        fx.iter().find_map(|e| match e {
            Effect::Arm(ArmOut::Execute { waypoints, .. }) => Some(waypoints.clone()),
            _ => None,
        })
    };
    t.on(t.position([0.0; 3], 1100 * MS), 1100 * MS);
    let fx = t.on(t.goal(2, [20.0, 0.0, 0.0]), 1100 * MS);
    assert!(
        waypoints(&fx).is_none(),
        "a preempting goal waits for the stream to end"
    );
    let at = t.reading([5.0, 2.5, -2.5], 1400 * MS);
    let fx = t.on(
        Input::Arm(ArmEvent::Reached {
            plan_id: plan,
            index: 0,
            at,
        }),
        1400 * MS,
    );
    assert_eq!(answers(&fx), vec![(1, GoalEvent::Progress, 0, false)]);
    let mut t = T::streaming();
    let fx = t.on(t.goal(1, [10.0, 5.0, -5.0]), 1100 * MS);
    let wps = waypoints(&fx).unwrap();
    assert_eq!(wps.len(), 2);
    assert_eq!(wps[1].joints_deg, t.arm.full_joints(&[10.0, 5.0, -5.0]));
    assert_eq!(t.core.arm_state(), ArmState::Moving);
    let fx = t.on(finished(1, Ok(())), 2500 * MS);
    assert_eq!(answers(&fx), vec![(1, GoalEvent::Done, 0, true)]);
    assert_eq!(t.core.arm_state(), ArmState::Idle);
}

#[test]
fn control_refuses_a_goal_before_the_cameras_stream() {
    let mut t = T::new();
    t.on(t.position([0.0; 3], 10 * MS), 10 * MS);
    let fx = t.on(t.goal(1, [1.0; 3]), 10 * MS);
    assert_eq!(rejected(&fx, 1), RejectReason::Unavailable);
    assert!(executed(&fx).is_none());
}

#[test]
fn control_rejects_with_the_reason_for_each_refusal() {
    let mut t = T::streaming();
    let now = 1100 * MS;
    let fx = t.on(
        Input::GoalRefused {
            ticket: 1,
            request_id: 1,
            refusal: Refusal::new(RejectReason::Uncertain, "σ 3°"),
        },
        now,
    );
    assert_eq!(rejected(&fx, 1), RejectReason::Uncertain);
    let fx = t.on(t.goal(2, [150.0, 0.0, 0.0]), now);
    assert_eq!(rejected(&fx, 2), RejectReason::NoPath);
    let fx = t.on(
        Input::View {
            camera: 1,
            disturbed: Some("lens covered".into()),
        },
        now,
    );
    assert!(halts(&fx).is_empty(), "nothing was moving");
    let fx = t.on(t.goal(3, [1.0; 3]), now);
    assert_eq!(rejected(&fx, 3), RejectReason::ViewDisturbed);
    t.on(
        Input::View {
            camera: 1,
            disturbed: None,
        },
        now,
    );
    t.on(Input::CamerasLost("camera 0 ended".into()), now);
    let fx = t.on(t.goal(4, [1.0; 3]), now);
    assert_eq!(rejected(&fx, 4), RejectReason::Unavailable);
    let mut t = T::streaming();
    t.on(Input::Arm(ArmEvent::LinkDown(ArmError::NoPrompt)), now);
    let fx = t.on(t.goal(5, [1.0; 3]), now);
    assert_eq!(rejected(&fx, 5), RejectReason::DriverFault);
    let mut t = T::streaming();
    t.on(Input::Shutdown, now);
    let fx = t.on(t.goal(6, [1.0; 3]), now);
    assert_eq!(rejected(&fx, 6), RejectReason::Unavailable);
}

#[test]
fn control_reads_a_fresh_position_before_planning_and_refuses_without_one() {
    let mut t = T::streaming();
    // The reading at 1 s is 0.6 s old: not fresh.
    let fx = t.on(t.goal(1, [1.0; 3]), 1600 * MS);
    assert_eq!(fx, vec![Effect::Arm(ArmOut::Read)]);
    let fx = t.on(
        Input::Arm(ArmEvent::Read(Ok(t.reading([0.0; 3], 1650 * MS)))),
        1650 * MS,
    );
    assert_eq!(answers(&fx)[0].1, GoalEvent::Accepted);
    // A failed read refuses the goal waiting on it.
    let mut t = T::streaming();
    t.on(t.goal(2, [1.0; 3]), 1600 * MS);
    let fx = t.on(
        Input::Arm(ArmEvent::Read(Err(ArmError::NoPrompt))),
        1700 * MS,
    );
    assert_eq!(rejected(&fx, 2), RejectReason::DriverFault);
    // A read that never comes, too.
    let mut t = T::streaming();
    t.on(t.goal(3, [1.0; 3]), 1600 * MS);
    assert!(answers(&t.on(Input::Tick, 4500 * MS)).is_empty());
    let fx = t.on(Input::Tick, 4700 * MS);
    assert_eq!(rejected(&fx, 3), RejectReason::DriverFault);
}

#[test]
fn control_preempts_a_moving_goal_halts_first_and_replans_from_a_new_reading() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    let fx = t.on(t.goal(2, [-10.0, 0.0, 0.0]), 1300 * MS);
    assert_eq!(halts(&fx), vec![(Some(p1), "Preempted", 1)]);
    assert!(answers(&fx).is_empty() && executed(&fx).is_none());
    // A reading from before the halt does not count as fresh.
    t.on(t.position([3.0; 3], 1290 * MS), 1310 * MS);
    let fx = t.on(finished(p1, Err(ArmError::HaltRequested)), 1350 * MS);
    assert_eq!(
        answers(&fx),
        vec![(1, GoalEvent::Aborted, AbortReason::Preempted as u32, true)]
    );
    assert_eq!(fx.last(), Some(&Effect::Arm(ArmOut::Read)));
    let fx = t.on(
        Input::Arm(ArmEvent::Read(Ok(t.reading([4.0; 3], 1360 * MS)))),
        1360 * MS,
    );
    assert_eq!(answers(&fx), vec![(2, GoalEvent::Accepted, 0, false)]);
    assert_eq!(executed(&fx), Some(p1 + 1));
}

#[test]
fn control_a_burst_of_goals_halts_once_and_runs_only_the_newest() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    let mut all = Vec::new();
    for (k, ticket) in (2..=5).enumerate() {
        all.extend(t.on(t.goal(ticket, [k as f64; 3]), (1200 + 100 * k as u64) * MS));
    }
    assert_eq!(halts(&all).len(), 1, "one halt for the one moving plan");
    let busy: Vec<u64> = answers(&all)
        .into_iter()
        .filter(|a| a.1 == GoalEvent::Rejected && a.2 == RejectReason::Busy as u32)
        .map(|a| a.0)
        .collect();
    assert_eq!(busy, vec![2, 3, 4]);
    t.on(finished(p1, Err(ArmError::HaltRequested)), 1600 * MS);
    let fx = t.on(
        Input::Arm(ArmEvent::Read(Ok(t.reading([0.0; 3], 1610 * MS)))),
        1610 * MS,
    );
    assert_eq!(answers(&fx), vec![(5, GoalEvent::Accepted, 0, false)]);
}

#[test]
fn control_a_client_halt_during_motion_aborts_the_goal_and_is_answered_when_sent() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    let fx = t.on(
        Input::Halt {
            ticket: 9,
            request_id: 90,
        },
        1200 * MS,
    );
    let [(Some(p), "Halted", token)] = halts(&fx)[..] else {
        panic!("{fx:?}");
    };
    assert_eq!(p, p1);
    let fx = t.on(finished(p1, Err(ArmError::HaltRequested)), 1220 * MS);
    assert_eq!(
        answers(&fx),
        vec![(1, GoalEvent::Aborted, AbortReason::Halted as u32, true)]
    );
    assert_eq!(t.core.arm_state(), ArmState::Halted);
    let fx = t.on(
        Input::Arm(ArmEvent::Halted {
            token,
            result: Ok(()),
        }),
        1230 * MS,
    );
    assert_eq!(
        fx,
        vec![Effect::HaltAnswer {
            ticket: 9,
            response: HaltResponse {
                request_id: 90,
                halted: 1,
                aborted_goal: 1
            }
        }]
    );
    // A halt while idle still halts, and says no goal was aborted.
    let fx = t.on(
        Input::Halt {
            ticket: 10,
            request_id: 100,
        },
        1300 * MS,
    );
    let [(None, "Halted", token)] = halts(&fx)[..] else {
        panic!("{fx:?}");
    };
    let fx = t.on(
        Input::Arm(ArmEvent::Halted {
            token,
            result: Err(ArmError::NoPrompt),
        }),
        1310 * MS,
    );
    let [Effect::HaltAnswer { response, .. }] = &fx[..] else {
        panic!("{fx:?}");
    };
    assert_eq!((response.halted, response.aborted_goal), (0, 0));
}

#[test]
fn control_a_stale_estimate_halts_the_motion_as_camera_lost() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    assert!(
        halts(&t.on(Input::Tick, 1550 * MS)).is_empty(),
        "0.45 s is fine"
    );
    let fx = t.on(Input::Tick, 1650 * MS);
    assert_eq!(halts(&fx), vec![(Some(p1), "CameraLost", 1)]);
    assert!(
        halts(&t.on(Input::Tick, 1700 * MS)).is_empty(),
        "halted once"
    );
    let fx = t.on(finished(p1, Err(ArmError::HaltRequested)), 1700 * MS);
    assert_eq!(answers(&fx)[0].2, AbortReason::CameraLost as u32);
}

#[test]
fn control_a_divergence_held_too_long_halts_the_motion() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    let mut tripped = None;
    for k in 0..30u64 {
        let now = 1100 * MS + k * 33 * MS;
        t.on(t.position([0.0; 3], now), now);
        let e = t.estimate([9.0, 0.0, 0.0], now - 5 * MS);
        let fx = t.on(Input::Estimate(e), now + MS);
        if let Some(h) = halts(&fx).first() {
            tripped = Some((k, *h));
            break;
        }
    }
    let (k, h) = tripped.expect("a 9° divergence for 1 s halts");
    assert_eq!(h.0, Some(p1));
    assert_eq!(h.1, "Diverged");
    assert!(
        (15..=17).contains(&k),
        "after ~0.5 s of divergence, frame {k}"
    );
}

#[test]
fn control_estimates_the_acceptance_rule_refuses_are_no_evidence_of_divergence() {
    use crate::learn::gating::Reason;
    // A second of estimates 9° off with a small σ: every third one refused
    // (ambiguous or unseen) still halts, as the watch bridges short gaps;
    // all of them refused never does.
    for (refuse_all, expect_halt) in [(false, true), (true, false)] {
        let mut t = T::streaming();
        let p = t.moving(1, 1100 * MS);
        let mut halted = false;
        for k in 0..30u64 {
            let now = 1100 * MS + k * 33 * MS;
            t.on(t.position([0.0; 3], now), now);
            let mut e = t.estimate([9.0, 0.0, 0.0], now - 5 * MS);
            if refuse_all || k % 3 == 0 {
                e.refused = Some(if k % 2 == 0 {
                    Reason::Ambiguous
                } else {
                    Reason::Unseen
                });
            }
            halted |= halts(&t.on(Input::Estimate(e), now + MS))
                .iter()
                .any(|h| h.0 == Some(p) && h.1 == "Diverged");
        }
        assert_eq!(halted, expect_halt, "every estimate refused: {refuse_all}");
    }
}

#[test]
fn control_a_driver_fault_aborts_the_goal_and_the_next_goal_rereads_the_position() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    let err = ArmError::Timeout {
        command: "W2".into(),
        after: Duration::from_secs(2),
    };
    t.on(t.position([2.0; 3], 1200 * MS), 1200 * MS);
    let fx = t.on(finished(p1, Err(err)), 1300 * MS);
    assert_eq!(
        answers(&fx),
        vec![(1, GoalEvent::Aborted, AbortReason::DriverFault as u32, true)]
    );
    assert_eq!(t.core.arm_state(), ArmState::Fault);
    // The 0.1 s old reading came before the fault.
    let fx = t.on(t.goal(2, [1.0; 3]), 1310 * MS);
    assert_eq!(fx, vec![Effect::Arm(ArmOut::Read)]);
    let fx = t.on(
        Input::Arm(ArmEvent::Read(Ok(t.reading([2.0; 3], 1320 * MS)))),
        1320 * MS,
    );
    assert_eq!(answers(&fx)[0].1, GoalEvent::Accepted);
}

#[test]
fn control_recovers_when_the_link_comes_back_and_gives_up_when_it_does_not() {
    let mut t = T::streaming();
    t.on(t.goal(1, [1.0; 3]), 1600 * MS);
    let fx = t.on(
        Input::Arm(ArmEvent::LinkDown(ArmError::NoPrompt)),
        1700 * MS,
    );
    assert_eq!(rejected(&fx, 1), RejectReason::DriverFault);
    let fx = t.on(Input::Tick, 1800 * MS);
    let Some(Effect::Status(s)) = fx.last() else {
        panic!("{fx:?}");
    };
    assert_eq!(s.arm_state, ArmState::Disconnected as u32);
    assert!(s.last_error().unwrap().contains("link lost"), "{s:?}");
    let up = t.reading([0.0; 3], 3000 * MS);
    t.on(Input::Arm(ArmEvent::LinkUp(up)), 3000 * MS);
    let fx = t.on(t.goal(2, [1.0; 3]), 3100 * MS);
    assert_eq!(answers(&fx)[0], (2, GoalEvent::Accepted, 0, false));
    // Down for longer than daemon.fault_exit_s: give up, once, answering
    // the goal still in flight.
    let mut t = T::streaming();
    let p1 = t.moving(7, 1100 * MS);
    t.on(
        Input::Arm(ArmEvent::LinkDown(ArmError::NoPrompt)),
        2000 * MS,
    );
    // (An estimate keeps supervision from halting it as stale first.)
    let e = t.estimate([0.0; 3], 12_050 * MS);
    t.on(Input::Estimate(e), 12_050 * MS);
    let fx = t.on(Input::Tick, 12_100 * MS);
    assert_eq!(
        answers(&fx),
        vec![(7, GoalEvent::Aborted, AbortReason::DriverFault as u32, true)],
        "plan {p1}"
    );
    assert!(fx.iter().any(|e| matches!(e, Effect::Exit(_))));
    let mut t = T::streaming();
    t.on(
        Input::Arm(ArmEvent::LinkDown(ArmError::NoPrompt)),
        2000 * MS,
    );
    let exits = |fx: &[Effect]| fx.iter().filter(|e| matches!(e, Effect::Exit(_))).count();
    assert_eq!(exits(&t.on(Input::Tick, 11_900 * MS)), 0);
    assert_eq!(exits(&t.on(Input::Tick, 12_100 * MS)), 1);
    assert_eq!(exits(&t.on(Input::Tick, 12_200 * MS)), 0);
}

#[test]
fn control_shutdown_with_a_goal_in_flight_halts_answers_and_then_stops() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    let fx = t.on(Input::Shutdown, 1200 * MS);
    let [(Some(p), "Halted", token)] = halts(&fx)[..] else {
        panic!("{fx:?}");
    };
    assert_eq!(p, p1);
    assert!(!fx.contains(&Effect::Stopped));
    let fx = t.on(
        Input::Arm(ArmEvent::Halted {
            token,
            result: Ok(()),
        }),
        1210 * MS,
    );
    assert!(
        !fx.contains(&Effect::Stopped),
        "the goal is still in flight"
    );
    let fx = t.on(finished(p1, Err(ArmError::HaltRequested)), 1230 * MS);
    assert_eq!(
        answers(&fx),
        vec![(1, GoalEvent::Aborted, AbortReason::Halted as u32, true)]
    );
    assert_eq!(fx.last(), Some(&Effect::Stopped));
    assert!(!t.on(Input::Tick, 1300 * MS).contains(&Effect::Stopped));
}

#[test]
fn control_a_halted_stream_that_never_ends_is_answered_anyway() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    t.on(
        Input::Halt {
            ticket: 9,
            request_id: 9,
        },
        1200 * MS,
    );
    assert!(answers(&t.on(Input::Tick, 6000 * MS)).is_empty());
    let fx = t.on(Input::Tick, 6300 * MS);
    assert_eq!(
        answers(&fx),
        vec![(1, GoalEvent::Aborted, AbortReason::Halted as u32, true)]
    );
    assert_eq!(t.core.arm_state(), ArmState::Fault);
    // A late end of that stream changes nothing.
    assert!(answers(&t.on(finished(p1, Ok(())), 6400 * MS)).is_empty());
}

#[test]
fn control_a_disturbed_view_halts_the_motion() {
    let mut t = T::streaming();
    let p1 = t.moving(1, 1100 * MS);
    let fx = t.on(
        Input::View {
            camera: 0,
            disturbed: Some("occluded".into()),
        },
        1200 * MS,
    );
    assert_eq!(halts(&fx), vec![(Some(p1), "ViewDisturbed", 1)]);
    // The status says which camera and why; so do the goal replies.
    let s = t.core.status(1200 * MS);
    assert_eq!(s.view_disturbed(0), Some("occluded"));
    assert_eq!(s.view_disturbed(1), None);
    let fx = t.on(finished(p1, Err(ArmError::HaltRequested)), 1300 * MS);
    assert_eq!(
        answers(&fx),
        vec![(
            1,
            GoalEvent::Aborted,
            AbortReason::ViewDisturbed as u32,
            true
        )]
    );
    assert_eq!(
        detail(&fx).as_deref(),
        Some("camera 0's view is disturbed: occluded")
    );
    let fx = t.on(t.goal(2, [1.0; 3]), 1300 * MS);
    assert_eq!(rejected(&fx, 2), RejectReason::ViewDisturbed);
    assert_eq!(
        detail(&fx).as_deref(),
        Some("camera 0's view is disturbed: occluded")
    );
    // Clear again: the status forgets it and goals are taken.
    t.on(
        Input::View {
            camera: 0,
            disturbed: None,
        },
        1400 * MS,
    );
    assert_eq!(t.core.status(1400 * MS).view_disturbed(0), None);
    let fx = t.on(
        Input::View {
            camera: 7,
            disturbed: Some("no such camera".into()),
        },
        1200 * MS,
    );
    assert!(fx.is_empty());
}

/// A core with live obstacles on: 100 ms to persist, 1 s kept.
fn watching() -> T {
    let arm = Config::embedded().unwrap().arm;
    let mut s = settings();
    s.obstacles = Some(crate::plan::live::LiveSettings {
        persist: Duration::from_millis(100),
        keep: Duration::from_secs(1),
        min_cells: 4,
        arm_radius_deg: 5.0,
        arm_nodes: 4,
        arm_margin_cells: 1,
        obstacle_margin_cells: 1,
    });
    let mut t = T {
        core: ControlCore::new(s, arm.clone(), Line),
        arm,
        seq: 0,
    };
    let e = t.estimate([0.0; 3], 1000 * MS);
    t.on(Input::Estimate(e), 1000 * MS);
    t
}

/// An estimate at `t_ns` whose views show a 3x3 box (or nothing).
fn seen(t: &mut T, t_ns: u64, with_box: bool) -> Input {
    let mut e = t.estimate([0.0; 3], t_ns);
    let m = PackedMask::from_fn(40, 30, |x, y| with_box && x < 3 && y < 3).unwrap();
    e.foreground = Some(std::sync::Arc::new([m.clone(), m]));
    Input::Estimate(e)
}

/// The effects of `n` frames showing the box, 30 ms apart from `from`,
/// each after a reading.
fn box_frames(t: &mut T, from: u64, n: u64) -> Vec<Effect> {
    let mut all = Vec::new();
    for k in 0..n {
        let at = from + k * 30 * MS;
        // Readings come between frames, never at a halt's instant.
        t.on(t.position([1.0, 0.5, -0.5], at - MS), at - MS);
        let i = seen(t, at, true);
        all.extend(t.on(i, at));
    }
    all
}

#[test]
fn a_box_seen_mid_move_halts_and_aborts_blocked_when_no_way_is_left() {
    let mut t = watching();
    let plan = t.moving(1, 1100 * MS);
    // A frame without the box, then the box for less than the persist time: nothing.
    let i = seen(&mut t, 1110 * MS, false);
    assert!(halts(&t.on(i, 1110 * MS)).is_empty());
    assert!(halts(&box_frames(&mut t, 1140 * MS, 3)).is_empty());
    // Persisted: the halt, through the gate like every halt.
    let fx = box_frames(&mut t, 1230 * MS, 2);
    assert_eq!(halts(&fx), vec![(Some(plan), "Blocked", 1)], "{fx:?}");
    // The stream ends halted: no answer yet, a fresh reading is asked for.
    let fx = t.on(finished(plan, Err(ArmError::HaltRequested)), 1400 * MS);
    assert!(answers(&fx).is_empty(), "{fx:?}");
    assert!(fx.contains(&Effect::Arm(ArmOut::Read)), "{fx:?}");
    // Read after the halt, the goal is planned again; the box walls it off.
    let r = t.reading([2.0, 1.0, -1.0], 1450 * MS);
    let fx = t.on(Input::Arm(ArmEvent::Read(Ok(r))), 1450 * MS);
    assert_eq!(
        answers(&fx),
        vec![(1, GoalEvent::Aborted, AbortReason::Blocked as u32, true)],
        "{fx:?}"
    );
    assert!(detail(&fx).unwrap().contains("walled off"), "{fx:?}");
    assert!(executed(&fx).is_none());
    let fx = t.on(Input::Tick, 1500 * MS);
    let status = fx.iter().find_map(|e| match e {
        Effect::Status(s) => Some(s.clone()),
        _ => None,
    });
    assert!(status.unwrap().last_error().unwrap().starts_with("Blocked"));
    // A new goal while the box is held: refused Blocked at once.
    t.on(t.position([2.0, 1.0, -1.0], 1500 * MS), 1500 * MS);
    let fx = t.on(t.goal(2, [10.0, 5.0, -5.0]), 1500 * MS);
    assert_eq!(rejected(&fx, 2), RejectReason::Blocked);
}

#[test]
fn a_box_seen_mid_move_is_planned_around_from_a_fresh_reading() {
    let mut t = watching();
    t.on(t.position([0.0; 3], 1100 * MS), 1100 * MS);
    let fx = t.on(t.goal(1, [10.0, 5.0, 5.0]), 1100 * MS);
    let plan = executed(&fx).unwrap();
    let fx = box_frames(&mut t, 1110 * MS, 6);
    assert_eq!(halts(&fx), vec![(Some(plan), "Blocked", 1)], "{fx:?}");
    t.on(finished(plan, Err(ArmError::HaltRequested)), 1400 * MS);
    // The reading after the halt: planned again, around the box.
    let r = t.reading([2.0, 1.0, 1.0], 1450 * MS);
    let fx = t.on(Input::Arm(ArmEvent::Read(Ok(r))), 1450 * MS);
    assert_eq!(
        answers(&fx),
        vec![(1, GoalEvent::Accepted, 0, false)],
        "{fx:?}"
    );
    let again = executed(&fx).expect("the new plan goes out");
    assert!(again > plan);
    let fx = t.on(finished(again, Ok(())), 2500 * MS);
    assert_eq!(answers(&fx), vec![(1, GoalEvent::Done, 0, true)]);
}
