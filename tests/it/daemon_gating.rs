//! The goal acceptance rule in the running daemon (sim mode): an image goal
//! whose silhouettes fit several poses is refused as `Ambiguous`, with the
//! figure that decided it, and a joint goal far from every filmed
//! configuration as `Unseen`; either way the arm stays where it is.

use crate::common::farthest_free_configuration;
use crate::common::sim_daemon::{SimDaemon, events, follow, learned, model};

use visroad::daemon::client::image_goal;
use visroad::daemon::run::load_model;
use visroad::sim::Renderer;
use visroad_ipc::{GoalEvent, RejectReason, WireCode};

/// A near-vertical pose (shoulder 5°, elbow -10°) where the waist is
/// ambiguous for the harness's model (1500 simulated pairs). Measured with
/// `visroad sim render --joints 0,5,-10 --frame 7` and `visroad estimate
/// --json` on that model (`dataset synth --n 1500`, `train`): the waist is
/// estimated at -6.85° with every σ below 0.77°, so σ alone
/// (`daemon.max_goal_sigma_deg` = 2°) would send the arm 6.9° off; the 4
/// training pairs nearest to its input disagree with the estimate by up to
/// 45.6°. Of the 9 poses measured at waist 0°, shoulder 0/±5°, elbow 0/±10°,
/// this is the one with the largest waist error at a small σ.
const AMBIGUOUS: [f64; 3] = [0.0, 5.0, -10.0];

#[test]
fn an_ambiguous_image_goal_is_refused_or_reached() {
    let d = SimDaemon::start("ambiguous", &[]);
    let cfg = &d.cfg;
    let before = d.at();
    let pair = Renderer::new(cfg).render(&cfg.arm.full_joints(&AMBIGUOUS), 7);
    let (header, payload) = image_goal(1, [&pair.frames[0], &pair.frames[1]]);
    let stream = d
        .client
        .send_goal(header, &payload)
        .unwrap()
        .expect("a daemon");
    let rs = follow(&stream);
    let ev = events(&rs);
    let last = rs.last().unwrap();
    if ev == [GoalEvent::Rejected] {
        let text = last.detail.get().unwrap_or("");
        assert_eq!(
            RejectReason::try_from(last.reason),
            Ok(RejectReason::Ambiguous),
            "refused as {} ({text})",
            RejectReason::describe(last.reason)
        );
        assert!(text.contains("daemon.max_goal_spread_deg"), "{text}");
        // Refused before any motion.
        assert_eq!(d.at(), before);
        return;
    }
    // Accepted: then the arm must have got there (the decision said the
    // goal was safe).
    assert_eq!(ev.last(), Some(&GoalEvent::Done), "{ev:?}");
    let truth = learned(cfg, &d.sim().joints_deg());
    for (j, (t, g)) in truth.iter().zip(&AMBIGUOUS).enumerate() {
        assert!(
            (t - g).abs() <= 2.0,
            "joint {j}: the arm is at {t:.2}°, the goal was {g:.2}° (estimated {:?})",
            &rs[0].goal_deg[..3]
        );
    }
}

#[test]
fn a_joint_goal_outside_the_seen_region_is_refused_as_unseen() {
    let d = SimDaemon::start("unseen_goal", &[]);
    let roadmap = load_model(&model().1).unwrap().roadmap;
    let (distance, goal) = farthest_free_configuration(&d.cfg, &roadmap);
    assert!(distance > d.cfg.plan.seen_radius_deg, "{distance}");
    let before = d.at();
    let rs = follow(&d.goal(1, &goal));
    assert_eq!(events(&rs), [GoalEvent::Rejected]);
    let last = rs.last().unwrap();
    let text = last.detail.get().unwrap_or("");
    assert_eq!(
        RejectReason::try_from(last.reason),
        Ok(RejectReason::Unseen),
        "{goal:?}: {text}"
    );
    assert!(text.contains("plan.seen_radius_deg"), "{text}");
    assert_eq!(d.at(), before);
}
