//! `oil-vehicle NODE --ros-args ...`: the nodes a vehicle runs, the same
//! types and parameters as `oil node NODE` (crate `oil-nodes`), in a binary
//! without the training stack (no burn, no plotters; `cargo tree -p
//! oil-vehicle` shows it, a test holds it so).

use anyhow::Result;
use clap::{Parser, ValueEnum};

/// A node this binary runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
enum Node {
    /// One PID teacher: /waypoints + /odom -> /teacher_K/cmd.
    TeacherPid,
    /// The learned controller: /waypoints + /odom -> /control/cmd; swaps models from /control_model.
    Control,
    /// The perception network: /camera/image_raw -> /perception/waypoints.
    Perception,
    /// Publishes a model directory on /control_model (latched).
    PublishModel,
}

#[derive(Parser)]
#[command(name = "oil-vehicle", version, about = "The OIL nodes a vehicle runs, without the training stack")]
struct Cli {
    /// Log filter (also from RUST_LOG), e.g. `info` or `oil=debug`; DDS internals: `rustdds=warn`.
    #[arg(long, default_value = oil_ros::rosout::DEFAULT_LOG)]
    log: String,
    /// The node to run.
    node: Node,
    /// `--ros-args -r from:=to -p name:=value --params-file FILE ...`
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    args: Vec<String>,
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    oil_ros::rosout::init_logging(&cli.log)?;
    match cli.node {
        Node::TeacherPid => oil_nodes::teacher::main(&cli.args)?,
        Node::Control => oil_nodes::control::main(&cli.args)?,
        Node::Perception => oil_nodes::perception::main(&cli.args)?,
        Node::PublishModel => oil_nodes::publish_model::main(&cli.args)?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_node_parses_with_its_ros_arguments() {
        let cli = Cli::try_parse_from(["oil-vehicle", "teacher_pid", "--ros-args", "-p", "teacher_id:=3"]).unwrap();
        assert_eq!((cli.node, cli.args.len()), (Node::TeacherPid, 3));
        for name in ["control", "perception", "publish_model"] {
            assert!(Cli::try_parse_from(["oil-vehicle", name]).is_ok(), "{name}");
        }
        assert!(Cli::try_parse_from(["oil-vehicle", "simulator"]).is_err(), "the simulator is not a vehicle node");
    }
}
