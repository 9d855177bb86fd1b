//! Fuzzing of every decoder of data from outside, on the stable toolchain:
//! a seeded mutation loop ([`mutator`], AFL's havoc operators and a
//! dictionary per format) over seed corpora taken from real data (the
//! reference bags, the committed tracks and parameter files, exported
//! networks), each input run in [`runner`] with panics caught and slow
//! inputs counted as hangs; the [`targets`] are the decoders as the nodes
//! and `oil bag` call them.
//!
//! Why not a coverage-guided fuzzer: cargo-fuzz (libFuzzer) and AFL need a
//! nightly toolchain or their own compilers, and bolero's fuzzing engines
//! likewise; the suite and CI run stable Rust. A deterministic mutation
//! loop runs in `cargo test` with a bounded budget, any input of a long run
//! can be made again from its number, and a crash is a plain test.
//!
//! # Example
//!
//! ```
//! use oil_fuzz::{runner, targets::Target};
//! use std::time::Duration;
//!
//! let corpus = vec![b"0.5".to_vec()];
//! let budget = runner::Budget { seed: 1, from: 0, inputs: 200, time: Duration::from_secs(5), hang: Duration::from_secs(2), save_to: None };
//! let report = runner::run(Target::Track, &corpus, &budget, &mut |_| {});
//! assert_eq!((report.inputs, report.panics.len()), (200, 0));
//! ```

#![warn(missing_docs)]

pub mod mutator;
pub mod runner;
pub mod targets;

/// The repository this crate was built from: where the seed corpora are.
pub fn repository_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
