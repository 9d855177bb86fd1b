//! The graph and the training under what a real network, real processes and
//! a real disk do to them: packet loss injected in a network namespace (`oil
//! bench loss`; root and nftables, which tests/setup.sh installs), every node
//! of the running graph killed with SIGKILL in turn (`oil launch --respawn`),
//! a killed `oil train` resumed from its checkpoint, and a full disk. The
//! tests take turns (a realtime graph measured beside a training would
//! measure the training).

mod common;

use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Why the namespace cannot be made here, if it cannot.
fn netns_unavailable() -> Option<String> {
    // SAFETY: geteuid(2) has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return Some("not root".into());
    }
    None
}

#[test]
fn at_20_percent_packet_loss_the_realtime_car_graph_answers_nine_cycles_in_ten_and_drives_a_lap_without_a_reset() {
    if let Some(why) = netns_unavailable() {
        eprintln!("skipped: {why} (network namespaces need root)");
        return;
    }
    let _turn = common::turn();
    let dir = tempfile::tempdir().unwrap();
    // 4500 steps = 75 s: a lap of car_test_1 at teacher 1's pace (about 69 s).
    let out = common::oil(&["bench", "loss", "--levels", "20", "--steps", "4500", "--domain", "95", "--out", dir.path().to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.path().join("loss.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: BTreeMap<&str, &str> = header.iter().copied().zip(lines.next().unwrap().split(',')).collect();
    let f = |k: &str| row[k].parse::<f64>().unwrap_or_else(|_| panic!("{k} = `{}` in {csv}", row[k]));
    let measured = f("measured_loss");
    assert!((0.16..0.24).contains(&measured), "the namespace dropped {measured} of the datagrams, not 20 %: {csv}");
    assert!(f("answered_share") >= 0.9, "fewer than 90 % of control cycles answered at 20 % loss:\n{stdout}");
    assert_eq!(f("watchdog_stops"), 0.0, "the watchdog stopped the car:\n{stdout}");
    assert!(!row["lap_time_s"].is_empty(), "no lap in 75 s:\n{stdout}");
    assert_eq!(f("lap_resets"), 0.0, "{stdout}");
    assert!(f("resent_frames") > 0.0, "lost frames are sent again");
    assert!(dir.path().join("loss.png").exists());
}

/// `oil launch`'s output lines as they come.
struct Launch {
    child: std::process::Child,
    lines: Arc<Mutex<Vec<String>>>,
}

impl Launch {
    fn start(args: &[&str], domain: u16) -> Launch {
        let mut child = common::oil_on(domain).args(args).spawn().unwrap();
        let lines = Arc::new(Mutex::new(Vec::new()));
        for stream in [Box::new(child.stdout.take().unwrap()) as Box<dyn std::io::Read + Send>, Box::new(child.stderr.take().unwrap())] {
            let lines = Arc::clone(&lines);
            std::thread::spawn(move || {
                for l in BufReader::new(stream).lines().map_while(Result::ok) {
                    lines.lock().unwrap().push(l);
                }
            });
        }
        Launch { child, lines }
    }

    fn text(&self) -> String {
        self.lines.lock().unwrap().join("\n")
    }

    /// The pid of `name`'s newest run, once started.
    fn pid(&self, name: &str, timeout: Duration) -> i32 {
        let start = Instant::now();
        let prefix = format!("[launch] started {name}");
        loop {
            let found = self.lines.lock().unwrap().iter().rev().find(|l| l.starts_with(&prefix)).cloned();
            if let Some(l) = found {
                return l.rsplit("pid ").next().unwrap().trim_end_matches(')').parse().unwrap();
            }
            assert!(start.elapsed() < timeout, "{name} did not start: {}", self.text());
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn wait_for(&self, needle: &str, timeout: Duration) {
        let start = Instant::now();
        while !self.lines.lock().unwrap().iter().any(|l| l.contains(needle)) {
            assert!(start.elapsed() < timeout, "no `{needle}` in {timeout:?}: {}", self.text());
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

fn sigkill(pid: i32) {
    // SAFETY: kill(2) on a pid our own launch started and reported; no memory effects.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0, "kill {pid}");
}

#[test]
fn every_node_killed_in_turn_is_reported_and_restarted_and_the_graph_carries_on() {
    let _turn = common::turn();
    let mut launch = Launch::start(&["launch", "--mode", "realtime", "--steps", "1500", "--domain", "96", "--respawn"], 96);
    let t = Duration::from_secs(60);
    launch.pid("teacher_5", t);
    std::thread::sleep(Duration::from_secs(3));
    // The simulator first: its restart starts a new episode, and its summary (printed on a clean exit) is the last run's.
    sigkill(launch.pid("simulator", t));
    launch.wait_for("started simulator again", t);
    std::thread::sleep(Duration::from_secs(3));
    // The driver: the simulator's watchdog applies the safe command, then the restarted teacher drives again.
    sigkill(launch.pid("teacher_1", t));
    launch.wait_for("started teacher_1 again", t);
    std::thread::sleep(Duration::from_secs(2));
    for k in 2..=5 {
        sigkill(launch.pid(&format!("teacher_{k}"), t));
        std::thread::sleep(Duration::from_millis(700));
    }
    let start = Instant::now();
    let status = loop {
        if let Some(s) = launch.child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < Duration::from_secs(90), "the graph did not end: {}", launch.text());
        std::thread::sleep(Duration::from_millis(100));
    };
    std::thread::sleep(Duration::from_millis(300));
    let text = launch.text();
    assert!(status.success(), "{text}");
    for name in ["simulator", "teacher_1", "teacher_2", "teacher_3", "teacher_4", "teacher_5"] {
        let reported = text.lines().any(|l| l.starts_with(&format!("[launch] {name} (pid")) && l.ends_with("died: killed by SIGKILL"));
        assert!(reported, "{name}'s death not reported: {text}");
        assert!(text.contains(&format!("started {name} again")), "{name} not restarted: {text}");
    }
    let summaries: Vec<Value> =
        text.lines().filter_map(|l| l.strip_prefix("[simulator] ")).filter_map(|l| serde_json::from_str::<Value>(l).ok()).collect();
    let s = summaries.last().unwrap_or_else(|| panic!("no simulator summary: {text}"));
    assert_eq!(s["steps"], 1500, "{s}");
    assert!(s["watchdog_stops"].as_u64().unwrap() >= 1, "the driver's death stopped the car: {s}");
    let stop_ms = s["watchdog_stop_ms"].as_f64().unwrap();
    assert!(stop_ms <= 100.0, "the safe command came {stop_ms} ms after the last command: {s}");
    assert!(s["answered_share"].as_f64().unwrap() > 0.8, "the restarted driver drives again: {s}");
    assert_eq!(s["resets"], 0, "{s}");
}

fn train_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["train", "--vehicle", "car", "--seed", "3", "--steps", "200000", "--teachers", "1,3"];
    a.extend_from_slice(extra);
    if !extra.contains(&"--resume") {
        a.extend(["--out", out]);
    }
    a
}

#[test]
fn a_killed_oil_train_resumes_from_its_checkpoint_and_ends_with_the_same_model() {
    let _turn = common::turn();
    let dir = tempfile::tempdir().unwrap();
    let (whole, killed) = (dir.path().join("whole"), dir.path().join("killed"));
    let (whole, killed) = (whole.to_str().unwrap(), killed.to_str().unwrap());
    common::oil_ok(&train_args(whole, &["--no-checkpoints"]));
    // A checkpoint after every round; killed at a point drawn from a fixed seed, after the first checkpoint.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_oil"))
        .args(train_args(killed, &["--checkpoint-s", "0"]))
        .current_dir(common::root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let checkpoint = std::path::Path::new(killed).join("checkpoint.oil");
    let start = Instant::now();
    while !checkpoint.exists() {
        assert!(child.try_wait().unwrap().is_none(), "oil train ended before its first checkpoint");
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(20));
    }
    let delay_ms = 20261220u64.wrapping_mul(6364136223846793005) % 3000;
    std::thread::sleep(Duration::from_millis(delay_ms));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!std::path::Path::new(killed).join("model.onnx").exists(), "killed {delay_ms} ms after the first checkpoint, before the end");
    let out = common::oil(&train_args(killed, &["--resume", killed, "--checkpoint-s", "0"]));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("resuming from"), "{err}");
    for file in ["model.onnx", "model.safetensors", "model.json", "metrics.csv"] {
        let (a, b) = (std::fs::read(format!("{whole}/{file}")).unwrap(), std::fs::read(format!("{killed}/{file}")).unwrap());
        assert!(a == b, "{file} differs between the uninterrupted run and the one killed {delay_ms} ms after its first checkpoint");
    }
    assert!(!checkpoint.exists(), "a finished run leaves no checkpoint");
    // A finished run has nothing to resume; another run's checkpoint is refused.
    let again = common::oil(&train_args(killed, &["--resume", killed]));
    assert!(String::from_utf8_lossy(&again.stderr).contains("the run finished"), "{}", String::from_utf8_lossy(&again.stderr));
    std::fs::write(&checkpoint, std::fs::read(format!("{whole}/model.onnx")).unwrap()).unwrap();
    let other = common::oil(&train_args(killed, &["--resume", killed]));
    assert!(String::from_utf8_lossy(&other.stderr).contains("not a readable OIL checkpoint"), "{}", String::from_utf8_lossy(&other.stderr));
}

/// A small tmpfs mounted for the test, unmounted on drop.
struct SmallDisk(tempfile::TempDir);

impl SmallDisk {
    fn mount(options: &str) -> Option<SmallDisk> {
        let dir = tempfile::tempdir().unwrap();
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "oil-test", dir.path().to_str().unwrap()])
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(SmallDisk(dir))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(self.0.path()).status();
    }
}

#[test]
fn a_full_disk_or_an_unwritable_folder_stops_oil_train_before_it_trains() {
    if netns_unavailable().is_some() {
        eprintln!("skipped: mounting a small file system needs root");
        return;
    }
    let _turn = common::turn();
    for (options, needle) in [("size=2m", "MB free; this run writes up to"), ("size=2m,ro", "cannot be written")] {
        let disk = SmallDisk::mount(options).expect("mount -t tmpfs");
        let out_dir = disk.0.path().join(if options.ends_with("ro") { "." } else { "model" });
        let start = Instant::now();
        let out = common::oil(&["train", "--vehicle", "car", "--steps", "800000", "--out", out_dir.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle), "{options}: {err}");
        assert!(start.elapsed() < Duration::from_secs(20), "{options}: the error took {:?}", start.elapsed());
    }
}
