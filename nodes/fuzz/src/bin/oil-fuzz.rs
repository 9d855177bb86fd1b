//! `oil-fuzz`: runs the fuzz targets for a number of inputs (the long run
//! of docs/fuzzing.md: `cargo run --release -p oil-fuzz -- --inputs 1000000`),
//! prints a line per target (inputs, refused, panics, hangs, inputs/s) and
//! exits 1 if anything panicked or hung. Crashing inputs go to `--save-to`.

use anyhow::{bail, Result};
use clap::Parser;
use oil_fuzz::runner::{self, Budget};
use oil_fuzz::targets::Target;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(name = "oil-fuzz", about = "Mutation fuzzing of OIL's decoders of outside data")]
struct Cli {
    /// Targets (default: all): cdr, bag, track, params, ros_args, control_onnx, perception_onnx, sim_control, security_policy.
    #[arg(long = "target")]
    targets: Vec<String>,
    /// Inputs per target.
    #[arg(long, default_value_t = 10_000)]
    inputs: u64,
    /// The first input's number (with --inputs 1: make one input of a run again).
    #[arg(long, default_value_t = 0)]
    from: u64,
    /// Mutation seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// At most this long per target, seconds.
    #[arg(long, default_value_t = 86_400.0)]
    seconds: f64,
    /// An input slower than this is a hang, seconds.
    #[arg(long, default_value_t = 10.0)]
    hang_s: f64,
    /// The reference bags whole in the bag corpus (default: their first 64 KiB).
    #[arg(long)]
    full_bags: bool,
    /// Where crashing and hanging inputs are written.
    #[arg(long, default_value = "fuzz-findings")]
    save_to: PathBuf,
    /// Write the inputs to --save-to instead of running them (to look at one, or feed it to another tool).
    #[arg(long)]
    dump: bool,
    /// The repository whose bags/ and params/ seed the corpora.
    #[arg(long)]
    repo: Option<PathBuf>,
}

fn main() -> Result<()> {
    tracing_subscriber::fmt().with_env_filter("warn").with_writer(std::io::stderr).init();
    let cli = Cli::parse();
    let root = cli.repo.clone().unwrap_or_else(oil_fuzz::repository_root);
    let targets: Vec<Target> = if cli.targets.is_empty() {
        Target::ALL.to_vec()
    } else {
        cli.targets.iter().map(|n| Target::from_name(n).ok_or_else(|| anyhow::anyhow!("no target `{n}`"))).collect::<Result<_>>()?
    };
    let budget = Budget {
        seed: cli.seed,
        from: cli.from,
        inputs: cli.inputs,
        time: Duration::from_secs_f64(cli.seconds),
        hang: Duration::from_secs_f64(cli.hang_s),
        save_to: Some(cli.save_to.clone()),
    };
    let mut failed = false;
    for target in targets {
        let corpus = target.corpus(&root, cli.full_bags).map_err(anyhow::Error::msg)?;
        let name = target.name();
        if cli.dump {
            let m = oil_fuzz::mutator::Mutator::new(&corpus, target.dictionary(), cli.seed);
            std::fs::create_dir_all(&cli.save_to)?;
            for i in cli.from..cli.from.saturating_add(cli.inputs) {
                std::fs::write(cli.save_to.join(format!("{name}-seed{}-input{i}.bin", cli.seed)), m.input(i))?;
            }
            continue;
        }
        let r = runner::run(target, &corpus, &budget, &mut |n| eprint!("\r{name}: {n} inputs"));
        eprintln!();
        println!(
            "{name:<16} {:>9} inputs  {:>9} refused  {} panics  {} hangs  {:>8.0} inputs/s  slowest {:.3} s  ({} seeds)",
            r.inputs,
            r.refused,
            r.panics.len(),
            r.hangs.len(),
            r.rate(),
            r.slowest_s,
            corpus.len()
        );
        for f in r.panics.iter().chain(&r.hangs).take(10) {
            println!("  input {}: {}", f.input, f.what);
        }
        failed |= !r.panics.is_empty() || !r.hangs.is_empty();
    }
    if failed {
        bail!("findings: inputs written to {}", cli.save_to.display());
    }
    Ok(())
}
