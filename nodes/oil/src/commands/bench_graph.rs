//! `oil bench graph`: DDS latency on this machine, in one process with two
//! participants on loopback. A "camera" node publishes 320x180 rgb8 images
//! (best effort, depth 5) at each rate; a "controller" node, waiting in the
//! executor as every node does, answers each one
//! with a CarControl carrying the image's stamp (reliable); the camera side
//! measures image publish -> command received, and the controller side the
//! first hop (publish -> image received). Percentiles over all frames.
//! With `--ddsperf`, Cyclone DDS's own ping/pong tool measures the round
//! trip of the same payload on the same loopback, as the reference. With
//! `--secure`, the exchange runs twice more with the controller in a process
//! of its own (rustdds 0.15 cannot match two secured participants of one
//! process): open, then secured by DDS Security (a fresh SROS2 keystore,
//! SROS2's default governance: signed RTPS, encrypted discovery and data),
//! and the secured latencies are printed against those open ones.

use crate::commands::launch::enclave_of;
use anyhow::{Context, Result};
use clap::Args;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::CarControl;
use oil_msgs::sensor_msgs::Image;
use oil_msgs::std_msgs::Header;
use oil_ros::executor::drain;
use oil_ros::security::SecurityEnv;
use oil_ros::{qos, DdsEnv, Executor, RosArgs, RosNode, Wake};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct GraphBenchArgs {
    /// Seconds per rate.
    #[arg(long, default_value_t = 5.0)]
    seconds: f64,
    /// Image rates to measure, Hz.
    #[arg(long, value_delimiter = ',', default_value = "30,60")]
    rates: Vec<f64>,
    /// Also run Cyclone DDS's own `ddsperf` (Debian cyclonedds-tools) ping/pong
    /// with the same 172,800-byte payload on loopback and print our round trip
    /// against its round trip.
    #[arg(long)]
    ddsperf: bool,
    /// Also measure the exchange secured by DDS Security and print the secured
    /// latencies against the open ones.
    #[arg(long)]
    secure: bool,
}

/// The longest the two participants may take to match (and, secured, to authenticate).
const DISCOVERY_TIMEOUT: Duration = Duration::from_secs(30);

/// One rate's measurement.
struct RateResult {
    rate: f64,
    frames: usize,
    answered: usize,
    p50: f64,
    p99: f64,
    hop_p50: f64,
    hop_p99: f64,
}

/// Cyclone on loopback only (the same configuration the tests give their peers).
const CYCLONE_LOOPBACK: &str = "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>\
    <AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address=\"127.0.0.1\"/></Peers>\
    <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>";

/// `ddsperf` ping at `rate` Hz with `size`-byte samples against a pong in
/// another process, for `seconds`: the p50 and p99 round trip in ms (the
/// median over its per-second reports).
pub fn ddsperf_round_trip(rate: f64, size: usize, seconds: u32, domain: u16) -> Result<(f64, f64)> {
    use std::process::{Command, Stdio};
    let run = |args: &[String]| {
        Command::new("ddsperf")
            .args(["-D", &(seconds + 3).to_string(), "-i", &domain.to_string()])
            .args(args)
            .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
    };
    let pong = run(&["pong".to_string()]).context("running ddsperf (Debian package cyclonedds-tools)")?;
    let ping = run(&["ping".to_string(), format!("{rate}Hz"), "size".to_string(), size.to_string()]).context("running ddsperf")?;
    let out = ping.wait_with_output()?;
    let _ = pong.wait_with_output();
    let text = String::from_utf8_lossy(&out.stdout);
    // Lines like "... size 172800 mean 575.520us min 212.173us 50% 302.218us 90% ... 99% 2279.153us ...".
    let field = |line: &str, key: &str| -> Option<f64> {
        let mut it = line.split_whitespace();
        while let Some(w) = it.next() {
            if w == key {
                return it.next()?.strip_suffix("us")?.parse::<f64>().ok().map(|us| us * 1e-3);
            }
        }
        None
    };
    let (mut p50s, mut p99s): (Vec<f64>, Vec<f64>) =
        text.lines().filter(|l| l.contains(&format!("size {size}"))).filter_map(|l| Some((field(l, "50%")?, field(l, "99%")?))).unzip();
    if p50s.is_empty() {
        anyhow::bail!("ddsperf reported no round trips: {text}{}", String::from_utf8_lossy(&out.stderr));
    }
    Ok((percentile(&mut p50s, 0.5), percentile(&mut p99s, 0.5)))
}

/// The `p` quantile (0..=1) of `v`, nearest rank; NaN for no values.
pub fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * p).round() as usize]
}

pub fn run(a: GraphBenchArgs) -> Result<()> {
    let env = DdsEnv::from_env()?;
    println!("oil bench graph — domain {}, localhost only: {}", env.domain_id, env.localhost_only);
    let open = measure(&a)?;
    for r in &open {
        print_rate(r);
        if a.ddsperf {
            let (d50, d99) = ddsperf_round_trip(r.rate, 320 * 180 * 3, a.seconds.ceil() as u32, env.domain_id.wrapping_add(1))?;
            println!(
                "        ddsperf ping/pong of the same payload: round trip p50 {d50:.3} ms  p99 {d99:.3} ms   ours / ddsperf: p50 {:.2}x  p99 {:.2}x",
                r.p50 / d50,
                r.p99 / d99
            );
        }
    }
    if a.secure {
        secured(&a)?;
    }
    Ok(())
}

fn print_rate(r: &RateResult) {
    println!(
        "  {:>4.0} Hz  {:>4}/{} answered  image -> command p50 {:.3} ms  p99 {:.3} ms   (image hop p50 {:.3} ms  p99 {:.3} ms; command hop p50 {:.3} ms)",
        r.rate,
        r.answered,
        r.frames,
        r.p50,
        r.p99,
        r.hop_p50,
        r.hop_p99,
        r.p50 - r.hop_p50
    );
}

/// The exchange with the controller in a child process, open and then
/// secured by a fresh keystore: the secured latencies against the open ones.
#[cfg(feature = "security")]
fn secured(a: &GraphBenchArgs) -> Result<()> {
    use oil_security::{EnclavePolicy, Keystore};
    let dir = std::env::temp_dir().join(format!("oil-bench-graph-keystore-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let keystore = Keystore::create(&dir)?;
    for n in ["bench_camera", "bench_controller"] {
        keystore.create_enclave(&EnclavePolicy::allow_all(&enclave_of(n)))?;
    }
    let on = SecurityEnv::enforce(keystore.root().to_path_buf());
    let off = SecurityEnv { enabled: false, ..on.clone() };
    println!("controller in a process of its own, open:");
    let open = measure_across(a, &off);
    let secure = open.as_ref().ok().map(|_| {
        println!("the same, secured by DDS Security (SROS2 default governance: RTPS signed, discovery and data encrypted):");
        measure_across(a, &on)
    });
    let _ = std::fs::remove_dir_all(&dir);
    let (open, secure) = (open?, secure.transpose()?.unwrap_or_default());
    for (s, o) in secure.iter().zip(&open) {
        println!(
            "  {:>4.0} Hz  secured {:>4}/{} answered p50 {:.3} ms  p99 {:.3} ms   open p50 {:.3} ms  p99 {:.3} ms   secured / open: p50 {:.2}x  p99 {:.2}x",
            s.rate,
            s.answered,
            s.frames,
            s.p50,
            s.p99,
            o.p50,
            o.p99,
            s.p50 / o.p50,
            s.p99 / o.p99
        );
    }
    Ok(())
}

#[cfg(not(feature = "security"))]
fn secured(_: &GraphBenchArgs) -> Result<()> {
    anyhow::bail!("--secure: this build has no DDS Security (cargo feature `security`)")
}

/// The exchange with `oil bench graph-peer` as the controller, both sides secured as `security` says.
#[cfg_attr(not(feature = "security"), allow(dead_code))] // only `--secure` uses it
fn measure_across(a: &GraphBenchArgs, security: &SecurityEnv) -> Result<Vec<RateResult>> {
    use std::process::{Command, Stdio};
    let mut cmd = Command::new(std::env::current_exe().context("finding the oil binary")?);
    cmd.args(["--log", "error,rustdds=off", "bench", "graph-peer"]).stdout(Stdio::null()).stderr(Stdio::inherit());
    if security.enabled {
        let controller = SecurityEnv { enclave_override: Some(enclave_of("bench_controller")), ..security.clone() };
        cmd.envs(controller.vars());
    } else {
        cmd.env_remove("ROS_SECURITY_ENABLE");
    }
    let mut child = cmd.spawn().context("starting oil bench graph-peer")?;
    // rustdds 0.15 loses the endpoint keys of secured participants that discover each other
    // while both start (as `oil launch --secure` staggers its nodes): the camera joins later.
    std::thread::sleep(crate::commands::launch::SECURE_HEAD_START);
    let result = (|| -> Result<Vec<RateResult>> {
        let epoch = std::time::SystemTime::UNIX_EPOCH;
        let now_ns = move || epoch.elapsed().map(|d| d.as_nanos() as i64).unwrap_or(0);
        let mut camera = RosNode::with_security("bench_camera", enclave("bench_camera"), security)?;
        let images = camera.publisher::<Image>("/bench/image_raw", qos::sensor_data())?;
        let commands = camera.subscription::<CarControl>("/bench/cmd", qos::commands())?;
        wait_for_answers(&images, &commands, now_ns)?;
        Ok(rates(a, &images, &commands, now_ns, |_| Vec::new()))
    })();
    crate::commands::launch::interrupt(&child);
    let _ = child.wait();
    result
}

/// `oil bench graph-peer`: the controller of [`measure_across`], until SIGINT
/// (or 30 s without a frame), secured as the process's `ROS_SECURITY_*` say.
pub fn peer() -> Result<()> {
    let mut node = RosNode::new("bench_controller", RosArgs::default())?;
    let mut sub = node.subscription::<Image>("/bench/image_raw", qos::sensor_data())?;
    let publisher = node.publisher::<CarControl>("/bench/cmd", qos::commands())?;
    let mut exec = Executor::new(Some(DISCOVERY_TIMEOUT))?;
    exec.watch(&mut sub)?;
    let mut unreadable = 0;
    while let Ok(Wake::Ready) = exec.wait(None) {
        drain(
            || sub.take(),
            |(img, _)| {
                let _ = publisher.publish(CarControl { header: Header::new(img.header.stamp, "base_link"), throttle: 0.5, steering: 0.0 });
            },
            &mut unreadable,
        );
    }
    Ok(())
}

/// Sends a frame every 100 ms until one is answered (discovery and, secured, the
/// authentication handshakes), for up to [`DISCOVERY_TIMEOUT`].
#[cfg_attr(not(feature = "security"), allow(dead_code))] // only `--secure` uses it
fn wait_for_answers(
    images: &oil_ros::Publisher<Image>,
    commands: &oil_ros::Subscription<CarControl>,
    now_ns: impl Fn() -> i64 + Copy,
) -> Result<()> {
    let discovery = Instant::now();
    while send_frames(images, commands, 10.0, 1, now_ns).is_empty() {
        if discovery.elapsed() > DISCOVERY_TIMEOUT {
            anyhow::bail!("no frame answered within {DISCOVERY_TIMEOUT:?}: the two participants did not match");
        }
    }
    println!("    (first frame answered {:.2} s after the camera started)", discovery.elapsed().as_secs_f64());
    Ok(())
}

/// A warm-up second, then every rate of `a`; `hop(k)` gives the first hops measured meanwhile.
fn rates(
    a: &GraphBenchArgs,
    images: &oil_ros::Publisher<Image>,
    commands: &oil_ros::Subscription<CarControl>,
    now_ns: impl Fn() -> i64 + Copy,
    mut hop: impl FnMut(bool) -> Vec<f64>,
) -> Vec<RateResult> {
    let mut out = Vec::new();
    for (k, rate) in std::iter::once(30.0).chain(a.rates.iter().copied()).enumerate() {
        let warmup = k == 0;
        let frames = if warmup { rate as usize } else { (a.seconds * rate) as usize };
        hop(true);
        let mut total = send_frames(images, commands, rate, frames, now_ns);
        if warmup {
            continue;
        }
        let mut hop1 = hop(false);
        out.push(RateResult {
            rate,
            frames,
            answered: total.len(),
            p50: percentile(&mut total, 0.5),
            p99: percentile(&mut total, 0.99),
            hop_p50: percentile(&mut hop1, 0.5),
            hop_p99: percentile(&mut hop1, 0.99),
        });
    }
    out
}

/// Both nodes up in this process (open: rustdds 0.15 cannot match two secured
/// participants of one process), then every rate of `a`.
fn measure(a: &GraphBenchArgs) -> Result<Vec<RateResult>> {
    let epoch = Instant::now();
    let now_ns = move || epoch.elapsed().as_nanos() as i64;
    let mut camera = RosNode::new("bench_camera", RosArgs::default())?;
    let images = camera.publisher::<Image>("/bench/image_raw", qos::sensor_data())?;
    let commands = camera.subscription::<CarControl>("/bench/cmd", qos::commands())?;
    let stop = Arc::new(AtomicBool::new(false));
    let first_hop = Arc::new(Mutex::new(Vec::<f64>::new()));
    let controller = spawn_controller(Arc::clone(&stop), Arc::clone(&first_hop), now_ns)?;
    // Discovery, then a warm-up second that is not counted.
    std::thread::sleep(Duration::from_millis(1500));
    let out = rates(a, &images, &commands, now_ns, |clear| match first_hop.lock() {
        Ok(mut v) if clear => {
            v.clear();
            Vec::new()
        }
        Ok(v) => v.clone(),
        Err(_) => Vec::new(),
    });
    stop.store(true, Ordering::Relaxed);
    let _ = controller.join();
    Ok(out)
}

/// `--ros-args --enclave /oil/<node>` (used only when security is on).
#[cfg_attr(not(feature = "security"), allow(dead_code))] // only `--secure` uses it
fn enclave(node: &str) -> RosArgs {
    RosArgs { enclave: Some(enclave_of(node)), ..RosArgs::default() }
}

/// The controller node on its own thread: waits in the executor as every
/// node does, woken by the image, records the first hop and answers with a
/// command carrying the image's stamp; returns its node when `stop` is set.
fn spawn_controller(
    stop: Arc<AtomicBool>,
    first_hop: Arc<Mutex<Vec<f64>>>,
    now_ns: impl Fn() -> i64 + Send + 'static,
) -> Result<std::thread::JoinHandle<RosNode>> {
    let mut node = RosNode::new("bench_controller", RosArgs::default())?;
    let mut sub = node.subscription::<Image>("/bench/image_raw", qos::sensor_data())?;
    let publisher = node.publisher::<CarControl>("/bench/cmd", qos::commands())?;
    let mut exec = Executor::without_signals(None)?;
    exec.watch(&mut sub)?;
    Ok(std::thread::spawn(move || {
        let mut unreadable = 0;
        while !stop.load(Ordering::Relaxed) {
            if exec.wait(Some(Instant::now() + Duration::from_millis(50))).is_err() {
                break;
            }
            drain(
                || sub.take(),
                |(img, _)| {
                    let stamp = img.header.stamp;
                    if let Ok(mut v) = first_hop.lock() {
                        v.push((now_ns() - stamp.as_nanos()) as f64 * 1e-6);
                    }
                    let _ = publisher.publish(CarControl { header: Header::new(stamp, "base_link"), throttle: 0.5, steering: 0.0 });
                },
                &mut unreadable,
            );
        }
        node
    }))
}

/// Publishes `frames` 320x180 images at `rate`; returns each answered
/// command's image -> command time, ms.
fn send_frames(
    images: &oil_ros::Publisher<Image>,
    commands: &oil_ros::Subscription<CarControl>,
    rate: f64,
    frames: usize,
    now_ns: impl Fn() -> i64,
) -> Vec<f64> {
    let pixels = vec![128u8; 320 * 180 * 3];
    let period = Duration::from_secs_f64(1.0 / rate.max(1.0));
    let mut total = Vec::with_capacity(frames);
    let mut next = Instant::now();
    for _ in 0..frames {
        let stamp = Time::from_nanos(now_ns());
        let _ = images.publish(Image::rgb8(Header::new(stamp, "camera"), 320, 180, pixels.clone()));
        next += period;
        while Instant::now() < next {
            while let Ok(Some((c, _))) = commands.take() {
                total.push((now_ns() - c.header.stamp.as_nanos()) as f64 * 1e-6);
            }
            std::thread::sleep(Duration::from_micros(50));
        }
    }
    total
}
