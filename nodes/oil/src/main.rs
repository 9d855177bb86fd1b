//! `oil`: the command-line front end of Observational Imitation Learning.
//! Thin: it reads files and flags, calls the libraries under nodes/ and prints.

mod commands;
mod defaults;
mod image_io;
mod memory;
mod model_dir;
mod nodes;
mod plot;
mod report;
mod setup;
mod trace;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// Observational Imitation Learning for a car and a racing UAV.
#[derive(Parser)]
#[command(name = "oil", version, about, long_about = None)]
struct Cli {
    /// Log filter (also from RUST_LOG), e.g. `info` or `oil=debug`; DDS internals: `rustdds=warn`.
    #[arg(long, global = true, default_value = "warn,rustdds=off,ros2_client::distributions=error")]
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
    /// Render an auto-labelled perception dataset (images + ground-truth waypoints) into a bag.
    Dataset(commands::perception::DatasetArgs),
    /// Train the perception CNN on a dataset; export ONNX.
    TrainPerception(commands::perception::TrainPerceptionArgs),
    /// The perception network's waypoint error.
    #[command(subcommand)]
    Perception(commands::perception::PerceptionCommand),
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
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(&cli.log));
    // stderr as the filter says; /rosout gets our nodes' INFO and above (oil_ros::rosout).
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    use tracing_subscriber::Layer;
    let filter = filter.add_directive("ros2_client::rosout=off".parse()?);
    tracing_subscriber::registry()
        .with(tracing_subscriber::fmt::layer().with_writer(std::io::stderr).with_filter(filter))
        .with(oil_ros::rosout::layer())
        .init();
    match cli.command {
        Command::Track(c) => commands::track::run(c),
        Command::Render(a) => commands::render::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Bench(c) => commands::bench::run(c),
        Command::Train(a) => commands::train::run(a),
        Command::Dataset(a) => commands::perception::dataset(a),
        Command::TrainPerception(a) => commands::perception::train(a),
        Command::Perception(commands::perception::PerceptionCommand::Eval(a)) => commands::perception::eval(a),
        Command::Reproduce(a) => commands::reproduce::run(a),
        Command::Tune(a) => commands::tune::run(a),
        Command::Node(a) => nodes::run(a),
        Command::Launch(a) => commands::launch::run(a),
        Command::Bag(c) => commands::bag::run(c),
    }
}
