//! `oil`: the command-line front end of Observational Imitation Learning.
//! Thin: it reads files and flags, calls the libraries under nodes/ and prints.

mod commands;
mod image_io;
mod memory;
mod netns;
mod nodes;
mod plot;
mod report;
mod run_dir;
mod setup;
mod trace;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// Observational Imitation Learning for a car and a racing UAV.
#[derive(Parser)]
#[command(name = "oil", version, about, long_about = None)]
struct Cli {
    /// Log filter (also from RUST_LOG), e.g. `info` or `oil=debug`; DDS internals: `rustdds=warn`.
    #[arg(long, global = true, default_value = oil_ros::rosout::DEFAULT_LOG)]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate and inspect tracks.
    #[command(subcommand)]
    Track(commands::track::TrackCommand),
    /// Render one camera frame at a point of a track to a PNG.
    Render(commands::render::RenderArgs),
    /// Run the paper's scoring protocol for a policy and print its table.
    Eval(commands::eval::EvalArgs),
    /// Train a controller with OIL, behaviour cloning, DAgger or DDPG.
    Train(commands::train::TrainArgs),
    /// The perception CNN: `oil perception dataset|train|eval`.
    #[command(subcommand)]
    Perception(commands::perception::PerceptionCommand),
    /// The old spelling of `oil perception dataset` (kept for scripts).
    #[command(hide = true)]
    Dataset(commands::perception::DatasetArgs),
    /// The old spelling of `oil perception train` (kept for scripts).
    #[command(hide = true)]
    TrainPerception(commands::perception::TrainPerceptionArgs),
    /// The paper's comparison: teachers, BC, DAgger, OIL and ablations, tables and figures.
    Reproduce(commands::reproduce::ReproduceArgs),
    /// Choose OIL's free parameters on validation tracks (never the test tracks): sweep, train, score, compare.
    Tune(commands::tune::TuneArgs),
    /// Measure the simulator's speed (ratios against baselines from the same run).
    #[command(subcommand)]
    Bench(commands::bench::BenchCommand),
    /// Run a ROS 2 node: `oil node simulator|teacher_pid|control|publish_model --ros-args ...`.
    Node(nodes::NodeArgs),
    /// Record the graph's topics into a ROS 2 MCAP bag; summarise a bag.
    #[command(subcommand)]
    Bag(commands::bag::BagCommand),
    /// Start the graph (simulator, teachers, controller) on a private DDS domain.
    Launch(commands::launch::LaunchArgs),
    /// DDS Security: SROS2 keystores and enclaves (`create-keystore`, `create-enclave`, `generate-artifacts`).
    #[cfg(feature = "security")]
    #[command(subcommand)]
    Security(commands::security::SecurityCommand),
}

fn main() -> Result<()> {
    // Before any thread starts: SIGINT and SIGTERM go to one thread of their own (see oil_ros::signals).
    oil_ros::signals::route_stop_signals()?;
    let cli = Cli::parse();
    oil_ros::rosout::init_logging(&cli.log)?;
    match cli.command {
        Command::Track(c) => commands::track::run(c),
        Command::Render(a) => commands::render::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Bench(c) => commands::bench::run(c),
        Command::Train(a) => commands::train::run(a),
        Command::Dataset(a) => commands::perception::dataset(a),
        Command::TrainPerception(a) => commands::perception::train(a),
        Command::Perception(c) => commands::perception::run(c),
        Command::Reproduce(a) => commands::reproduce::run(a),
        Command::Tune(a) => commands::tune::run(a),
        Command::Node(a) => nodes::run(a),
        Command::Launch(a) => commands::launch::run(a),
        Command::Bag(c) => commands::bag::run(c),
        #[cfg(feature = "security")]
        Command::Security(c) => commands::security::run(c),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pages whose `sh` blocks show `oil` commands.
    const DOCS: &[(&str, &str)] = &[
        ("README.md", include_str!("../../../README.md")),
        ("ARCHITECTURE.md", include_str!("../../../ARCHITECTURE.md")),
        ("docs/bags.md", include_str!("../../../docs/bags.md")),
        ("docs/oil-claim.md", include_str!("../../../docs/oil-claim.md")),
        ("docs/perception.md", include_str!("../../../docs/perception.md")),
        ("docs/performance.md", include_str!("../../../docs/performance.md")),
        ("docs/protocol.md", include_str!("../../../docs/protocol.md")),
        ("docs/ros2-nodes.md", include_str!("../../../docs/ros2-nodes.md")),
        ("docs/security.md", include_str!("../../../docs/security.md")),
    ];

    /// Splits a shell line into words: whitespace, '...' and "..." quoting,
    /// and a `#` that starts a word begins a comment.
    fn shell_words(line: &str) -> Vec<String> {
        let (mut words, mut word, mut quote, mut in_word) = (Vec::new(), String::new(), None, false);
        for c in line.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), c) => word.push(c),
                (None, '\'' | '"') => {
                    quote = Some(c);
                    in_word = true;
                }
                (None, '#') if !in_word => break,
                (None, c) if c.is_whitespace() => {
                    if in_word {
                        words.push(std::mem::take(&mut word));
                        in_word = false;
                    }
                }
                (None, c) => {
                    word.push(c);
                    in_word = true;
                }
            }
        }
        if in_word {
            words.push(word);
        }
        words
    }

    /// Every `oil` command line in the `sh` blocks of `text` (continued
    /// lines joined; `VAR=value` prefixes and `cargo run --release --` dropped),
    /// with its line number.
    fn commands_in(text: &str) -> Vec<(usize, Vec<String>)> {
        let mut out = Vec::new();
        let mut in_sh = false;
        let mut pending: Option<(usize, String)> = None;
        for (i, line) in text.lines().enumerate() {
            let t = line.trim_start();
            if t.starts_with("```") {
                in_sh = t == "```sh" || t == "```bash";
                continue;
            }
            if !in_sh {
                continue;
            }
            let (n, mut joined) = pending.take().unwrap_or((i + 1, String::new()));
            joined.push_str(t.trim_end().trim_end_matches('\\'));
            joined.push(' ');
            if t.trim_end().ends_with('\\') {
                pending = Some((n, joined));
                continue;
            }
            let mut words: Vec<String> = shell_words(&joined).into_iter().skip_while(|w| w.contains('=') && !w.starts_with('-')).collect();
            if words.starts_with(&["cargo".into(), "run".into(), "--release".into(), "--".into()]) {
                words.splice(0..4, ["oil".to_string()]);
            }
            if words.first().map(String::as_str) == Some("oil") {
                out.push((n, words));
            }
        }
        out
    }

    #[test]
    fn shell_words_split_quotes_and_comments() {
        assert_eq!(shell_words(r#"oil eval --policy 'teacher:1' "a b"  # note"#), ["oil", "eval", "--policy", "teacher:1", "a b"]);
        assert_eq!(shell_words("oil track#1"), ["oil", "track#1"]);
    }

    /// Every `oil` command the README and docs/ show parses as written: the
    /// subcommands, flags and values exist (a renamed flag or value fails here).
    #[test]
    fn every_command_the_docs_show_parses() {
        let mut failures = Vec::new();
        let mut count = 0;
        for (page, text) in DOCS {
            for (line, words) in commands_in(text) {
                count += 1;
                if let Some(w) = words.iter().find(|w| w.starts_with('[') || w.contains('|')) {
                    failures.push(format!("{page}:{line}: `{w}` is synopsis, not a command line: {}", words.join(" ")));
                }
                if let Err(e) = Cli::try_parse_from(&words) {
                    if !matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) {
                        failures.push(format!("{page}:{line}: {}\n{e}", words.join(" ")));
                    }
                }
            }
        }
        assert!(count >= 40, "only {count} documented commands found");
        assert!(failures.is_empty(), "{} documented commands do not parse:\n{}", failures.len(), failures.join("\n"));
    }
}
