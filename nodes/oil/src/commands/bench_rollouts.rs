//! `oil bench rollouts`: OIL's rollouts on rollout worker processes against
//! the same rollouts in this process (the baseline, measured in the same
//! run). A driver process (the supervisor's side: `oil_train::workers` over
//! `oil_nodes::worker_transport`) sends observe phases — five teachers and
//! the learner labelled by all five, 300 steps each from one s1 — to 1, 2,
//! ... K `oil node rollout_worker` processes, each on a simulated host of its
//! own (network namespaces on a private bridge; `--loopback`: one loopback
//! domain, no root needed). Reported: rollouts/s and env steps/s; the bytes
//! and messages per rollout; the overhead per rollout (request to result
//! beyond the rollout itself, one worker, one job at a time); the driver's
//! CPU time per rollout, and from it how many workers one supervisor core
//! could feed.

use super::bench_lockstep::{spawn_in, summary};
use crate::netns::SimulatedHosts;
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_core::VehicleKind;
use oil_learn::MlpPolicy;
use oil_nodes::config::NodeConfig;
use oil_nodes::supervisor::SupervisorParams;
use oil_nodes::tracks::{load_tracks, Split};
use oil_nodes::worker_transport::{DdsWorkers, TransportCounts};
use oil_ros::{Executor, RosNode};
use oil_sim::reward::TrajectoryStats;
use oil_train::workers::{DispatchConfig, WorkerCounts, WorkerPlan, WorkerWorld};
use oil_train::{InProcessWorld, Learner, OilWorld};
use serde_json::{json, Value};
use std::cell::RefCell;
use std::process::Command;
use std::rc::Rc;
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct RolloutsBenchArgs {
    /// Vehicle: car or uav.
    #[arg(long, default_value = "car")]
    vehicle: VehicleKind,
    /// Most workers: 1, 2, ... up to this many.
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// Observe phases (6 rollouts each) per configuration.
    #[arg(long, default_value_t = 150)]
    phases: usize,
    /// Steps per rollout.
    #[arg(long, default_value_t = 300)]
    steps: usize,
    /// DDS domain.
    #[arg(long, default_value_t = 190)]
    domain: u16,
    /// All processes on one loopback domain instead of simulated hosts (no root needed).
    #[arg(long)]
    loopback: bool,
}

#[derive(Args)]
pub struct RolloutsDriverArgs {
    #[arg(long)]
    vehicle: VehicleKind,
    #[arg(long)]
    workers: usize,
    #[arg(long)]
    in_flight: usize,
    #[arg(long)]
    phases: usize,
    #[arg(long)]
    steps: usize,
}

/// This process's CPU time (user + system), seconds.
fn cpu_seconds() -> f64 {
    // SAFETY: getrusage(2) writes only into the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return 0.0;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// A world's observe phases: (seconds, rollouts, env steps); s1 moves on 60 steps between phases.
fn observe_phases(world: &mut dyn OilWorld, phases: usize, steps: usize) -> Result<(f64, u64, u64)> {
    let choose = |_: &[TrajectoryStats]| 0;
    let (mut rollouts, mut env_steps) = (0u64, 0u64);
    let start = Instant::now();
    for _ in 0..phases {
        world.begin_round()?;
        let (teachers, _, learner) = world.observe(steps, &choose)?;
        rollouts += teachers.len() as u64 + 1;
        env_steps += teachers.iter().map(|s| s.steps as u64).sum::<u64>() + learner.stats.steps as u64;
        world.act(60)?;
    }
    Ok((start.elapsed().as_secs_f64(), rollouts, env_steps))
}

fn node_config(vehicle: VehicleKind) -> Result<NodeConfig> {
    let args: Vec<String> = ["--ros-args", "-p", &format!("vehicle:={vehicle}")].iter().map(|s| s.to_string()).collect();
    Ok(NodeConfig::for_node::<SupervisorParams>(&args)?)
}

/// The local world of a run with all five teachers, and the learner network it drives with.
fn local_world(config: &NodeConfig) -> Result<(InProcessWorld, MlpPolicy)> {
    let teachers = (1..=5).map(|k| config.teacher(k)).collect::<Result<Vec<_>, _>>()?;
    let tracks = load_tracks(config.vehicle, &[], Split::Train)?;
    let learner = Learner::new(config.vehicle, oil_learn::TrainConfig::default()).policy();
    Ok((InProcessWorld::new(config.sim.clone(), tracks, teachers, learner.clone()), learner))
}

/// The driver (hidden `oil bench rollouts-driver`): observe phases on the workers; prints its JSON line.
pub fn driver(a: RolloutsDriverArgs) -> Result<()> {
    let config = node_config(a.vehicle)?;
    let mut node = RosNode::new("rollouts_driver", config.ros_for("rollouts_driver")?)?;
    let exec = Executor::new(None)?;
    let traffic = Rc::new(RefCell::new(TransportCounts::default()));
    let transport = DdsWorkers::new(&mut node, a.vehicle, exec, Box::new(|_| {}), Rc::clone(&traffic))?;
    let plan = WorkerPlan {
        vehicle: a.vehicle,
        teacher_ids: (1..=5).collect(),
        config_digest: config.rollout_digest()?,
        dispatch: DispatchConfig { in_flight: a.in_flight, ..DispatchConfig::default() },
        alone_timeout: Duration::from_secs(30),
    };
    let counts = Rc::new(RefCell::new(WorkerCounts::default()));
    let (local, learner) = local_world(&config)?;
    let mut world = WorkerWorld::new(local, plan, transport, Rc::clone(&counts));
    world.set_learner(&learner, 1)?;
    world.wait_for_workers(a.workers, Duration::from_secs(30))?;
    // One phase to warm up (the workers' simulators, the learner network taken), then the measurement.
    observe_phases(&mut world, 1, a.steps)?;
    let before = (traffic.borrow().clone(), cpu_seconds());
    let (seconds, rollouts, env_steps) = observe_phases(&mut world, a.phases, a.steps)?;
    let cpu = cpu_seconds() - before.1;
    let (t, t0) = (traffic.borrow().clone(), before.0);
    println!(
        "{}",
        json!({
            "seconds": seconds, "rollouts": rollouts, "env_steps": env_steps, "cpu_s": cpu,
            "requests": t.requests - t0.requests, "request_bytes": t.request_bytes - t0.request_bytes,
            "results": t.results - t0.results, "result_bytes": t.result_bytes - t0.result_bytes,
            "workers": counts.borrow().workers, "resent": counts.borrow().dispatch.resent,
        })
    );
    Ok(())
}

/// Where the processes of one configuration run.
enum Place {
    Loopback(u16),
    Hosts(SimulatedHosts, u16),
}

impl Place {
    /// `oil ARGS` as process number `k` (0: the driver, its own host).
    fn spawn(&self, k: usize, args: &[String]) -> Result<std::process::Child> {
        let exe = std::env::current_exe().context("finding the oil binary")?;
        match self {
            Place::Loopback(domain) => spawn_in(Command::new(exe), *domain, true, args),
            Place::Hosts(hosts, domain) => spawn_in(hosts.command(k, &exe), *domain, false, args),
        }
    }
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// One configuration: `workers` workers, `in_flight` jobs each.
fn on_workers(a: &RolloutsBenchArgs, place: &Place, workers: usize, in_flight: usize) -> Result<(Value, Vec<Value>)> {
    let mut children = Vec::new();
    for k in 1..=workers {
        let args = ["node", "rollout_worker", "--ros-args", "-r", &format!("__node:=rollout_worker_{k}"), "-p", "max_idle_s:=5"];
        let mut args = strings(&args);
        args.extend(strings(&["-p", &format!("vehicle:={}", a.vehicle)]));
        children.push(place.spawn(k, &args)?);
    }
    let driver = strings(&[
        "bench",
        "rollouts-driver",
        "--vehicle",
        a.vehicle.as_str(),
        "--workers",
        &workers.to_string(),
        "--in-flight",
        &in_flight.to_string(),
        "--phases",
        &a.phases.to_string(),
        "--steps",
        &a.steps.to_string(),
    ]);
    let d = summary(place.spawn(0, &driver)?, "the driver")?;
    let w = children.into_iter().map(|c| summary(c, "a rollout worker")).collect::<Result<Vec<_>>>()?;
    Ok((d, w))
}

pub fn run(a: RolloutsBenchArgs) -> Result<()> {
    if a.workers == 0 {
        bail!("--workers 0: at least one");
    }
    let config = node_config(a.vehicle)?;
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let where_ = if a.loopback { "one loopback domain".to_string() } else { "simulated hosts (network namespaces on a bridge)".into() };
    println!(
        "oil bench rollouts: {} observe phases of 6 rollouts x {} steps ({}), workers on {where_}, {cores} cores",
        a.phases, a.steps, a.vehicle
    );
    let (mut local, _) = local_world(&config)?;
    let (secs, rollouts, steps) = observe_phases(&mut local, a.phases, a.steps)?;
    let base = steps as f64 / secs;
    println!("{:<34} {:>11} {:>13} {:>14} {:>12}", "configuration", "rollouts/s", "env steps/s", "vs in process", "vs 1 worker");
    println!("{:<34} {:>11.0} {:>13.0} {:>13.2}x {:>12}", "in process (teachers on rayon)", rollouts as f64 / secs, base, 1.0, "");
    let mut configs = vec![(1, 1)];
    configs.extend((1..=a.workers).map(|w| (w, 2)));
    let mut one = None;
    let mut serial = None;
    for (i, (workers, in_flight)) in configs.into_iter().enumerate() {
        let domain = a.domain + i as u16;
        let place = if a.loopback {
            Place::Loopback(domain)
        } else {
            Place::Hosts(SimulatedHosts::create(&format!("oilb{}-", std::process::id()), workers + 1)?, domain)
        };
        let (d, w) = on_workers(&a, &place, workers, in_flight)?;
        // Everything the driver's host put on the LAN and took from it: DDS's own traffic (discovery, heartbeats, acks) included.
        let wire = match &place {
            Place::Hosts(hosts, _) => Some(hosts.traffic(0)?),
            Place::Loopback(_) => None,
        };
        let (secs, rollouts, steps) =
            (d["seconds"].as_f64().unwrap_or(0.0), d["rollouts"].as_u64().unwrap_or(0), d["env_steps"].as_u64().unwrap_or(0));
        let rate = steps as f64 / secs.max(1e-9);
        if in_flight == 2 && workers == 1 {
            one = Some(rate);
        }
        let vs_one = one.map(|o| format!("{:.2}x", rate / o)).unwrap_or_default();
        let name = format!("{workers} worker{}, {in_flight} in flight each", if workers > 1 { "s" } else { "" });
        println!("{name:<34} {:>11.0} {rate:>13.0} {:>13.2}x {vs_one:>12}", rollouts as f64 / secs.max(1e-9), rate / base);
        if in_flight == 1 {
            // The worker's own time per rollout (its summary counts the warm-up phase too).
            let busy: f64 = w.iter().map(|s| s["busy_s"].as_f64().unwrap_or(0.0)).sum();
            let done: u64 = w.iter().map(|s| s["rollouts"].as_u64().unwrap_or(0)).sum();
            serial = Some((secs / rollouts.max(1) as f64, busy / done.max(1) as f64, d.clone(), wire));
        }
    }
    if let Some((wall, own, d, wire)) = serial {
        let per = |k: &str| d[k].as_f64().unwrap_or(0.0) / d["rollouts"].as_f64().unwrap_or(1.0).max(1.0);
        let overhead = wall - own;
        println!(
            "per rollout: {:.0} B request + {:.0} B result, {:.1} messages; request to result {:.0} us, of which the rollout itself {:.0} us: overhead {:.0} us = {:.1}% (1 worker, 1 in flight)",
            per("request_bytes"),
            per("result_bytes"),
            per("requests") + per("results"),
            wall * 1e6,
            own * 1e6,
            overhead * 1e6,
            100.0 * overhead / own.max(1e-12)
        );
        if let Some((sent, received)) = wire {
            // The warm-up phase and discovery are in the counters too: per rollout of the whole run.
            let all = d["rollouts"].as_f64().unwrap_or(0.0) + 6.0;
            println!(
                "on the wire (the driver's bridge port, DDS's own traffic included): {:.0} B sent + {:.0} B received per rollout",
                sent as f64 / all,
                received as f64 / all
            );
        }
        let cpu = per("cpu_s");
        println!(
            "the supervisor's CPU per rollout: {:.0} us, so one supervisor core sends and takes back {:.0} rollouts/s: {:.0} workers at {:.0} rollouts/s each (training aside)",
            cpu * 1e6,
            1.0 / cpu.max(1e-12),
            (1.0 / cpu.max(1e-12)) / (1.0 / own.max(1e-12)),
            1.0 / own.max(1e-12)
        );
    }
    Ok(())
}
