//! `oil bench loss`: the realtime graph on a lossy link. For each driver,
//! control-loop QoS and loss level, `oil launch --mode realtime` runs inside
//! a network namespace whose loopback drops that share of UDP datagrams
//! ([`crate::netns`]; root and Debian's nftables), and the simulator's
//! summary gives the control cycles answered (stepped with the command for
//! their own frame), stale (an older frame's command), the watchdog's stops
//! and its measured stop time, the frames sent again, and the protocol's car
//! score of the first lap (lap time, mean centre error, resets). 0 % is the
//! baseline of the same run. Writes `loss.csv` and `loss.png` with `--out`.

use super::launch::ControlQos;
use crate::netns::LossyNamespace;
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_core::VehicleKind;
use serde::Serialize;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Stdio;

#[derive(Args)]
pub struct LossBenchArgs {
    /// Loss levels: percent of the UDP datagrams the loopback receives that are dropped.
    #[arg(long, value_delimiter = ',', default_value = "0,5,10,20,30")]
    pub levels: Vec<u32>,
    /// Who drives, as `oil launch --driver`: teacher:K or model:DIR (repeatable).
    #[arg(long = "driver", default_value = "teacher:1")]
    pub drivers: Vec<String>,
    /// The control loop's QoS, as `oil launch --control-qos` (repeatable, to compare).
    #[arg(long = "control-qos", value_enum, default_value = "best-effort")]
    pub qos: Vec<ControlQos>,
    /// Vehicle.
    #[arg(long, default_value = "car")]
    pub vehicle: VehicleKind,
    /// Simulator steps per run (4800 = 80 s at 60 Hz: a lap of the default
    /// track, car_test_1, at teacher 1's pace, with a margin).
    #[arg(long, default_value_t = 4800)]
    pub steps: u64,
    /// Parameter file given to every node (default: the embedded one).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Folder for loss.csv and loss.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// DDS domain of the runs (each in its own namespace).
    #[arg(long, default_value_t = 150)]
    pub domain: u16,
}

/// One run's numbers.
#[derive(Debug, Clone, Serialize)]
pub struct LossRow {
    pub driver: String,
    pub qos: String,
    pub loss_percent: u32,
    /// UDP datagrams the rule dropped, of those received (the loss measured).
    pub measured_loss: f64,
    pub steps: u64,
    pub answered_share: f64,
    pub stale: u64,
    pub safe_after_start: u64,
    pub watchdog_stops: u64,
    pub watchdog_stop_ms: Option<f64>,
    pub resent_frames: u64,
    pub lap_time_s: Option<f64>,
    pub lap_mean_error_m: Option<f64>,
    pub lap_resets: Option<u64>,
    pub resets: u64,
    pub progress_m: f64,
}

/// `q` as `--control-qos` spells it (clap's own name for the value).
fn qos_name(q: ControlQos) -> String {
    clap::ValueEnum::to_possible_value(&q).map(|v| v.get_name().to_string()).unwrap_or_default()
}

/// The simulator's summary line out of `oil launch`'s output.
fn simulator_summary(stdout: &str) -> Option<Value> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix("[simulator] "))
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .find(|v| v["node"] == "simulator")
}

/// One realtime run in a namespace with `loss` % loss.
fn run_one(a: &LossBenchArgs, driver: &str, qos: ControlQos, loss: u32) -> Result<LossRow> {
    let ns = LossyNamespace::create(&format!("oil_loss_{}", std::process::id()), loss)?;
    let exe = std::env::current_exe().context("finding the oil binary")?;
    let mut cmd = ns.command(&exe);
    cmd.args(["launch", "--vehicle", &a.vehicle.to_string(), "--mode", "realtime", "--steps", &a.steps.to_string()])
        .args(["--driver", driver, "--domain", &a.domain.to_string(), "--control-qos", &qos_name(qos)])
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(p) = &a.params {
        cmd.arg(p);
    }
    let out = cmd.output().context("running oil launch in the namespace")?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let Some(s) = simulator_summary(&stdout) else {
        bail!("{driver} at {loss} % loss: no simulator summary ({}):\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    };
    let (all, dropped) = ns.counters()?;
    let u = |k: &str| s[k].as_u64().unwrap_or(0);
    Ok(LossRow {
        driver: driver.to_string(),
        qos: qos_name(qos),
        loss_percent: loss,
        measured_loss: dropped as f64 / all.max(1) as f64,
        steps: u("steps"),
        answered_share: s["answered_share"].as_f64().unwrap_or(0.0),
        stale: u("stale_commands"),
        safe_after_start: u("safe_commands").saturating_sub(u("waiting_for_first_command")),
        watchdog_stops: u("watchdog_stops"),
        watchdog_stop_ms: s["watchdog_stop_ms"].as_f64(),
        resent_frames: u("resent_frames"),
        lap_time_s: s["lap_time_s"].as_f64(),
        lap_mean_error_m: s["lap_mean_error_m"].as_f64(),
        lap_resets: s["lap_resets"].as_u64(),
        resets: u("resets"),
        progress_m: s["progress_m"].as_f64().unwrap_or(0.0),
    })
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}")).unwrap_or_else(|| "-".into())
}

fn print_row(r: &LossRow) {
    println!(
        "{:<28} {:<11} {:>4} % {:>6.1} % {:>9.1} % {:>6} {:>6} {:>6} {:>8} {:>7} {:>8} {:>8} {:>5}",
        r.driver,
        r.qos,
        r.loss_percent,
        r.measured_loss * 100.0,
        r.answered_share * 100.0,
        r.stale,
        r.safe_after_start,
        r.watchdog_stops,
        opt(r.watchdog_stop_ms, 1),
        r.resent_frames,
        opt(r.lap_time_s, 2),
        opt(r.lap_mean_error_m, 3),
        r.lap_resets.map(|x| x.to_string()).unwrap_or_else(|| "-".into()),
    );
}

pub fn run(a: LossBenchArgs) -> Result<()> {
    if let Some(why) = crate::netns::unavailable() {
        bail!("oil bench loss: {why}");
    }
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    }
    println!("oil bench loss — {} realtime, {} steps per run, UDP loss on the namespace's loopback (input hook)", a.vehicle, a.steps);
    println!(
        "{:<28} {:<11} {:>6} {:>8} {:>11} {:>6} {:>6} {:>6} {:>8} {:>7} {:>8} {:>8} {:>5}",
        "driver", "qos", "loss", "measured", "answered", "stale", "safe", "stops", "stop ms", "resent", "lap s", "error m", "reset"
    );
    let mut rows = Vec::new();
    for driver in &a.drivers {
        for &qos in &a.qos {
            for &loss in &a.levels {
                let row = run_one(&a, driver, qos, loss)?;
                print_row(&row);
                rows.push(row);
            }
        }
    }
    if let Some(out) = &a.out {
        write_csv(&rows, &out.join("loss.csv"))?;
        crate::plot::plot_loss_sweep(&rows, &out.join("loss.png"))?;
        println!("wrote {} and {}", out.join("loss.csv").display(), out.join("loss.png").display());
    }
    Ok(())
}

fn write_csv(rows: &[LossRow], path: &Path) -> Result<()> {
    let mut text = String::from(
        "driver,qos,loss_percent,measured_loss,steps,answered_share,stale,safe_after_start,watchdog_stops,watchdog_stop_ms,resent_frames,lap_time_s,lap_mean_error_m,lap_resets,resets,progress_m\n",
    );
    let o = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for r in rows {
        text.push_str(&format!(
            "{},{},{},{:.4},{},{:.4},{},{},{},{},{},{},{},{},{},{:.1}\n",
            r.driver,
            r.qos,
            r.loss_percent,
            r.measured_loss,
            r.steps,
            r.answered_share,
            r.stale,
            r.safe_after_start,
            r.watchdog_stops,
            o(r.watchdog_stop_ms),
            r.resent_frames,
            o(r.lap_time_s),
            o(r.lap_mean_error_m),
            r.lap_resets.map(|x| x.to_string()).unwrap_or_default(),
            r.resets,
            r.progress_m
        ));
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_simulators_summary_is_found_among_the_graphs_output() {
        let out = "launching 6 nodes\n[teacher_1] {\"node\":\"teacher_1\",\"commands\":3}\n[simulator] not json\n[simulator] {\"node\":\"simulator\",\"steps\":5}\n";
        assert_eq!(simulator_summary(out).unwrap()["steps"], 5);
        assert!(simulator_summary("[teacher_1] {\"node\":\"teacher_1\"}").is_none());
        assert_eq!((qos_name(ControlQos::BestEffort).as_str(), qos_name(ControlQos::Reliable).as_str()), ("best-effort", "reliable"));
    }
}
