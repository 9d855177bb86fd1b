//! Pairs the waypoints and the odometry of one instant: messages arrive on
//! two topics in any order; a pair is ready when both of one stamp are in,
//! and only a stamp newer than the last one handed out is (older ones are
//! dropped), so a controller answers each frame once, newest first. Time
//! that goes back by more than [`JUMP_BACK_S`] (a restarted simulator, a
//! replayed bag) starts over, and time that skips ahead by more than
//! [`SKIP_AHEAD_S`] (the simulator restored a snapshot or reset the lap, a
//! long dropout) is a new episode: both say so, so that a controller can
//! reset its state.

use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use std::collections::BTreeMap;

/// A stamp this much older than the last one means the clock was reset.
pub const JUMP_BACK_S: f64 = 1.0;

/// A stamp this much newer than the last one starts a new episode (the
/// simulator's `episode_gap_s` is larger).
pub const SKIP_AHEAD_S: f64 = 0.5;

/// Waypoints and odometry waiting for their partner.
#[derive(Debug, Default)]
pub struct ObservationSync {
    paths: BTreeMap<Time, Path>,
    odoms: BTreeMap<Time, Odometry>,
    last: Option<Time>,
    restarted: bool,
    repeated: bool,
    skipped: u64,
}

impl ObservationSync {
    /// An empty synchroniser.
    pub fn new() -> ObservationSync {
        ObservationSync::default()
    }

    /// Adds waypoints (of the frame handed out last: noted as a repeat).
    pub fn push_path(&mut self, p: Path) {
        if Some(p.header.stamp) == self.last {
            self.repeated = true;
        } else {
            self.paths.insert(p.header.stamp, p);
        }
    }

    /// Adds odometry (of the frame handed out last: noted as a repeat).
    pub fn push_odometry(&mut self, o: Odometry) {
        if Some(o.header.stamp) == self.last {
            self.repeated = true;
        } else {
            self.odoms.insert(o.header.stamp, o);
        }
    }

    /// True once after waypoints or odometry of the frame handed out last came
    /// again — a realtime simulator sends a frame again while its command has
    /// not come (lost or late), so the controller should send that answer
    /// again; clears the flag.
    pub fn take_repeated(&mut self) -> bool {
        std::mem::take(&mut self.repeated)
    }

    /// True once after time went back or skipped ahead (see [`JUMP_BACK_S`],
    /// [`SKIP_AHEAD_S`]); clears the flag.
    pub fn take_restarted(&mut self) -> bool {
        std::mem::take(&mut self.restarted)
    }

    /// Complete frames never handed out because a newer one was ready first
    /// (the node was busy): stale inputs, for its `/diagnostics`.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// The stamp handed out last.
    pub fn last(&self) -> Option<Time> {
        self.last
    }

    /// The newest complete pair newer than the last one handed out; everything
    /// up to its stamp is dropped.
    pub fn take_ready(&mut self) -> Option<(Time, Path, Odometry)> {
        let complete = |s: &Self, t: &Time| s.odoms.contains_key(t);
        if let Some(l) = self.last {
            let jumped = self.paths.keys().any(|t| complete(self, t) && l.as_secs_f64() - t.as_secs_f64() > JUMP_BACK_S);
            if jumped && !self.paths.keys().any(|t| complete(self, t) && *t > l) {
                tracing::info!(last = l.as_secs_f64(), "time went back: starting over");
                self.last = None;
                self.restarted = true;
            }
        }
        let last = self.last;
        let stamp = self.paths.keys().rev().find(|t| complete(self, t) && last.is_none_or(|l| **t > l)).copied()?;
        let path = self.paths.remove(&stamp)?;
        let odom = self.odoms.remove(&stamp)?;
        let (paths, odoms) = (&self.paths, &self.odoms);
        self.skipped += paths.keys().filter(|t| **t < stamp && odoms.contains_key(t)).count() as u64;
        self.paths.retain(|t, _| *t > stamp);
        self.odoms.retain(|t, _| *t > stamp);
        if last.is_some_and(|l| stamp.as_secs_f64() - l.as_secs_f64() > SKIP_AHEAD_S) {
            self.restarted = true;
        }
        self.last = Some(stamp);
        Some((stamp, path, odom))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_msgs::std_msgs::Header;

    /// Frame `k` of a stream at 10 Hz (stamps 20.k s); frame 0 is a clock restarted at 0.
    fn stamp(k: u32) -> Time {
        if k == 0 {
            Time { sec: 0, nanosec: 0 }
        } else {
            Time { sec: 20, nanosec: k * 100_000_000 }
        }
    }

    fn path(k: u32) -> Path {
        Path { header: Header::new(stamp(k), "base_link"), poses: Vec::new() }
    }

    fn odom(k: u32) -> Odometry {
        Odometry { header: Header::new(stamp(k), "odom"), ..Odometry::default() }
    }

    #[test]
    fn pairs_by_stamp_newest_first_and_never_goes_back() {
        let mut s = ObservationSync::new();
        s.push_path(path(1));
        assert!(s.take_ready().is_none());
        s.push_path(path(2));
        s.push_odometry(odom(2));
        s.push_odometry(odom(1));
        assert_eq!(s.take_ready().map(|(t, ..)| t), Some(stamp(2)));
        // Frame 1 is older than 2: dropped, never handed out, and counted as skipped.
        assert!(s.take_ready().is_none());
        assert_eq!(s.skipped(), 1);
        s.push_odometry(odom(1));
        s.push_path(path(1));
        assert!(s.take_ready().is_none());
        s.push_odometry(odom(3));
        s.push_path(path(3));
        let (t, p, o) = s.take_ready().unwrap();
        assert_eq!((t, p.header.stamp, o.header.stamp), (stamp(3), stamp(3), stamp(3)));
        assert_eq!(s.last(), Some(stamp(3)));
        assert!(!s.take_restarted());
        // Frame 3 again (sent again by a realtime simulator): a repeat, not a new pair.
        assert!(!s.take_repeated());
        s.push_odometry(odom(3));
        assert!(s.take_ready().is_none());
        assert!(s.take_repeated() && !s.take_repeated());
        // A restarted clock: frame 0 after frame 3 starts over.
        s.push_path(path(0));
        s.push_odometry(odom(0));
        assert_eq!(s.take_ready().map(|(t, ..)| t), Some(stamp(0)));
        assert!(s.take_restarted());
        assert!(!s.take_restarted());
    }

    fn at(t: f64) -> (Path, Odometry) {
        let stamp = Time::from_secs_f64(t);
        (
            Path { header: Header::new(stamp, "base_link"), poses: Vec::new() },
            Odometry { header: Header::new(stamp, "odom"), ..Odometry::default() },
        )
    }

    #[test]
    fn a_gap_in_time_starts_a_new_episode() {
        let mut s = ObservationSync::new();
        for t in [10.0, 10.05, 10.1] {
            let (p, o) = at(t);
            s.push_path(p);
            s.push_odometry(o);
            assert!(s.take_ready().is_some());
            assert!(!s.take_restarted(), "consecutive frames at {t}");
        }
        // The simulator restored a snapshot: its clock skipped ahead by its episode gap.
        let (p, o) = at(11.1);
        s.push_path(p);
        s.push_odometry(o);
        assert!(s.take_ready().is_some());
        assert!(s.take_restarted());
        let (p, o) = at(11.15);
        s.push_path(p);
        s.push_odometry(o);
        assert!(s.take_ready().is_some());
        assert!(!s.take_restarted());
    }
}
