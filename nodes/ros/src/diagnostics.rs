//! A node's health on `/diagnostics` (diagnostic_msgs/DiagnosticArray, one
//! DiagnosticStatus named after the node), once a second, as
//! `diagnostic_updater` publishes it and `rqt_robot_monitor` and Foxglove's
//! diagnostics panel read it.
//!
//! [`Health`] keeps what a node counts — messages in and out per topic,
//! event totals (dropped images, stale inputs, safe commands), values (the
//! model version) — and the time each of its handlers took (the executor
//! measures it: from a wake to the next wait). [`Health::report`] turns one
//! window of it into a status: rates in Hz, the totals, loop time p50 / p99 /
//! max, and the level: WARN when a counter marked as a problem rose in the
//! window (the message says which and by how much) or when inputs stopped
//! coming, OK otherwise. The [`crate::Executor`] publishes it while the node
//! waits, so a node blocked on its inputs still reports.

use oil_msgs::builtin_interfaces::Time;
use oil_msgs::diagnostic_msgs::{level, DiagnosticArray, DiagnosticStatus, KeyValue};
use oil_msgs::std_msgs::Header;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// How often a node reports.
pub const PERIOD: Duration = Duration::from_secs(1);

/// A node that had inputs and then none for this long reports WARN.
pub const INPUT_SILENCE: Duration = Duration::from_secs(3);

/// A total and its value at the last report.
#[derive(Debug, Clone, Copy, Default)]
struct Counter {
    total: u64,
    reported: u64,
    /// Its rise in a window is a problem (the level goes to WARN).
    problem: bool,
}

impl Counter {
    fn rise(&self) -> u64 {
        self.total.saturating_sub(self.reported)
    }
}

/// What a node counts for its `/diagnostics`; see the module doc.
#[derive(Debug, Clone)]
pub struct Health {
    name: String,
    hardware_id: String,
    window_start: Instant,
    inputs: BTreeMap<String, Counter>,
    outputs: BTreeMap<String, Counter>,
    counters: BTreeMap<&'static str, Counter>,
    values: BTreeMap<&'static str, String>,
    loop_ms: Vec<f64>,
    last_input: Option<Instant>,
}

/// The `q` quantile (0..1) of sorted `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v[((v.len() - 1) as f64 * q).round() as usize]
}

impl Health {
    /// The health of node `name`, running for `hardware_id` (the vehicle).
    pub fn new(name: &str, hardware_id: &str, now: Instant) -> Health {
        Health {
            name: name.into(),
            hardware_id: hardware_id.into(),
            window_start: now,
            inputs: BTreeMap::new(),
            outputs: BTreeMap::new(),
            counters: BTreeMap::new(),
            values: BTreeMap::new(),
            loop_ms: Vec::new(),
            last_input: None,
        }
    }

    /// `n` messages arrived on `topic`.
    pub fn received(&mut self, topic: &str, n: usize, now: Instant) {
        if n == 0 {
            return;
        }
        self.last_input = Some(now);
        match self.inputs.get_mut(topic) {
            Some(c) => c.total += n as u64,
            None => {
                self.inputs.insert(topic.to_string(), Counter { total: n as u64, ..Counter::default() });
            }
        }
    }

    /// A message went out on `topic`.
    pub fn sent(&mut self, topic: &str) {
        match self.outputs.get_mut(topic) {
            Some(c) => c.total += 1,
            None => {
                self.outputs.insert(topic.to_string(), Counter { total: 1, ..Counter::default() });
            }
        }
    }

    /// The node's own total of `key` (it keeps counting; the report shows the rise).
    pub fn total(&mut self, key: &'static str, total: u64) {
        self.counters.entry(key).or_default().total = total;
    }

    /// The same for a count whose rise is a problem: dropped or stale
    /// inputs, safe commands. A rise in a window makes the report WARN.
    pub fn problem_total(&mut self, key: &'static str, total: u64) {
        let c = self.counters.entry(key).or_default();
        c.total = total;
        c.problem = true;
    }

    /// A value to show as it is (the model version, the mode).
    pub fn set(&mut self, key: &'static str, value: impl ToString) {
        self.values.insert(key, value.to_string());
    }

    /// One handler took `d` (the executor measures it).
    pub fn handled(&mut self, d: Duration) {
        if self.loop_ms.len() < 1_000_000 {
            self.loop_ms.push(d.as_secs_f64() * 1e3);
        }
    }

    /// The status of the window from the last report to `now`; starts the next window.
    pub fn report(&mut self, now: Instant) -> DiagnosticStatus {
        let secs = now.saturating_duration_since(self.window_start).as_secs_f64().max(1e-3);
        let mut values = Vec::new();
        let mut kv = |key: String, value: String| values.push(KeyValue { key, value });
        for (dir, map) in [("in", &mut self.inputs), ("out", &mut self.outputs)] {
            for (topic, c) in map.iter_mut() {
                kv(format!("{dir} {topic} [Hz]"), format!("{:.1}", c.rise() as f64 / secs));
                c.reported = c.total;
            }
        }
        let mut problems = Vec::new();
        for (key, c) in self.counters.iter_mut() {
            if c.problem && c.rise() > 0 {
                problems.push(format!("{} {key}", c.rise()));
            }
            kv(key.to_string(), c.total.to_string());
            c.reported = c.total;
        }
        for (key, v) in &self.values {
            kv(key.to_string(), v.clone());
        }
        self.loop_ms.sort_by(|a, b| a.total_cmp(b));
        let handled = self.loop_ms.len();
        kv("handled [Hz]".into(), format!("{:.1}", handled as f64 / secs));
        kv("loop p50 [ms]".into(), format!("{:.3}", quantile(&self.loop_ms, 0.5)));
        kv("loop p99 [ms]".into(), format!("{:.3}", quantile(&self.loop_ms, 0.99)));
        kv("loop max [ms]".into(), format!("{:.3}", self.loop_ms.last().copied().unwrap_or(0.0)));
        self.loop_ms.clear();
        if let Some(silent) = self.last_input.map(|t| now.saturating_duration_since(t)).filter(|s| *s >= INPUT_SILENCE) {
            problems.push(format!("no input for {:.1} s", silent.as_secs_f64()));
        }
        self.window_start = now;
        let (level, message) = if problems.is_empty() {
            (level::OK, "OK".to_string())
        } else {
            (level::WARN, format!("{} in the last {secs:.1} s", problems.join(", ")))
        };
        DiagnosticStatus { level, name: format!("{}: node", self.name), message, hardware_id: self.hardware_id.clone(), values }
    }

    /// [`Health::report`] as the message to publish, stamped `stamp`.
    pub fn array(&mut self, now: Instant, stamp: Time) -> DiagnosticArray {
        DiagnosticArray { header: Header::new(stamp, ""), status: vec![self.report(now)] }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value<'a>(s: &'a DiagnosticStatus, key: &str) -> &'a str {
        s.value(key).unwrap_or_else(|| panic!("no {key} in {:?}", s.values))
    }

    #[test]
    fn rates_are_per_window_and_totals_keep_counting() {
        let t0 = Instant::now();
        let mut h = Health::new("simulator", "car", t0);
        for k in 0..120 {
            h.received("/cmd", 1, t0 + Duration::from_millis(k * 8));
            h.sent("/odom");
        }
        h.total("resets", 2);
        h.set("mode", "lockstep");
        let s = h.report(t0 + Duration::from_secs(2));
        assert_eq!((s.level, s.message.as_str(), s.name.as_str(), s.hardware_id.as_str()), (level::OK, "OK", "simulator: node", "car"));
        assert_eq!((value(&s, "in /cmd [Hz]"), value(&s, "out /odom [Hz]")), ("60.0", "60.0"));
        assert_eq!((value(&s, "resets"), value(&s, "mode")), ("2", "lockstep"));
        // The next window starts empty: no messages, rate 0, totals as they are.
        let s = h.report(t0 + Duration::from_millis(2500));
        assert_eq!((value(&s, "in /cmd [Hz]"), value(&s, "resets")), ("0.0", "2"));
    }

    #[test]
    fn a_rising_problem_count_warns_with_what_and_how_many_then_clears() {
        let t0 = Instant::now();
        let mut h = Health::new("control", "car", t0);
        h.problem_total("safe_commands", 0);
        h.received("/odom", 1, t0);
        assert_eq!(h.report(t0 + PERIOD).level, level::OK);
        h.received("/odom", 1, t0 + PERIOD);
        h.problem_total("safe_commands", 3);
        let s = h.report(t0 + PERIOD * 2);
        assert_eq!(s.level, level::WARN);
        assert_eq!(s.message, "3 safe_commands in the last 1.0 s");
        assert_eq!(value(&s, "safe_commands"), "3");
        h.received("/odom", 1, t0 + PERIOD * 2);
        assert_eq!(h.report(t0 + PERIOD * 3).level, level::OK, "no new safe command");
    }

    #[test]
    fn inputs_that_stop_coming_warn() {
        let t0 = Instant::now();
        let mut h = Health::new("teacher_1", "car", t0);
        assert_eq!(h.report(t0 + PERIOD * 5).level, level::OK, "a node that never had input is not silent");
        h.received("/odom", 3, t0 + PERIOD * 5);
        let s = h.report(t0 + PERIOD * 9);
        assert_eq!(s.level, level::WARN);
        assert!(s.message.starts_with("no input for 4.0 s"), "{}", s.message);
    }

    #[test]
    fn loop_time_quantiles_come_from_the_handlers_of_the_window() {
        let t0 = Instant::now();
        let mut h = Health::new("perception", "uav", t0);
        for k in 1..=100 {
            h.handled(Duration::from_micros(k * 100));
        }
        let s = h.report(t0 + PERIOD);
        assert_eq!(value(&s, "handled [Hz]"), "100.0");
        assert_eq!(value(&s, "loop p50 [ms]"), "5.100");
        assert_eq!(value(&s, "loop p99 [ms]"), "9.900");
        assert_eq!(value(&s, "loop max [ms]"), "10.000");
        assert_eq!(value(&h.report(t0 + PERIOD * 2), "loop max [ms]"), "0.000", "a new window");
    }
}
