//! OIL on rollout worker processes over DDS (`-p rollouts:=workers`): two
//! `oil node rollout_worker` processes, one of them killed during the run,
//! and the supervisor train exactly as `OilRun` does in process — the same
//! choices of t*, the same values, the same network, bit for bit; the same
//! with the workers and the supervisor on three simulated hosts (network
//! namespaces on a private bridge: DDS discovers across it by multicast,
//! and nothing reaches the machine's own interfaces). Otherwise loopback
//! only (ROS_LOCALHOST_ONLY=1), each test in its own domain.

mod common;
#[path = "../nodes/oil/src/netns.rs"]
#[allow(dead_code)]
mod netns;

use common::{finish, interrupt, oil_node};
use oil_core::VehicleKind;
use oil_train::OilRun;
use serde_json::Value;
use std::process::Child;
use std::time::Duration;

/// The committed car run configuration with `budget` steps (what the supervisor reads from params/car.yaml).
fn car_run(budget: u64, teachers: &[usize]) -> OilRun {
    let mut cfg = oil_nodes::supervisor::run_config(&common::params(VehicleKind::Car), &[], VehicleKind::Car).unwrap();
    cfg.max_env_steps = budget;
    let all = common::teachers(VehicleKind::Car);
    let chosen = teachers.iter().map(|k| all[k - 1].boxed_clone()).collect();
    OilRun::new(VehicleKind::Car, cfg, common::sim_config(VehicleKind::Car), common::tracks(VehicleKind::Car, "train"), chosen)
}

/// What a phase reports: its name, the environment steps so far, V of each teacher, t*, V of the learner.
type PhaseRow = (String, u64, Vec<f64>, i32, f64);

/// The in-process run's phases, and the run.
fn in_process(budget: u64, teachers: &[usize]) -> (Vec<PhaseRow>, OilRun) {
    let mut run = car_run(budget, teachers);
    let mut phases = Vec::new();
    run.run(&mut |r| {
        phases.push((r.phase.as_str().to_string(), r.env_steps, r.teacher_values.to_vec(), r.selected as i32, r.learner_value))
    })
    .unwrap();
    (phases, run)
}

fn worker(domain: u16, k: usize) -> Child {
    let name = format!("__node:=rollout_worker_{k}");
    oil_node(domain, &["rollout_worker", "--ros-args", "-r", &name, "-p", "max_idle_s:=120"]).spawn().unwrap()
}

/// The supervisor's bag holds every phase's status and network as the in-process run had them.
fn assert_trained_as_in_process(s: &Value, history: &std::path::Path, phases: &[PhaseRow], run: &OilRun) {
    assert_eq!(s["rollouts"], "workers");
    assert_eq!(s["chosen"], Value::from(run.chosen.clone()));
    assert_eq!((s["env_steps"].as_u64(), s["rounds"].as_u64()), (Some(run.env_steps), Some(run.rounds)));
    let msgs = oil_bag::BagReader::open(history).unwrap().read_all().unwrap();
    let statuses: Vec<PhaseRow> = msgs
        .iter()
        .filter(|m| m.topic == "/oil/status")
        .map(|m| m.decode::<oil_msgs::oil_msgs::OilStatus>().unwrap())
        .map(|st| (st.phase, st.env_steps, st.teacher_values, st.selected_teacher, st.learner_value))
        .collect();
    assert_eq!(statuses.len(), phases.len());
    for (k, (w, p)) in statuses.iter().zip(phases).enumerate() {
        assert_eq!(w, p, "phase {k}");
    }
    // The last network published is the in-process run's, bit for bit.
    let models: Vec<oil_msgs::oil_msgs::ControlModel> =
        msgs.iter().filter(|m| m.topic == "/control_model").map(|m| m.decode().unwrap()).collect();
    assert_eq!(models.len() as u64, s["models_published"].as_u64().unwrap());
    let last = oil_learn::onnx::from_onnx(&models.last().unwrap().data).unwrap();
    assert_eq!(last, run.learner.trainer.weights());
    // The rollouts the workers simulated are every environment step but the act phases, done here.
    assert!(s["worker_steps"].as_u64().unwrap() < run.env_steps, "{s}");
}

#[test]
fn two_rollout_workers_one_killed_midway_train_exactly_as_in_process() {
    let domain = 95u16;
    let budget = 120_000u64;
    let (w1, mut w2) = (worker(domain, 1), worker(domain, 2));
    let history = std::env::temp_dir().join(format!("oil-workers-{}.mcap", std::process::id()));
    let bag = format!("bag:={}", history.display());
    let steps = format!("max_env_steps:={budget}");
    let args = [
        "supervisor",
        "--ros-args",
        "-p",
        "rollouts:=workers",
        "-p",
        &steps,
        "-p",
        "teachers:=1,3,4",
        "-p",
        "worker_lost_s:=1",
        "-p",
        &bag,
    ];
    let supervisor = oil_node(domain, &args).spawn().unwrap();
    // Worker 2 dies without a word (SIGKILL) while the run goes on.
    std::thread::sleep(Duration::from_secs(3));
    w2.kill().unwrap();
    w2.wait().unwrap();
    let s = finish(supervisor, Duration::from_secs(240), "supervisor");
    interrupt(&w1);
    let w = finish(w1, Duration::from_secs(30), "worker 1");

    let (phases, run) = in_process(budget, &[1, 3, 4]);
    assert!(s["seconds"].as_f64().unwrap() > 3.0, "the run ended before worker 2 was killed: make it longer: {s}");
    assert_trained_as_in_process(&s, &history, &phases, &run);
    let workers: Vec<&str> = s["workers"].as_array().unwrap().iter().map(|w| w.as_str().unwrap()).collect();
    assert_eq!(workers.len(), 2, "{s}");
    assert!(workers.iter().any(|n| n.starts_with("/rollout_worker_2@")), "{s}");
    assert_eq!(s["dispatch"]["workers_lost"], 1, "{s}");
    assert!(w["rollouts"].as_u64().unwrap() > 0 && w["refused"] == 0, "{w}");
    std::fs::remove_file(&history).ok();
}

#[test]
fn a_supervisor_without_workers_says_so_and_exits() {
    let s = oil_node(96, &["supervisor", "--ros-args", "-p", "rollouts:=workers", "-p", "timeout_s:=2"]).output().unwrap();
    let err = String::from_utf8_lossy(&s.stderr);
    assert!(!s.status.success());
    assert!(err.contains("no rollout worker for 2.0 s") && err.contains("oil node rollout_worker"), "{err}");
}

#[test]
fn workers_on_two_simulated_hosts_train_exactly_as_in_process() {
    let hosts = netns::SimulatedHosts::create(&format!("oilw{}-", std::process::id()), 3).unwrap();
    let oil = std::path::Path::new(env!("CARGO_BIN_EXE_oil"));
    // Host 0 the supervisor, hosts 1 and 2 a worker each; DDS on the LAN, as between machines.
    let node = |k: usize, args: &[&str]| {
        let mut c = hosts.command(k, oil);
        c.arg("node")
            .args(args)
            .current_dir(common::root())
            .env_remove("ROS_LOCALHOST_ONLY")
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
            .env("ROS_DOMAIN_ID", "3")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped());
        c.spawn().unwrap()
    };
    let workers: Vec<Child> = (1..=2)
        .map(|k| node(k, &["rollout_worker", "--ros-args", "-r", &format!("__node:=rollout_worker_{k}"), "-p", "max_idle_s:=120"]))
        .collect();
    let budget = 24_000u64;
    let history = std::env::temp_dir().join(format!("oil-hosts-{}.mcap", std::process::id()));
    let (steps, bag) = (format!("max_env_steps:={budget}"), format!("bag:={}", history.display()));
    let s = finish(
        node(0, &["supervisor", "--ros-args", "-p", "rollouts:=workers", "-p", &steps, "-p", &bag]),
        Duration::from_secs(240),
        "supervisor",
    );
    let summaries: Vec<Value> = workers
        .into_iter()
        .enumerate()
        .map(|(k, w)| {
            interrupt(&w);
            finish(w, Duration::from_secs(30), &format!("worker {}", k + 1))
        })
        .collect();
    let (phases, run) = in_process(budget, &[1, 2, 3, 4, 5]);
    assert_trained_as_in_process(&s, &history, &phases, &run);
    assert_eq!(s["workers"].as_array().unwrap().len(), 2, "{s}");
    let mut sent = 0;
    for (k, w) in summaries.iter().enumerate() {
        assert!(w["rollouts"].as_u64().unwrap() > 0 && w["refused"] == 0, "{w}");
        sent += hosts.traffic(k + 1).unwrap().0;
    }
    // Every result the supervisor took crossed the bridge from a worker's host.
    let results = s["traffic"]["result_bytes"].as_u64().unwrap();
    assert!(results > 100_000 && sent >= results, "the worker hosts put {sent} bytes on the LAN for {results} bytes of results");
    std::fs::remove_file(&history).ok();
}
