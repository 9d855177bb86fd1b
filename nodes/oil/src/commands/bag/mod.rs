//! `oil bag record|info|play|recover|eval|markers`: ROS 2 MCAP bags of the
//! graph. The bag format lives in the `oil-bag` library; these commands put
//! it on DDS (record, play), on the terminal (info, recover, eval) or in a
//! PNG (markers).

pub mod eval;
pub mod eval_perception;
pub mod markers;

use anyhow::Result;
use clap::{Args, Subcommand};
use oil_bag::{BagInfo, BagOptions, Compression};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum BagCommand {
    /// Record topics of the graph into a ROS 2 MCAP bag until SIGINT/SIGTERM (or --duration).
    Record(oil_nodes::recorder::RecordArgs),
    /// Topics, types, message counts and duration of a bag, like `ros2 bag info`.
    Info(InfoArgs),
    /// Publish a bag's messages over DDS with their recorded timing.
    Play(oil_nodes::player::PlayArgs),
    /// Rewrite a bag whose recorder was killed into a complete one (every finished chunk).
    Recover(RecoverArgs),
    /// The paper's metrics and the trajectory plot for the drive in a bag.
    Eval(eval::EvalArgs),
    /// Draw what a 3D view shows of a bag (its track and waypoint markers, the path) into a PNG.
    Markers(markers::MarkersArgs),
}

#[derive(Args)]
pub struct InfoArgs {
    file: PathBuf,
}

#[derive(Args)]
pub struct RecoverArgs {
    /// The damaged bag.
    input: PathBuf,
    /// Where to write the recovered bag.
    output: PathBuf,
    /// zstd, lz4 or none.
    #[arg(long, default_value = "zstd")]
    compression: Compression,
}

fn info(a: InfoArgs) -> Result<()> {
    let i = BagInfo::read(&a.file)?;
    println!("Files:             {}", a.file.display());
    println!("Profile:           {}", i.profile);
    println!("Duration:          {:.3} s", i.duration_s());
    println!("Start:             {} ns", i.start_ns);
    println!("End:               {} ns", i.end_ns);
    println!("Messages:          {}", i.messages);
    println!("Chunks:            {}", i.chunks);
    println!("Topic information:");
    for t in &i.topics {
        println!("  Topic: {} | Type: {} | Count: {} | Serialization Format: {}", t.topic, t.type_name, t.count, t.encoding);
    }
    Ok(())
}

fn recover(a: RecoverArgs) -> Result<()> {
    oil_nodes::out_path::create_parent(&a.output)?;
    let report = oil_bag::recover(&a.input, &a.output, &BagOptions { compression: a.compression, ..BagOptions::default() })?;
    match &report.stopped {
        Some(why) => println!("recovered {} messages on {} topics; the rest is lost: {why}", report.messages, report.topics),
        None => println!("the bag was complete: copied {} messages on {} topics", report.messages, report.topics),
    }
    println!(
        "{}",
        serde_json::json!({ "output": a.output.display().to_string(), "messages": report.messages, "topics": report.topics, "complete": report.stopped.is_none() })
    );
    Ok(())
}

pub fn run(c: BagCommand) -> Result<()> {
    match c {
        BagCommand::Record(a) => Ok(oil_nodes::recorder::run(a)?),
        BagCommand::Info(a) => info(a),
        BagCommand::Play(a) => Ok(oil_nodes::player::run(a)?),
        BagCommand::Recover(a) => recover(a),
        BagCommand::Eval(a) => eval::run(a),
        BagCommand::Markers(a) => markers::run(a),
    }
}
