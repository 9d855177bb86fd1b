//! `oil-vehicle NODE --ros-args ...`: the nodes a vehicle runs, the same
//! types and parameters as `oil node NODE` (crate `oil-nodes`), and
//! `oil-vehicle record|play ...`, the recorder and player of `oil bag`, in a binary
//! without the training stack (no burn, no plotters; `cargo tree -p
//! oil-vehicle` shows it, a test holds it so).

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use oil_nodes::player::PlayArgs;
use oil_nodes::recorder::RecordArgs;

/// `--ros-args ...` of a node.
#[derive(Args, Debug)]
struct NodeArgs {
    /// `--ros-args -r from:=to -p name:=value --params-file FILE ...`
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    args: Vec<String>,
}

/// A node this binary runs.
#[derive(Subcommand)]
enum Node {
    /// One PID teacher: /waypoints + /odom -> /teacher_K/cmd.
    #[command(name = "teacher_pid")]
    TeacherPid(NodeArgs),
    /// The learned controller: /waypoints + /odom -> /control/cmd; swaps models from /control_model.
    Control(NodeArgs),
    /// The perception network: /camera/image_raw -> /perception/waypoints.
    Perception(NodeArgs),
    /// Publishes a model directory on /control_model (latched).
    #[command(name = "publish_model")]
    PublishModel(NodeArgs),
    /// Records the graph's topics into a ROS 2 MCAP bag (`oil bag record`).
    Record(RecordArgs),
    /// Plays a bag onto the graph with its timing (`oil bag play`).
    Play(PlayArgs),
}

#[derive(Parser)]
#[command(name = "oil-vehicle", version, about = "The OIL nodes a vehicle runs, without the training stack")]
struct Cli {
    /// Log filter (also from RUST_LOG), e.g. `info` or `oil=debug`; DDS internals: `rustdds=warn`.
    #[arg(long, global = true, default_value = oil_ros::rosout::DEFAULT_LOG)]
    log: String,
    #[command(subcommand)]
    node: Node,
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    oil_ros::rosout::init_logging(&cli.log)?;
    match cli.node {
        Node::TeacherPid(a) => oil_nodes::teacher::main(&a.args)?,
        Node::Control(a) => oil_nodes::control::main(&a.args)?,
        Node::Perception(a) => oil_nodes::perception::main(&a.args)?,
        Node::PublishModel(a) => oil_nodes::publish_model::main(&a.args)?,
        Node::Record(a) => oil_nodes::recorder::run(a)?,
        Node::Play(a) => oil_nodes::player::run(a)?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_node_parses_with_its_ros_arguments() {
        let cli = Cli::try_parse_from(["oil-vehicle", "teacher_pid", "--ros-args", "-p", "teacher_id:=3"]).unwrap();
        assert!(matches!(cli.node, Node::TeacherPid(a) if a.args.len() == 3));
        let cli = Cli::try_parse_from(["oil-vehicle", "record", "-o", "drive.mcap", "--duration", "5"]).unwrap();
        assert!(matches!(cli.node, Node::Record(_)));
        assert!(matches!(Cli::try_parse_from(["oil-vehicle", "play", "drive.mcap", "--rate", "2"]).unwrap().node, Node::Play(_)));
        for name in ["control", "perception", "publish_model"] {
            assert!(Cli::try_parse_from(["oil-vehicle", name]).is_ok(), "{name}");
        }
        assert!(Cli::try_parse_from(["oil-vehicle", "simulator"]).is_err(), "the simulator is not a vehicle node");
    }
}
