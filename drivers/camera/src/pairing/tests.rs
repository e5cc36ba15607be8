//! Pairing of simulated streams: jitter, drops, drift, end of stream.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::*;
use crate::frame::PixelFormat;

const PERIOD_NS: u64 = 33_333_333;

fn frame(seq: u64, t_ns: u64) -> Frame {
    Frame {
        seq,
        t_ns,
        format: PixelFormat::Gray8,
        width: 1,
        height: 1,
        data: vec![seq as u8],
    }
}

/// `n` frames at 30 fps starting 1 s in, each displaced by `offset(k)` ns.
fn stream(n: u64, mut offset: impl FnMut(u64) -> i64) -> Vec<Frame> {
    (0..n)
        .map(|k| {
            frame(
                k,
                (1_000_000_000 + k * PERIOD_NS).saturating_add_signed(offset(k)),
            )
        })
        .collect()
}

fn jitter(seed: u64, max_ns: i64) -> impl FnMut(u64) -> i64 {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    move |_| rng.random_range(-max_ns..=max_ns)
}

/// Pushes both streams interleaved in time, as capture threads deliver them.
fn pair_all(s0: Vec<Frame>, s1: Vec<Frame>, tolerance_ns: u64) -> (Vec<Pair>, PairStats) {
    let mut p = Pairer::new(tolerance_ns, ["cam0".into(), "cam1".into()]);
    let mut tagged: Vec<(usize, Frame)> = s0
        .into_iter()
        .map(|f| (0, f))
        .chain(s1.into_iter().map(|f| (1, f)))
        .collect();
    tagged.sort_by_key(|(_, f)| f.t_ns);
    let mut pairs = Vec::new();
    for (cam, f) in tagged {
        p.push(cam, f).unwrap();
        pairs.extend(std::iter::from_fn(|| p.pop()));
    }
    p.end(0);
    p.end(1);
    pairs.extend(std::iter::from_fn(|| p.pop()));
    assert_eq!(
        p.pending(0) + p.pending(1),
        0,
        "everything is decided at the end"
    );
    (pairs, p.stats().clone())
}

#[test]
fn jitter_within_tolerance_pairs_every_frame() {
    let tol = default_tolerance_ns(30.0);
    let (pairs, stats) = pair_all(
        stream(300, jitter(1, 8_000_000)),
        stream(300, jitter(2, 8_000_000)),
        tol,
    );
    assert_eq!(pairs.len(), 300, "{stats}");
    assert_eq!(stats.unmatched, [0, 0]);
    assert!(pairs.iter().all(|p| p.frames[0].seq == p.frames[1].seq));
    assert!(stats.skew_max_abs_ms() <= 16.0, "{stats}");
    assert!(
        stats.skew_std_ms() > 2.0,
        "jitter shows in the skew: {stats}"
    );
    assert_eq!(stats.out_of_sync, 0);
}

#[test]
fn a_drop_on_one_camera_loses_exactly_one_pair() {
    let mut s1 = stream(300, jitter(4, 6_000_000));
    s1.remove(100);
    let (pairs, stats) = pair_all(
        stream(300, jitter(3, 6_000_000)),
        s1,
        default_tolerance_ns(30.0),
    );
    assert_eq!(pairs.len(), 299, "{stats}");
    assert_eq!(stats.unmatched, [1, 0]);
    assert_eq!(stats.seq_gaps, [0, 1]);
    assert!(pairs.iter().all(|p| p.frames[0].seq == p.frames[1].seq));
    assert!(!pairs.iter().any(|p| p.frames[0].seq == 100));
    assert_eq!(stats.out_of_sync, 0);
}

#[test]
fn drift_beyond_tolerance_is_reported() {
    // cam1's timestamps slide 0.1 ms per frame: after 50 frames they are
    // 5 ms late, beyond a 4 ms tolerance.
    let tol = 4_000_000;
    let (pairs, stats) = pair_all(stream(120, |_| 0), stream(120, |k| k as i64 * 100_000), tol);
    assert!(stats.out_of_sync >= 1, "{stats}");
    assert!(stats.to_string().contains("OUT OF SYNC"), "{stats}");
    assert!(stats.worst_unmatched_ns >= tol);
    assert_eq!(pairs.len(), 40, "frames 0..40 are within 4 ms: {stats}");
    assert!(pairs.iter().all(|p| p.skew_ns().unsigned_abs() < tol));
    assert_eq!(stats.unmatched, [80, 80]);
}

#[test]
fn nearest_neighbour_wins_over_first_within_tolerance() {
    // cam1 frame at 10 ms is within 16.7 ms of cam0's 0 ms frame, but cam0's
    // next frame (20 ms, an irregular source) is nearer to it.
    let s0 = vec![frame(0, 1_000_000_000), frame(1, 1_020_000_000)];
    let s1 = vec![frame(0, 1_012_000_000)];
    let (pairs, stats) = pair_all(s0, s1, 16_000_000);
    assert_eq!(pairs.len(), 1);
    assert_eq!(pairs[0].frames[0].seq, 1);
    assert_eq!(pairs[0].skew_ns(), -8_000_000);
    assert_eq!(stats.unmatched, [1, 0]);
}

#[test]
fn time_going_backwards_is_an_error_naming_the_stream() {
    let mut p = Pairer::new(1000, ["left".into(), "right".into()]);
    p.push(1, frame(0, 500)).unwrap();
    let e = p.push(1, frame(1, 400)).unwrap_err().to_string();
    assert!(e.contains("right") && e.contains("monotonic"), "{e}");
}

struct VecSource {
    name: String,
    frames: std::vec::IntoIter<Frame>,
    pulled: usize,
}

impl FrameSource for VecSource {
    fn name(&self) -> &str {
        &self.name
    }
    fn next_frame(&mut self) -> Result<Option<Frame>, FrameError> {
        self.pulled += 1;
        Ok(self.frames.next())
    }
}

fn source(name: &str, frames: Vec<Frame>) -> VecSource {
    VecSource {
        name: name.into(),
        frames: frames.into_iter(),
        pulled: 0,
    }
}

#[test]
fn paired_sources_pull_the_camera_that_is_behind() {
    let mut s1 = stream(50, jitter(6, 5_000_000));
    s1.remove(20);
    let mut a = source("a", stream(50, jitter(5, 5_000_000)));
    let mut b = source("b", s1);
    let mut paired = PairedSources::new(&mut a, &mut b, default_tolerance_ns(30.0));
    let mut n = 0;
    while let Some(p) = paired.next_pair().unwrap() {
        assert_eq!(p.frames[0].seq, p.frames[1].seq);
        n += 1;
    }
    assert_eq!(n, 49);
    assert_eq!(paired.stats().unmatched, [1, 0]);
}

#[test]
fn equal_timestamps_pair_without_waiting_for_the_next_frame() {
    // The simulator renders both views at the same instant: the first pair
    // comes out after one frame from each source.
    let mut a = source("a", stream(10, |_| 0));
    let mut b = source("b", stream(10, |_| 0));
    let mut paired = PairedSources::new(&mut a, &mut b, default_tolerance_ns(30.0));
    assert_eq!(paired.next_pair().unwrap().unwrap().skew_ns(), 0);
    drop(paired);
    assert_eq!((a.pulled, b.pulled), (1, 1));
}

#[test]
fn close_frames_pair_without_waiting_for_a_successor() {
    let tol = default_tolerance_ns(30.0);
    let mut p = Pairer::new(tol, ["cam0".into(), "cam1".into()]);
    p.push(0, frame(0, 1_000_000_000)).unwrap();
    p.push(1, frame(0, 1_000_200_000)).unwrap();
    assert!(p.pop().is_some(), "a 0.2 ms skew pairs at once");
    // A skew near the tolerance still waits: the next frame may be nearer.
    p.push(0, frame(1, 2_000_000_000)).unwrap();
    p.push(1, frame(1, 2_000_000_000 + tol * 3 / 4)).unwrap();
    assert!(
        p.pop().is_none(),
        "decided only once cam0's next frame arrives"
    );
    p.push(0, frame(2, 2_000_000_000 + PERIOD_NS)).unwrap();
    assert!(p.pop().is_some());
}
