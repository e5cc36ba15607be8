//! Pairs the frames of two free-running cameras by capture time.
//!
//! Two frames pair when each is the other's nearest neighbour in time and
//! they are less than the tolerance apart (default: half a frame period).
//! Frames without such a partner are dropped and counted; the skew of the
//! pairs is summarised, and a run of unmatched frames — the streams having
//! drifted apart by more than the tolerance — is reported as the streams
//! being out of sync. The same code pairs live cameras, recordings and the
//! simulator, since all of them carry monotonic capture timestamps.

use std::collections::VecDeque;

use crate::frame::{Frame, FrameError, FrameSource};
use crate::seq::SeqTracker;

/// Consecutive unmatched frames of one camera that count as lost sync.
const OUT_OF_SYNC_RUN: u32 = 3;

/// The default tolerance: half the frame period.
pub fn default_tolerance_ns(fps: f64) -> u64 {
    (0.5e9 / fps).round() as u64
}

/// Two frames taken at (nearly) the same time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pair {
    pub frames: [Frame; 2],
}

impl Pair {
    /// `t1 - t0` in nanoseconds.
    pub fn skew_ns(&self) -> i64 {
        self.frames[1].t_ns as i64 - self.frames[0].t_ns as i64
    }

    /// The pair's time: midway between its frames.
    pub fn t_ns(&self) -> u64 {
        let [a, b] = [self.frames[0].t_ns, self.frames[1].t_ns];
        a.min(b) + a.abs_diff(b) / 2
    }
}

/// What pairing has done so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PairStats {
    pub pairs: u64,
    /// Frames of each camera dropped for want of a partner.
    pub unmatched: [u64; 2],
    /// Frames missing from each camera's sequence numbers (never delivered).
    pub seq_gaps: [u64; 2],
    /// Times the streams lost sync (a run of unmatched frames).
    pub out_of_sync: u64,
    /// Largest distance from an unmatched frame to its nearest partner candidate.
    pub worst_unmatched_ns: u64,
    skew_sum_ns: f64,
    skew_sq_sum: f64,
    skew_max_abs_ns: u64,
}

impl PairStats {
    fn add_skew(&mut self, skew_ns: i64) {
        self.pairs += 1;
        self.skew_sum_ns += skew_ns as f64;
        self.skew_sq_sum += (skew_ns as f64).powi(2);
        self.skew_max_abs_ns = self.skew_max_abs_ns.max(skew_ns.unsigned_abs());
    }

    /// Mean of `t1 - t0` over the pairs, in milliseconds.
    pub fn skew_mean_ms(&self) -> f64 {
        if self.pairs == 0 {
            return 0.0;
        }
        self.skew_sum_ns / self.pairs as f64 / 1e6
    }

    /// Standard deviation of `t1 - t0`, in milliseconds.
    pub fn skew_std_ms(&self) -> f64 {
        if self.pairs == 0 {
            return 0.0;
        }
        let n = self.pairs as f64;
        let mean = self.skew_sum_ns / n;
        (self.skew_sq_sum / n - mean * mean).max(0.0).sqrt() / 1e6
    }

    /// Largest `|t1 - t0|` of a pair, in milliseconds.
    pub fn skew_max_abs_ms(&self) -> f64 {
        self.skew_max_abs_ns as f64 / 1e6
    }
}

impl std::fmt::Display for PairStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} pairs; unmatched cam0 {} cam1 {}; sequence gaps cam0 {} cam1 {}; skew t1-t0 mean {:.2} ms, std {:.2} ms, max |{:.2}| ms",
            self.pairs,
            self.unmatched[0],
            self.unmatched[1],
            self.seq_gaps[0],
            self.seq_gaps[1],
            self.skew_mean_ms(),
            self.skew_std_ms(),
            self.skew_max_abs_ms()
        )?;
        if self.out_of_sync > 0 {
            write!(
                f,
                "; OUT OF SYNC {} time(s), unmatched frames up to {:.1} ms from a partner",
                self.out_of_sync,
                self.worst_unmatched_ns as f64 / 1e6
            )?;
        }
        Ok(())
    }
}

/// Pairs frames pushed from two streams, each in capture order.
#[derive(Debug)]
pub struct Pairer {
    tolerance_ns: u64,
    names: [String; 2],
    queues: [VecDeque<Frame>; 2],
    ended: [bool; 2],
    seq: [SeqTracker; 2],
    unmatched_run: [u32; 2],
    stats: PairStats,
}

impl Pairer {
    /// `names` name the two streams in messages.
    pub fn new(tolerance_ns: u64, names: [String; 2]) -> Self {
        Self {
            tolerance_ns,
            names,
            queues: Default::default(),
            ended: [false; 2],
            seq: Default::default(),
            unmatched_run: [0; 2],
            stats: PairStats::default(),
        }
    }

    pub fn tolerance_ns(&self) -> u64 {
        self.tolerance_ns
    }

    /// Adds the next frame of camera `cam`; its timestamp must be later than
    /// that camera's previous one.
    pub fn push(&mut self, cam: usize, frame: Frame) -> Result<(), FrameError> {
        let gap = self.seq[cam].observe(&self.names[cam], &frame)?;
        if gap > 0 {
            tracing::debug!(camera = %self.names[cam], seq = frame.seq, missing = gap, "sequence gap");
        }
        self.stats.seq_gaps[cam] += gap;
        self.queues[cam].push_back(frame);
        Ok(())
    }

    /// Camera `cam` delivers no more frames.
    pub fn end(&mut self, cam: usize) {
        self.ended[cam] = true;
    }

    pub fn stats(&self) -> &PairStats {
        &self.stats
    }

    /// Frames of camera `cam` waiting for a decision.
    pub fn pending(&self, cam: usize) -> usize {
        self.queues[cam].len()
    }

    /// The next pair that can be decided now, dropping frames that cannot
    /// pair. `None` means more frames are needed (or both streams ended).
    pub fn pop(&mut self) -> Option<Pair> {
        loop {
            let (Some(a), Some(b)) = (self.queues[0].front(), self.queues[1].front()) else {
                // A stream that ended and is drained leaves the other's frames partnerless.
                for cam in 0..2 {
                    if self.ended[1 - cam] && self.queues[1 - cam].is_empty() {
                        while self.queues[cam].pop_front().is_some() {
                            self.stats.unmatched[cam] += 1;
                        }
                    }
                }
                return None;
            };
            let early = usize::from(b.t_ns < a.t_ns);
            let late = 1 - early;
            let (te, tl) = (self.queues[early][0].t_ns, self.queues[late][0].t_ns);
            let gap = tl - te;
            if gap >= self.tolerance_ns {
                self.drop_unmatched(early, gap);
                continue;
            }
            // The early frame's successor may be nearer to the late frame, so
            // waiting for it decides the pair. Under half the tolerance (a
            // quarter period by default) it cannot be: it would have to follow
            // the early frame by less than 2 × gap, under half a period, and no
            // camera delivers faster than its rate. Such pairs are decided at
            // once, which spares the estimator a frame period of latency.
            if gap > self.tolerance_ns / 2 {
                match self.queues[early].get(1) {
                    Some(next) if next.t_ns.abs_diff(tl) < gap => {
                        self.drop_unmatched(early, gap);
                        continue;
                    }
                    Some(_) => {}
                    None if self.ended[early] => {}
                    None => return None,
                }
            }
            let f0 = self.queues[0].pop_front().expect("front checked");
            let f1 = self.queues[1].pop_front().expect("front checked");
            let pair = Pair { frames: [f0, f1] };
            self.stats.add_skew(pair.skew_ns());
            self.unmatched_run = [0; 2];
            return Some(pair);
        }
    }

    fn drop_unmatched(&mut self, cam: usize, nearest_ns: u64) {
        let frame = self.queues[cam].pop_front().expect("front checked");
        self.stats.unmatched[cam] += 1;
        self.stats.worst_unmatched_ns = self.stats.worst_unmatched_ns.max(nearest_ns);
        self.unmatched_run[cam] += 1;
        if self.unmatched_run[cam] == OUT_OF_SYNC_RUN {
            self.stats.out_of_sync += 1;
            tracing::warn!(
                camera = %self.names[cam],
                seq = frame.seq,
                skew_ms = format!("{:.1}", nearest_ns as f64 / 1e6),
                tolerance_ms = format!("{:.1}", self.tolerance_ns as f64 / 1e6),
                "camera streams out of sync: {OUT_OF_SYNC_RUN} frames in a row had no partner within tolerance"
            );
        } else {
            tracing::trace!(camera = %self.names[cam], seq = frame.seq, "unmatched frame dropped");
        }
    }
}

/// Frames of two sources in (nearly) capture order: each call pulls from
/// the source that is behind in time, so neither runs ahead and fills its
/// queue while the other is read.
pub struct Interleave<'a> {
    sources: [&'a mut dyn FrameSource; 2],
    last_t: [Option<u64>; 2],
    done: [bool; 2],
}

impl<'a> Interleave<'a> {
    pub fn new(cam0: &'a mut dyn FrameSource, cam1: &'a mut dyn FrameSource) -> Self {
        Self {
            sources: [cam0, cam1],
            last_t: [None; 2],
            done: [false; 2],
        }
    }

    /// The camera the next call reads, or `None` when both have ended.
    pub fn next_cam(&self) -> Option<usize> {
        match self.done {
            [true, true] => None,
            [true, false] => Some(1),
            [false, true] => Some(0),
            [false, false] => Some(match self.last_t {
                [Some(a), Some(b)] => usize::from(b < a),
                [None, _] => 0,
                [Some(_), None] => 1,
            }),
        }
    }

    /// The next frame of the camera that is behind, `Ok(Some((cam, None)))`
    /// when that camera has just ended, `Ok(None)` when both have.
    pub fn next_frame(&mut self) -> Result<Option<(usize, Option<Frame>)>, FrameError> {
        let Some(cam) = self.next_cam() else {
            return Ok(None);
        };
        let frame = self.sources[cam].next_frame()?;
        match &frame {
            Some(f) => self.last_t[cam] = Some(f.t_ns),
            None => self.done[cam] = true,
        }
        Ok(Some((cam, frame)))
    }

    pub fn ended(&self, cam: usize) -> bool {
        self.done[cam]
    }

    pub fn name(&self, cam: usize) -> &str {
        self.sources[cam].name()
    }
}

/// Two sources paired: frames interleaved by time and fed to a [`Pairer`].
pub struct PairedSources<'a> {
    input: Interleave<'a>,
    pairer: Pairer,
}

impl<'a> PairedSources<'a> {
    pub fn new(
        cam0: &'a mut dyn FrameSource,
        cam1: &'a mut dyn FrameSource,
        tolerance_ns: u64,
    ) -> Self {
        let names = [cam0.name().to_string(), cam1.name().to_string()];
        Self {
            input: Interleave::new(cam0, cam1),
            pairer: Pairer::new(tolerance_ns, names),
        }
    }

    /// The next pair, or `None` when a source has ended and nothing more pairs.
    pub fn next_pair(&mut self) -> Result<Option<Pair>, FrameError> {
        loop {
            if let Some(pair) = self.pairer.pop() {
                return Ok(Some(pair));
            }
            // Once a stream has ended and its last frame is decided, nothing more pairs.
            if (0..2).any(|c| self.input.ended(c) && self.pairer.pending(c) == 0) {
                return Ok(None);
            }
            match self.input.next_frame()? {
                Some((cam, Some(frame))) => self.pairer.push(cam, frame)?,
                Some((cam, None)) => self.pairer.end(cam),
                None => return Ok(None),
            }
        }
    }

    pub fn stats(&self) -> &PairStats {
        self.pairer.stats()
    }
}

#[cfg(test)]
mod tests;
