//! Every `oil` command of the README's tour runs as written, in order, on a
//! fresh clone (a scratch folder as the working directory, so that every
//! command that writes a file must create its folder), with small budgets
//! added where it trains or measures.

mod common;

use std::process::Command;

/// The `oil ...` lines of the README's "Using `oil`" block, comments cut.
fn tour() -> Vec<String> {
    let readme = common::read("README.md");
    let start = readme.find("## Using `oil`").expect("the README has a tour");
    let block = &readme[start..];
    let open = block.find("```sh\n").expect("a sh block") + "```sh\n".len();
    let close = open + block[open..].find("```").expect("the block ends");
    block[open..close].lines().map(|l| l.split(" #").next().unwrap_or("").trim().to_string()).filter(|l| l.starts_with("oil ")).collect()
}

/// Budget flags for the commands that train or measure; `--seeds N` becomes 1.
fn budget(words: &mut Vec<String>) {
    let line = words.join(" ");
    let extra: &[&str] = match () {
        _ if line.starts_with("oil perception dataset") => &["--samples-per-track", "3"],
        _ if line.starts_with("oil perception train") => &["--epochs", "1"],
        _ if line.starts_with("oil bench sim") => &["--steps", "2000", "--frames", "10", "--rollout-reps", "1"],
        _ if line.starts_with("oil bench train") => &["--phases", "1", "--updates", "5"],
        _ if line.starts_with("oil bench race") => &["--steps", "6000", "--every", "3000"],
        _ if line.starts_with("oil bench graph") => &["--seconds", "0.5", "--rates", "30"],
        _ if line.starts_with("oil bench rollouts") => &["--phases", "3"],
        _ if line.starts_with("oil bench bag") => &["--frames", "10", "--graph-seconds", "2"],
        _ if line.starts_with("oil bench perception") => &["--runs", "2", "--steps", "1", "--sizes", "small"],
        // One track: a barely trained network drives the whole time limit, and debug inference is slow.
        _ if line.contains("--perception") => &["--track", "my_tracks/car_7.yaml"],
        _ if line.starts_with("oil train") || line.starts_with("oil reproduce") || line.starts_with("oil tune") => &["--steps", "3000"],
        _ => &[],
    };
    if let Some(i) = words.iter().position(|w| w == "--seeds") {
        words[i + 1] = "1".into();
    }
    words.extend(extra.iter().map(|s| s.to_string()));
}

#[test]
fn every_oil_command_the_readme_shows_runs_as_written() {
    let lines = tour();
    assert!(lines.len() >= 15, "{lines:?}");
    let fresh = tempfile::Builder::new().prefix("oil-readme-").tempdir().expect("scratch folder");
    for line in lines {
        let mut words: Vec<String> = line.split_whitespace().map(str::to_string).collect();
        budget(&mut words);
        let started = std::time::Instant::now();
        let out = Command::new(env!("CARGO_BIN_EXE_oil"))
            .args(&words[1..])
            .current_dir(fresh.path())
            .env("OIL_PYTHON", common::root().join(".venv/bin/python"))
            .env("ROS_DOMAIN_ID", "94")
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .output()
            .expect("running oil");
        assert!(
            out.status.success(),
            "`{}` failed:\n{}\n{}",
            words.join(" "),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("{:>6.1} s  {}", started.elapsed().as_secs_f64(), words.join(" "));
    }
    for written in [
        "my_tracks/car_7.yaml",
        "figs",
        "data/car.mcap",
        "m/perception.onnx",
        "tr",
        "frame.png",
        "models/oil/model.onnx",
        "out/uav/tables.md",
        "out/car5/tables.md",
    ] {
        assert!(fresh.path().join(written).exists(), "{written} was not written");
    }
}
