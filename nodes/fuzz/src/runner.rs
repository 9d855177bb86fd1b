//! Runs a target over mutated inputs: every panic is caught (with its
//! message and the input's number, and the input saved when asked), every
//! input slower than the hang limit is counted as a hang. An abort (an
//! allocation that fails, a stack overflow) ends the process: the last
//! progress line names the input to make again (`--from I --inputs 1`).

use crate::mutator::Mutator;
use crate::targets::Target;
use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How many inputs, from which, and what to do with a crash.
#[derive(Debug, Clone)]
pub struct Budget {
    /// The mutation seed.
    pub seed: u64,
    /// The first input's number.
    pub from: u64,
    /// At most this many inputs.
    pub inputs: u64,
    /// And at most this long.
    pub time: Duration,
    /// An input that takes longer is a hang.
    pub hang: Duration,
    /// Where crashing and hanging inputs are written (none: not written).
    pub save_to: Option<PathBuf>,
}

/// One failure: the input's number and what happened.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// The input's number.
    pub input: u64,
    /// The panic's message, or how long it took.
    pub what: String,
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Inputs run.
    pub inputs: u64,
    /// Inputs that panicked.
    pub panics: Vec<Finding>,
    /// Inputs slower than the hang limit.
    pub hangs: Vec<Finding>,
    /// Inputs the target refused with an error (the expected outcome for most).
    pub refused: u64,
    /// Seconds in all.
    pub seconds: f64,
    /// The slowest input, seconds.
    pub slowest_s: f64,
}

impl Report {
    /// Inputs per second.
    pub fn rate(&self) -> f64 {
        self.inputs as f64 / self.seconds.max(1e-9)
    }
}

thread_local! {
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Runs `target` on `budget`'s inputs; `progress` sees the count now and then.
pub fn run(target: Target, corpus: &[Vec<u8>], budget: &Budget, progress: &mut dyn FnMut(u64)) -> Report {
    let mutator = Mutator::new(corpus, target.dictionary(), budget.seed);
    let previous_hook = std::panic::take_hook();
    // Panics are findings, not noise: keep each one's message and where it was.
    std::panic::set_hook(Box::new(|info| {
        let message = oil_core::guard::panic_message(info.payload()).unwrap_or_else(|| "panic".to_string());
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        LAST_PANIC.with(|p| *p.borrow_mut() = Some(format!("{message}{at}")));
    }));
    let mut report = Report::default();
    let start = Instant::now();
    for i in budget.from..budget.from.saturating_add(budget.inputs) {
        if start.elapsed() > budget.time {
            break;
        }
        let input = mutator.input(i);
        let t = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| target.run(&input)));
        let took = t.elapsed();
        report.inputs += 1;
        report.slowest_s = report.slowest_s.max(took.as_secs_f64());
        match outcome {
            Ok(Ok(())) => {}
            Ok(Err(_)) => report.refused += 1,
            Err(_) => {
                let what = LAST_PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| "panic".into());
                save(budget, target, i, "panic", &input);
                report.panics.push(Finding { input: i, what });
            }
        }
        if took > budget.hang {
            save(budget, target, i, "hang", &input);
            report.hangs.push(Finding { input: i, what: format!("{:.2} s", took.as_secs_f64()) });
        }
        if report.inputs % 1000 == 0 {
            progress(report.inputs);
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    std::panic::set_hook(previous_hook);
    report
}

fn save(budget: &Budget, target: Target, i: u64, kind: &str, input: &[u8]) {
    let Some(dir) = &budget.save_to else { return };
    let path = dir.join(format!("{}-{kind}-seed{}-input{i}.bin", target.name(), budget.seed));
    if let Err(e) = std::fs::create_dir_all(dir).and_then(|()| std::fs::write(&path, input)) {
        tracing::warn!(error = %e, path = %path.display(), "input not saved");
    }
}
