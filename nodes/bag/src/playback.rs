//! The timing of a replay: each message is due at its log time's offset
//! from the first message, divided by the rate; each loop starts again at
//! the first message after the last one of the previous pass.

use std::time::Duration;

/// Offsets of a replay, message by message.
#[derive(Debug, Clone)]
pub struct Playback {
    rate: f64,
    first_log: Option<u64>,
    /// Where the current pass starts, on the replay's own time line.
    pass_start: Duration,
    last: Duration,
}

impl Playback {
    /// A replay at `rate` times the recorded speed (must be positive and finite).
    pub fn new(rate: f64) -> Result<Playback, String> {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(format!("rate must be a positive number, got {rate}"));
        }
        Ok(Playback { rate, first_log: None, pass_start: Duration::ZERO, last: Duration::ZERO })
    }

    /// When the message logged at `log_time` (ns) is due, from the start of the replay.
    pub fn due(&mut self, log_time: u64) -> Duration {
        let first = *self.first_log.get_or_insert(log_time);
        let offset = Duration::from_secs_f64(log_time.saturating_sub(first) as f64 * 1e-9 / self.rate);
        self.last = self.pass_start + offset;
        self.last
    }

    /// Starts the next pass of a loop right after the last message.
    pub fn next_pass(&mut self) {
        self.pass_start = self.last;
        self.first_log = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_scale_with_rate_and_loops_continue() {
        let mut p = Playback::new(2.0).expect("rate");
        assert_eq!(p.due(1_000_000_000), Duration::ZERO);
        assert_eq!(p.due(2_000_000_000), Duration::from_millis(500));
        assert_eq!(p.due(3_000_000_000), Duration::from_secs(1));
        p.next_pass();
        assert_eq!(p.due(1_000_000_000), Duration::from_secs(1));
        assert_eq!(p.due(2_000_000_000), Duration::from_millis(1500));
    }

    #[test]
    fn refuses_bad_rates() {
        assert!(Playback::new(0.0).is_err());
        assert!(Playback::new(f64::NAN).is_err());
        assert!(Playback::new(-1.0).is_err());
    }
}
