//! `oil launch`: starts a whole graph — the simulator, the five PID teachers
//! and, with `--driver model:DIR`, the learned controller, or with `--driver
//! oil`, the control node and the OIL supervisor training it online over the
//! graph (the supervisor picks whose command reaches `/cmd`) — on a private DDS
//! domain (loopback only unless ROS_LOCALHOST_ONLY says otherwise), either as
//! separate processes with their output prefixed by node name, or with
//! `--in-process` as threads of this one. The driver's command topic is
//! remapped onto the simulator's `/cmd`. It ends when the simulator has run
//! `--steps` steps (with `--driver oil`: when the supervisor has spent
//! `--steps` environment steps of OIL), or on Ctrl-C / SIGTERM, which is
//! passed to every node so each finishes cleanly. `--record FILE` adds the
//! bag recorder; `--history FILE` (with `--driver oil`) the supervisor's bag
//! of models and status; `--foxglove [PORT]` the Foxglove WebSocket bridge,
//! so the Foxglove app shows the run live (ws://127.0.0.1:PORT).
//!
//! Each process's start is reported with its pid; a node that dies (killed,
//! or failed) while the graph runs is reported by name with how it ended,
//! and with `--respawn` (ROS 2 launch's `respawn=True`) started again after
//! `--respawn-delay` with the same arguments: it rejoins the graph (a
//! restarted simulator starts a new episode, which the drivers see by the
//! clock going back).

use crate::nodes::{self, NodeArgs};
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_msgs::topics;
use oil_nodes::simulator_params::SimMode;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct LaunchArgs {
    /// ROS 2 parameter file given to every node (default: the embedded params/<vehicle>.yaml).
    pub params: Option<PathBuf>,
    /// Vehicle: car or uav.
    #[arg(long, default_value = "car")]
    pub vehicle: oil_core::VehicleKind,
    /// Who drives the simulator: teacher:K, model:DIR, or oil (the
    /// supervisor trains the control node online and chooses the driver).
    #[arg(long, default_value = "teacher:1")]
    pub driver: String,
    /// Simulator steps (0 = until Ctrl-C); with `--driver oil`, OIL's
    /// environment-step budget (0 = supervisor.max_env_steps).
    #[arg(long, default_value_t = 0)]
    pub steps: u64,
    /// With `--driver oil`: the supervisor's random seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// With `--driver oil`: the supervisor's bag of every model and status.
    #[arg(long)]
    pub history: Option<PathBuf>,
    /// How the simulator keeps time.
    #[arg(long, value_enum, default_value_t = SimMode::Lockstep)]
    pub mode: SimMode,
    /// Render and publish the camera.
    #[arg(long)]
    pub camera: bool,
    /// DDS domain (default: ROS_DOMAIN_ID, else a private one from the process id).
    #[arg(long)]
    pub domain: Option<u16>,
    /// Run every node as a thread of this process.
    #[arg(long)]
    pub in_process: bool,
    /// Also record every topic of the graph into this ROS 2 MCAP bag
    /// (`oil bag record`, started first so that it misses nothing).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// The control loop's subscriptions (`/odom` and `/waypoints` of the
    /// drivers, `/cmd` of the simulator), as `qos_overrides` parameters:
    /// default best effort in realtime (a lost sample does not hold back the
    /// next; the simulator sends a frame again while its command is missing),
    /// reliable in lockstep (the catalogue's QoS).
    #[arg(long, value_enum)]
    pub control_qos: Option<ControlQos>,
    /// Start a node that dies while the graph runs again (processes only).
    #[arg(long)]
    pub respawn: bool,
    /// Seconds between a node's death and its restart, with `--respawn`.
    #[arg(long, default_value_t = 0.5)]
    pub respawn_delay: f64,
    /// Secure the graph with DDS Security (SROS2): every node joins with
    /// its enclave `/oil/<node>` of this keystore (make one with `oil
    /// security generate-artifacts DIR`), under ROS_SECURITY_STRATEGY=Enforce.
    #[arg(long, value_name = "KEYSTORE")]
    pub secure: Option<PathBuf>,
    /// Serve the graph live to the Foxglove app on ws://127.0.0.1:PORT (the
    /// `foxglove_bridge` node; default port 8765).
    #[arg(long, value_name = "PORT", num_args = 0..=1, default_missing_value = "8765")]
    pub foxglove: Option<u16>,
}

/// In a secured graph, how long the simulator runs before the other nodes
/// start, and the gap between those: rustdds 0.15 loses the endpoint keys of
/// secured participants that discover each other while both are starting
/// (measured: of seven nodes started together, four never received a frame;
/// with the simulator 1.5 s ahead, all did).
pub const SECURE_HEAD_START: Duration = Duration::from_millis(1500);
/// The gap between the other secured nodes' starts.
const SECURE_STAGGER: Duration = Duration::from_millis(300);

/// The enclave of node (or recorder) `name` in a secured graph.
pub fn enclave_of(name: &str) -> String {
    format!("/oil/{name}")
}

/// ROS 2's security variables for a graph secured by `keystore`, after
/// checking that every one of `names` has a usable enclave in it.
fn security_env(keystore: &std::path::Path, names: &[&str]) -> Result<Vec<(&'static str, String)>> {
    let absolute = std::path::absolute(keystore).with_context(|| format!("--secure {}", keystore.display()))?;
    let env = oil_ros::security::SecurityEnv::enforce(absolute.clone());
    for n in names {
        env.enclave(Some(&enclave_of(n))).map_err(|e| {
            anyhow::anyhow!("--secure: {e} (or make them all with `oil security generate-artifacts {}`)", absolute.display())
        })?;
    }
    Ok(env.vars())
}

/// The reliability of the control loop's subscriptions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ControlQos {
    /// Reliable, in order: a lost sample is repaired before later ones are delivered.
    Reliable,
    /// Best effort: the newest sample, whatever was lost before it.
    BestEffort,
}

impl ControlQos {
    /// What `mode` gets unless told otherwise.
    pub fn default_for(mode: SimMode) -> ControlQos {
        match mode {
            SimMode::Lockstep => ControlQos::Reliable,
            SimMode::Realtime => ControlQos::BestEffort,
        }
    }

    /// The `-p qos_overrides…` arguments for a node subscribing to `topics`.
    fn overrides(self, topics: &[&str]) -> Vec<String> {
        match self {
            ControlQos::Reliable => Vec::new(),
            ControlQos::BestEffort => {
                topics.iter().flat_map(|t| ["-p".to_string(), format!("qos_overrides.{t}.subscription.reliability:=best_effort")]).collect()
            }
        }
    }
}

/// Time the recorder gets to be discovered, once it is listening, before the
/// other nodes start.
const RECORDER_HEAD_START: Duration = Duration::from_millis(1500);
/// The longest the recorder may take to start listening (a cold start of a
/// large binary on a busy machine takes seconds).
const RECORDER_READY_TIMEOUT: Duration = Duration::from_secs(30);

/// One node of the graph: its name and `oil node` arguments.
struct Spec {
    name: String,
    args: Vec<String>,
}

fn graph(a: &LaunchArgs) -> Result<Vec<Spec>> {
    let mut common = vec!["-p".to_string(), format!("vehicle:={}", a.vehicle)];
    if let Some(p) = &a.params {
        common.extend(["--params-file".to_string(), p.display().to_string()]);
    }
    let ros = |node: &str, extra: &[String]| -> Spec {
        let mut args = vec![node.to_string(), "--ros-args".to_string()];
        args.extend(common.iter().cloned());
        args.extend(extra.iter().cloned());
        Spec { name: node.to_string(), args }
    };
    let p = |s: String| vec!["-p".to_string(), s];
    let oil = a.driver == "oil";
    let sim_steps = if oil { 0 } else { a.steps };
    let control_qos = a.control_qos.unwrap_or(ControlQos::default_for(a.mode));
    let observation_qos = control_qos.overrides(&[topics::ODOM.name, topics::WAYPOINTS.name]);
    let mut specs = vec![ros(
        "simulator",
        &[
            p(format!("mode:={}", a.mode.as_str())),
            p(format!("max_steps:={sim_steps}")),
            p(format!("camera:={}", a.camera)),
            control_qos.overrides(&[topics::CMD.name]),
        ]
        .concat(),
    )];
    let driver_teacher = match a.driver.split_once(':') {
        Some(("teacher", k)) => Some(k.parse::<usize>().with_context(|| format!("--driver {}: teacher number", a.driver))?),
        Some(("model", _)) => None,
        None if oil => {
            if a.mode != SimMode::Lockstep {
                bail!("--driver oil rolls its drivers out in lockstep: leave out --mode {}", a.mode.as_str());
            }
            None
        }
        _ => bail!("--driver {}: teacher:K, model:DIR or oil", a.driver),
    };
    if a.history.is_some() && !oil {
        bail!("--history is the OIL supervisor's bag: it needs --driver oil");
    }
    // Nodes wait this long without input before they leave (OIL pauses to train between rollouts;
    // secured nodes first authenticate each other, which takes seconds on a busy machine).
    let idle = match (oil, a.secure.is_some()) {
        (true, _) => "max_idle_s:=30",
        (false, true) => "max_idle_s:=20",
        (false, false) => "max_idle_s:=2",
    };
    for k in 1..=5 {
        let mut extra = [p(format!("teacher_id:={k}")), p(idle.into()), observation_qos.clone()].concat();
        if driver_teacher == Some(k) {
            extra.extend(["-r".to_string(), format!("{}:={}", topics::teacher_cmd(k), topics::CMD.name)]);
        }
        let mut s = ros("teacher_pid", &extra);
        s.name = format!("teacher_{k}");
        specs.push(s);
    }
    if let Some(("model", dir)) = a.driver.split_once(':') {
        let extra =
            [p(format!("model:={dir}")), p(idle.into()), vec!["-r".into(), "/control/cmd:=/cmd".into()], observation_qos.clone()].concat();
        specs.push(ros("control", &extra));
    }
    if oil {
        specs.push(ros("control", &[p(idle.into()), observation_qos.clone()].concat()));
        let mut extra = [p("rollouts:=graph".into()), p(format!("seed:={}", a.seed))].concat();
        if a.steps > 0 {
            extra.extend(p(format!("max_env_steps:={}", a.steps)));
        }
        if let Some(h) = &a.history {
            extra.extend(p(format!("bag:={}", h.display())));
        }
        specs.push(ros("supervisor", &extra));
    }
    if let Some(port) = a.foxglove {
        if a.secure.is_some() {
            bail!("--foxglove serves the graph's topics unencrypted to any local client: not with --secure");
        }
        specs.push(ros("foxglove_bridge", &p(format!("port:={port}"))));
    }
    if a.secure.is_some() {
        for s in &mut specs {
            s.args.extend(["--enclave".to_string(), enclave_of(&s.name)]);
        }
    }
    Ok(specs)
}

fn forward(name: String, stream: impl std::io::Read + Send + 'static, err: bool) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            if err {
                eprintln!("[{name}] {line}");
            } else {
                println!("[{name}] {line}");
            }
        }
    })
}

/// Sends SIGINT to `child` (a node finishes cleanly on it).
pub fn interrupt(child: &Child) {
    // SAFETY: kill(2) on our own child's pid with SIGINT has no memory effects.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
}

pub fn run(a: LaunchArgs) -> Result<()> {
    let domain = match a.domain {
        Some(d) => d,
        None => match std::env::var("ROS_DOMAIN_ID").ok().and_then(|v| v.parse().ok()) {
            Some(d) => d,
            None => 100 + (std::process::id() % 100) as u16,
        },
    };
    let localhost = std::env::var("ROS_LOCALHOST_ONLY").unwrap_or_else(|_| "1".into());
    let specs = graph(&a)?;
    let security = match &a.secure {
        Some(k) => {
            let mut names: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
            if a.record.is_some() {
                names.push("recorder");
            }
            security_env(k, &names)?
        }
        None => Vec::new(),
    };
    println!(
        "launching {} nodes on DDS domain {domain} (ROS_LOCALHOST_ONLY={localhost}){}{}",
        specs.len(),
        if a.in_process { ", in process" } else { "" },
        match &a.secure {
            Some(k) => format!(", secured by DDS Security (keystore {}, enclaves /oil/<node>)", k.display()),
            None => String::new(),
        }
    );
    let stop = nodes::shutdown_flag()?;
    if a.in_process && a.record.is_some() {
        bail!("--record runs the recorder as its own process: leave out --in-process");
    }
    if a.in_process && a.secure.is_some() {
        bail!("--secure runs every node as a process of its own: rustdds 0.15 never matches two secured participants of one process; leave out --in-process");
    }
    if a.in_process {
        // Set before any node thread starts; every node reads the domain when it joins.
        std::env::set_var("ROS_DOMAIN_ID", domain.to_string());
        std::env::set_var("ROS_LOCALHOST_ONLY", &localhost);
        return run_in_process(specs, &stop);
    }
    if a.respawn && a.in_process {
        bail!("--respawn restarts processes: leave out --in-process");
    }
    if !(a.respawn_delay.is_finite() && a.respawn_delay >= 0.0) {
        bail!("--respawn-delay {}: seconds, 0 or more", a.respawn_delay);
    }
    let children = start_processes(&a, specs, domain, &localhost, security)?;
    wait_and_stop(children, &stop, a.respawn, Duration::from_secs_f64(a.respawn_delay))
}

/// The nodes as threads of this process, until the supervisor (if any) ends.
fn run_in_process(specs: Vec<Spec>, stop: &AtomicBool) -> Result<()> {
    let mut handles = Vec::new();
    for s in specs {
        let mut it = s.args.into_iter();
        let name = it.next().unwrap_or_default();
        let args = NodeArgs { name, args: it.collect() };
        let label = s.name.clone();
        handles.push((label, std::thread::spawn(move || nodes::run(args))));
    }
    // An OIL run ends with its supervisor: then every other node gets the
    // same SIGINT a Ctrl-C would send (each node's handler sets its flag).
    if let Some((_, lead)) = handles.iter().find(|(l, _)| l == "supervisor") {
        while !lead.is_finished() && !nodes::stopping(stop) {
            std::thread::sleep(Duration::from_millis(20));
        }
        // SAFETY: raise(3) delivers SIGINT to this process, whose handlers only set flags.
        unsafe {
            libc::raise(libc::SIGINT);
        }
    }
    let mut failed = Vec::new();
    for (label, h) in handles {
        match h.join() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => failed.push(format!("{label}: {e:#}")),
            Err(_) => failed.push(format!("{label}: panicked")),
        }
    }
    if !failed.is_empty() {
        bail!("nodes failed: {}", failed.join("; "));
    }
    Ok(())
}

/// One process of the graph: what starts it, and its current run.
struct Proc {
    name: String,
    /// `oil` subcommand: `node` or `bag`.
    command: &'static str,
    args: Vec<String>,
    child: Option<Child>,
    /// With `--respawn`: when to start it again.
    restart_at: Option<Instant>,
    restarts: u32,
}

/// The graph's processes, with their output forwarded.
struct Children {
    procs: Vec<Proc>,
    pumps: Vec<std::thread::JoinHandle<()>>,
    exe: PathBuf,
    domain: u16,
    localhost: String,
    /// `ROS_SECURITY_*` for every process (empty: an open graph).
    security: Vec<(&'static str, String)>,
}

impl Children {
    /// Starts (or starts again) process `i`, forwarding its output.
    fn start(&mut self, i: usize) -> Result<()> {
        let p = &mut self.procs[i];
        let mut cmd = Command::new(&self.exe);
        cmd.arg(p.command)
            .args(&p.args)
            .env("ROS_DOMAIN_ID", self.domain.to_string())
            .env("ROS_LOCALHOST_ONLY", &self.localhost)
            .envs(self.security.iter().map(|(k, v)| (*k, v)))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if !self.security.is_empty() && p.command == "bag" {
            // `oil bag record` takes no --ros-args: its enclave comes the other way ROS 2 offers.
            cmd.env("ROS_SECURITY_ENCLAVE_OVERRIDE", enclave_of(&p.name));
        }
        let mut child = cmd.spawn().with_context(|| format!("starting {}", p.name))?;
        if let Some(o) = child.stdout.take() {
            self.pumps.push(forward(p.name.clone(), o, false));
        }
        if let Some(e) = child.stderr.take() {
            self.pumps.push(forward(p.name.clone(), e, true));
        }
        let again = if p.restarts > 0 { format!(" again (restart {})", p.restarts) } else { String::new() };
        println!("[launch] started {}{again} (pid {})", p.name, child.id());
        p.child = Some(child);
        p.restart_at = None;
        Ok(())
    }
}

/// Starts every node (and with `--record` the recorder first, waiting until it listens) as a process.
fn start_processes(
    a: &LaunchArgs,
    specs: Vec<Spec>,
    domain: u16,
    localhost: &str,
    security: Vec<(&'static str, String)>,
) -> Result<Children> {
    let exe = std::env::current_exe().context("finding the oil binary")?;
    let proc = |name: String, command, args| Proc { name, command, args, child: None, restart_at: None, restarts: 0 };
    let mut procs: Vec<Proc> = specs.into_iter().map(|s| proc(s.name, "node", s.args)).collect();
    // The recorder creates this file once it listens on every topic.
    let ready_file = std::env::temp_dir().join(format!("oil-launch-{}-recorder-ready", std::process::id()));
    let _ = std::fs::remove_file(&ready_file);
    if let Some(bag) = &a.record {
        let mut args = vec!["record".into(), "-o".into(), bag.display().to_string(), "--vehicle".into(), a.vehicle.to_string()];
        args.extend(["--ready-file".to_string(), ready_file.display().to_string()]);
        procs.insert(0, proc("recorder".into(), "bag", args));
    }
    let n = procs.len();
    let mut c = Children { procs, pumps: Vec::new(), exe, domain, localhost: localhost.to_string(), security };
    for i in 0..n {
        if !c.security.is_empty() && i > 0 {
            std::thread::sleep(if c.procs[i - 1].name == "simulator" { SECURE_HEAD_START } else { SECURE_STAGGER });
        }
        c.start(i)?;
        if c.procs[i].name == "recorder" {
            let since = std::time::Instant::now();
            while !ready_file.exists() && since.elapsed() < RECORDER_READY_TIMEOUT {
                if let Some(child) = c.procs[i].child.as_mut() {
                    if child.try_wait()?.is_some() {
                        break;
                    }
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            if !ready_file.exists() {
                tracing::warn!("the recorder did not report listening within {RECORDER_READY_TIMEOUT:?}; starting the graph anyway");
            }
            let _ = std::fs::remove_file(&ready_file);
            std::thread::sleep(RECORDER_HEAD_START);
        }
    }
    Ok(c)
}

/// How a process ended, in words.
fn ended(status: &std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status.signal() {
        Some(libc::SIGKILL) => "killed by SIGKILL".into(),
        Some(libc::SIGTERM) => "ended by SIGTERM".into(),
        Some(libc::SIGSEGV) => "crashed (SIGSEGV)".into(),
        Some(libc::SIGABRT) => "aborted (SIGABRT)".into(),
        Some(sig) => format!("killed by signal {sig}"),
        None => format!("exited with {status}"),
    }
}

/// Until the simulator (or the supervisor, which ends an OIL run) ends or
/// we are told to stop, reporting (and with `respawn`, restarting after
/// `delay`) any node that dies meanwhile; then everyone else stops cleanly,
/// or is killed after a grace period. A reaped child's pid is never
/// signalled again (it could belong to another process by then).
fn wait_and_stop(mut c: Children, stop: &AtomicBool, respawn: bool, delay: Duration) -> Result<()> {
    let lead = if c.procs.iter().any(|p| p.name == "supervisor") { "supervisor" } else { "simulator" };
    // Every death while the graph ran: "name (how)".
    let mut deaths = Vec::new();
    'graph: while !nodes::stopping(stop) {
        for i in 0..c.procs.len() {
            if let Some(at) = c.procs[i].restart_at {
                if Instant::now() >= at {
                    c.procs[i].restarts += 1;
                    c.start(i)?;
                }
                continue;
            }
            let p = &mut c.procs[i];
            let Some(child) = p.child.as_mut() else { continue };
            let Some(st) = child.try_wait()? else { continue };
            let pid = child.id();
            p.child = None;
            if p.name == lead && st.success() {
                break 'graph;
            }
            if nodes::stopping(stop) {
                break 'graph;
            }
            let how = ended(&st);
            eprintln!("[launch] {} (pid {pid}) died: {how}", p.name);
            deaths.push(format!("{} ({how})", p.name));
            if respawn {
                eprintln!("[launch] restarting {} in {:.1} s", p.name, delay.as_secs_f64());
                p.restart_at = Some(Instant::now() + delay);
            } else if p.name == lead {
                break 'graph;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let Children { mut procs, pumps, .. } = c;
    // The recorder stops last, once the nodes have ended, so that it records
    // what they publish as they stop (their last commands and health reports).
    procs.sort_by_key(|p| p.name == "recorder");
    for p in procs.iter().filter(|p| p.name != "recorder") {
        if let Some(child) = &p.child {
            interrupt(child);
        }
    }
    let deadline = Instant::now() + Duration::from_secs(5);
    // Without --respawn a death is a failure of the run; with it, a restart.
    let mut failed = if respawn { Vec::new() } else { deaths };
    let mut restarted = Vec::new();
    for mut p in procs {
        if p.restarts > 0 {
            restarted.push(format!("{} x{}", p.name, p.restarts));
        }
        let Some(mut child) = p.child.take() else { continue };
        // The recorder has its own grace period, from its stop.
        let deadline = if p.name == "recorder" {
            interrupt(&child);
            Instant::now() + Duration::from_secs(5)
        } else {
            deadline
        };
        let status = loop {
            match child.try_wait()? {
                Some(s) => break Some(s),
                None if Instant::now() > deadline => {
                    child.kill().ok();
                    child.wait().ok();
                    break None;
                }
                None => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        match status {
            Some(s) if s.success() => {}
            Some(s) => failed.push(format!("{} ({})", p.name, ended(&s))),
            None => failed.push(format!("{} (killed after the grace period)", p.name)),
        }
    }
    for p in pumps {
        p.join().ok();
    }
    if !restarted.is_empty() {
        println!("[launch] restarted: {}", restarted.join(", "));
    }
    if !failed.is_empty() {
        bail!("nodes did not end cleanly: {}", failed.join(", "));
    }
    Ok(())
}
