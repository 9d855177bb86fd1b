//! The one place a node waits. [`Executor`] blocks on the readiness of the
//! node's subscriptions (mio, as rustdds and ros2-client expose them), of a
//! [`Waker`] that worker threads ring, and of an optional deadline — so an
//! idle node sleeps in the kernel instead of polling. It owns the stop
//! signal (SIGINT / SIGTERM), the idle timeout (`max_idle_s`), the node's
//! `/diagnostics` (it measures each handler, from a wake to the next wait,
//! and publishes the node's [`Health`] once a second while it waits, and a
//! last time as it stops: [`Executor::report_health`], [`Executor::finish`]),
//! and the JSON line each node prints when it exits; [`Throttle`]
//! rate-limits warnings.
//!
//! Readiness is edge-triggered: after a wake the node takes every sample
//! waiting on each of its inputs (see [`drain`]) before it waits again.

use crate::diagnostics::{Health, PERIOD};
use crate::Publisher;
use crate::{RosError, RosNode};
use oil_msgs::diagnostic_msgs::DiagnosticArray;
use oil_msgs::topics;
use rustdds::mio1::{event::Source, Events, Interest, Poll, Token, Waker};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long a wait lasts at most before the stop flag is looked at again:
/// the signal handler only sets the flag, so this bounds how late a node
/// notices SIGINT (ten wake-ups a second cost nothing measurable).
const STOP_CHECK: Duration = Duration::from_millis(100);

/// How long a finishing node lingers after its last `/diagnostics` report, so
/// that it goes out before the process exits (CI once recorded none of a short
/// run's final reports).
const FINAL_REPORT_LINGER: Duration = Duration::from_millis(150);

/// The token of the executor's own [`Waker`].
const WAKER: Token = Token(0);

/// Why [`Executor::wait`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// An input may have data (or a worker rang the waker): drain the inputs.
    Ready,
    /// The deadline given to `wait` has passed.
    Deadline,
    /// SIGINT, SIGTERM or [`Executor::stop_flag`]: finish and exit.
    Stop,
    /// No input for the idle timeout: exit.
    Idle,
}

/// Waits on a node's inputs; see the module doc.
pub struct Executor {
    poll: Poll,
    events: Events,
    waker: Arc<Waker>,
    stop: Arc<AtomicBool>,
    next_token: usize,
    idle_timeout: Option<Duration>,
    last_input: Instant,
    first: bool,
    wakes: u64,
    health: Health,
    /// Where the health goes, once [`Executor::report_health`] gave it a topic.
    diagnostics: Option<Publisher<DiagnosticArray>>,
    next_report: Instant,
    /// When the last wait returned: the handler running since.
    handling_since: Option<Instant>,
    report_failures: Throttle,
}

fn io(what: &str, e: std::io::Error) -> RosError {
    RosError::Executor(format!("{what}: {e}"))
}

impl Executor {
    /// An executor that stops on SIGINT / SIGTERM and, with `idle_timeout`,
    /// after that long without input.
    pub fn new(idle_timeout: Option<Duration>) -> Result<Executor, RosError> {
        let exec = Executor::without_signals(idle_timeout)?;
        crate::signals::stop_on_signals(&exec.stop)?;
        Ok(exec)
    }

    /// The same without the signal handlers: stopped through [`Executor::stop_flag`] only
    /// (tests, and nodes embedded in another program).
    pub fn without_signals(idle_timeout: Option<Duration>) -> Result<Executor, RosError> {
        let poll = Poll::new().map_err(|e| io("creating the poll", e))?;
        let waker = Arc::new(Waker::new(poll.registry(), WAKER).map_err(|e| io("creating the waker", e))?);
        Ok(Executor {
            poll,
            events: Events::with_capacity(64),
            waker,
            stop: Arc::new(AtomicBool::new(false)),
            next_token: 1,
            idle_timeout: idle_timeout.filter(|d| !d.is_zero()),
            last_input: Instant::now(),
            first: true,
            wakes: 0,
            health: Health::new("", "", Instant::now()),
            diagnostics: None,
            next_report: Instant::now() + PERIOD,
            handling_since: None,
            report_failures: Throttle::per_second(),
        })
    }

    /// Publishes the node's [`Health`] on `/diagnostics` once a second from
    /// now on (as `node`, for `hardware_id`: the vehicle), and a last time
    /// at [`Executor::finish`].
    pub fn report_health(&mut self, node: &mut RosNode, hardware_id: &str) -> Result<(), RosError> {
        self.diagnostics = Some(node.publish_on(&topics::DIAGNOSTICS)?);
        let now = Instant::now();
        self.health = Health::new(node.name(), hardware_id, now);
        self.next_report = now + PERIOD;
        Ok(())
    }

    /// What the node counts for its `/diagnostics`.
    pub fn health(&mut self) -> &mut Health {
        &mut self.health
    }

    /// Publishes the health now (the window since the last report).
    fn publish_health(&mut self, now: Instant) {
        self.next_report = now + PERIOD;
        let Some(out) = &self.diagnostics else { return };
        let stamp = oil_msgs::builtin_interfaces::Time::from_nanos(
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos().min(i64::MAX as u128) as i64),
        );
        if let Err(e) = out.publish(self.health.array(now, stamp)) {
            if self.report_failures.ready() {
                tracing::warn!(error = %e, "could not publish /diagnostics");
            }
        }
    }

    /// Publishes the health if a report is due: for a node that works
    /// between waits for longer than a report period (training).
    pub fn report_if_due(&mut self) {
        if let Some(t) = self.handling_since.take() {
            self.health.handled(t.elapsed());
            self.handling_since = Some(Instant::now());
        }
        let now = Instant::now();
        if now >= self.next_report {
            self.publish_health(now);
        }
    }

    /// The node is done: its last `/diagnostics` report, then its summary line on stdout.
    pub fn finish(&mut self, summary: &serde_json::Value) {
        if let Some(t) = self.handling_since.take() {
            self.health.handled(t.elapsed());
        }
        self.publish_health(Instant::now());
        if self.diagnostics.is_some() {
            // A reliable sample still in the writer is lost when the process exits
            // (ros2-client offers no wait for acknowledgements): the last report gets a moment.
            std::thread::sleep(FINAL_REPORT_LINGER);
        }
        print_summary(summary);
    }

    /// `max_idle_s` as a node parameter gives it: 0 (or less, or not finite) = never.
    pub fn idle_timeout_s(max_idle_s: f64) -> Option<Duration> {
        (max_idle_s.is_finite() && max_idle_s > 0.0).then(|| Duration::from_secs_f64(max_idle_s))
    }

    /// Wakes this executor when `source` (a subscription) becomes readable.
    pub fn watch<S: Source + ?Sized>(&mut self, source: &mut S) -> Result<(), RosError> {
        let token = Token(self.next_token);
        self.next_token += 1;
        self.poll.registry().register(source, token, Interest::READABLE).map_err(|e| io("registering an input", e))
    }

    /// A handle that wakes the executor from another thread (a model loader, a timer).
    pub fn waker(&self) -> Arc<Waker> {
        Arc::clone(&self.waker)
    }

    /// The flag that stops the executor; set it from anywhere.
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// True once a stop was requested.
    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Restarts the idle timeout: call when an input brought data.
    pub fn input_arrived(&mut self) {
        self.last_input = Instant::now();
    }

    /// How many times a wait returned [`Wake::Ready`].
    pub fn wakes(&self) -> u64 {
        self.wakes
    }

    /// Blocks until an input is readable, `deadline` passes, a stop is
    /// requested or the idle timeout runs out. The first call returns
    /// [`Wake::Ready`] at once, for samples that arrived before `watch`.
    /// The time since the last wait returned counts as one handler's.
    pub fn wait(&mut self, deadline: Option<Instant>) -> Result<Wake, RosError> {
        if let Some(t) = self.handling_since.take() {
            self.health.handled(t.elapsed());
        }
        let wake = self.wait_for(deadline)?;
        if matches!(wake, Wake::Ready | Wake::Deadline) {
            self.handling_since = Some(Instant::now());
        }
        Ok(wake)
    }

    fn wait_for(&mut self, deadline: Option<Instant>) -> Result<Wake, RosError> {
        if self.first {
            self.first = false;
            self.wakes += 1;
            return Ok(Wake::Ready);
        }
        loop {
            if self.stopping() {
                return Ok(Wake::Stop);
            }
            let now = Instant::now();
            if deadline.is_some_and(|d| now >= d) {
                return Ok(Wake::Deadline);
            }
            let idle_end = self.idle_timeout.map(|t| self.last_input + t);
            if idle_end.is_some_and(|e| now >= e) {
                return Ok(Wake::Idle);
            }
            if self.diagnostics.is_some() && now >= self.next_report {
                self.publish_health(now);
            }
            let report = self.diagnostics.is_some().then_some(self.next_report);
            let until = [deadline, idle_end, report].into_iter().flatten().min();
            let timeout = until.map_or(STOP_CHECK, |u| u.saturating_duration_since(now).min(STOP_CHECK));
            match self.poll.poll(&mut self.events, Some(timeout)) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(io("waiting for input", e)),
            }
            if !self.events.is_empty() {
                self.wakes += 1;
                return Ok(Wake::Ready);
            }
        }
    }
}

/// Takes every sample `take` yields until it has none; a sample that cannot
/// be read is counted in `unreadable` and skipped (bounded, so that a
/// reader that keeps failing cannot hold the node). Returns how many
/// samples `each` got.
pub fn drain<T, E: std::fmt::Display>(
    mut take: impl FnMut() -> Result<Option<T>, E>,
    mut each: impl FnMut(T),
    unreadable: &mut u64,
) -> usize {
    let mut got = 0;
    for _ in 0..100_000 {
        match take() {
            Ok(Some(x)) => {
                each(x);
                got += 1;
            }
            Ok(None) => break,
            Err(e) => {
                *unreadable += 1;
                if *unreadable == 1 || unreadable.is_power_of_two() {
                    tracing::warn!(error = %e, unreadable = *unreadable, "sample dropped: could not be read");
                }
            }
        }
    }
    got
}

/// At most one warning per period.
#[derive(Debug, Clone)]
pub struct Throttle {
    period: Duration,
    last: Option<Instant>,
    suppressed: u64,
}

impl Throttle {
    /// One event per `period`.
    pub fn new(period: Duration) -> Throttle {
        Throttle { period, last: None, suppressed: 0 }
    }

    /// One a second, as the nodes warn.
    pub fn per_second() -> Throttle {
        Throttle::new(Duration::from_secs(1))
    }

    /// True when an event may go out now; otherwise counts it as suppressed.
    pub fn ready(&mut self) -> bool {
        if self.last.is_none_or(|l| l.elapsed() >= self.period) {
            self.last = Some(Instant::now());
            true
        } else {
            self.suppressed += 1;
            false
        }
    }

    /// Events held back so far.
    pub fn suppressed(&self) -> u64 {
        self.suppressed
    }
}

/// Prints a node's summary: one JSON object on one line of stdout, what
/// `oil launch` and the tests read when the node exits.
pub fn print_summary(summary: &serde_json::Value) {
    println!("{summary}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_wait_is_ready_then_an_idle_executor_sleeps_until_its_timeout() {
        let mut exec = Executor::without_signals(Some(Duration::from_millis(150))).unwrap();
        assert_eq!(exec.wait(None).unwrap(), Wake::Ready, "samples that came before watch are drained first");
        let t = Instant::now();
        assert_eq!(exec.wait(None).unwrap(), Wake::Idle);
        assert!(t.elapsed() >= Duration::from_millis(140), "{:?}", t.elapsed());
        assert_eq!(exec.wakes(), 1, "nothing woke it in between");
    }

    #[test]
    fn a_waker_rung_from_another_thread_wakes_the_executor() {
        let mut exec = Executor::without_signals(None).unwrap();
        exec.wait(None).unwrap();
        let waker = exec.waker();
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(30));
            waker.wake().unwrap();
        });
        assert_eq!(exec.wait(Some(Instant::now() + Duration::from_secs(5))).unwrap(), Wake::Ready);
        t.join().unwrap();
    }

    #[test]
    fn a_deadline_and_the_stop_flag_end_the_wait() {
        let mut exec = Executor::without_signals(None).unwrap();
        exec.wait(None).unwrap();
        let t = Instant::now();
        assert_eq!(exec.wait(Some(t + Duration::from_millis(20))).unwrap(), Wake::Deadline);
        let stop = exec.stop_flag();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            stop.store(true, Ordering::Relaxed);
        });
        assert_eq!(exec.wait(None).unwrap(), Wake::Stop);
        assert!(t.elapsed() < Duration::from_secs(2));
    }

    #[test]
    fn input_restarts_the_idle_timeout_and_zero_means_never() {
        assert_eq!(Executor::idle_timeout_s(0.0), None);
        assert_eq!(Executor::idle_timeout_s(f64::NAN), None);
        assert_eq!(Executor::idle_timeout_s(-1.0), None);
        assert_eq!(Executor::idle_timeout_s(0.5), Some(Duration::from_millis(500)));
        let mut exec = Executor::without_signals(Some(Duration::from_millis(100))).unwrap();
        exec.wait(None).unwrap();
        std::thread::sleep(Duration::from_millis(60));
        exec.input_arrived();
        let t = Instant::now();
        assert_eq!(exec.wait(None).unwrap(), Wake::Idle);
        assert!(t.elapsed() >= Duration::from_millis(90), "{:?}", t.elapsed());
    }

    #[test]
    fn drain_takes_everything_and_skips_unreadable_samples() {
        let mut queue: Vec<Result<Option<u32>, String>> = vec![Ok(Some(1)), Err("bad CDR".into()), Ok(Some(2)), Ok(None), Ok(Some(9))];
        queue.reverse();
        let (mut got, mut bad) = (Vec::new(), 0);
        let n = drain(|| queue.pop().unwrap_or(Ok(None)), |x| got.push(x), &mut bad);
        assert_eq!((n, got, bad), (2, vec![1, 2], 1));
    }

    #[test]
    fn a_throttle_lets_one_event_through_per_period() {
        let mut t = Throttle::new(Duration::from_secs(3600));
        assert!(t.ready());
        assert!(!t.ready());
        assert!(!t.ready());
        assert_eq!(t.suppressed(), 2);
        assert!(Throttle::new(Duration::ZERO).ready());
    }
}
