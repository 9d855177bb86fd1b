//! `oil bench bag`: what recording costs. (1) Writing camera images into a
//! bag with zstd, lz4 and no compression, in MB/s of image data, against
//! plain file writes of the same bytes measured in the same run. (2) The
//! recorder's share of one core while it records the whole car graph —
//! simulator in real time with the camera, five teachers — at `--rate-hz`.

use super::launch::interrupt;
use crate::setup::{load_tracks, VehicleArgs};
use anyhow::{Context, Result};
use clap::Args;
use oil_bag::{BagInfo, BagOptions, BagWriter, Compression, QosDescription};
use oil_core::VehicleKind;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::sensor_msgs::Image;
use oil_msgs::std_msgs::Header;
use oil_sim::render::SceneRenderer;
use oil_sim::Simulator;
use std::io::Write;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct BagBenchArgs {
    /// Camera frames written per compression.
    #[arg(long, default_value_t = 600)]
    frames: usize,
    /// Seconds of recording the live graph (0: skip that part).
    #[arg(long, default_value_t = 20.0)]
    graph_seconds: f64,
    /// Simulator rate while the graph is recorded, Hz.
    #[arg(long, default_value_t = 60.0)]
    rate_hz: f64,
}

/// Frames of a teacher's drive, as the simulator node renders them.
fn frames(n: usize) -> Result<Vec<Image>> {
    let setup = VehicleArgs { vehicle: VehicleKind::Car, params: None, overrides: Vec::new() }.setup()?;
    let track = load_tracks(VehicleKind::Car, &[], oil_nodes::tracks::Split::Test)?.remove(0);
    let mut sim = Simulator::new(&track, setup.sim.clone());
    let renderer = SceneRenderer::for_simulator(&sim, setup.sim.camera.clone());
    let mut teacher = setup.teacher(1)?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let f = renderer.render(&sim);
        out.push(Image::rgb8(Header::new(Time::from_secs_f64(sim.time()), "camera"), f.width, f.height, f.data));
        let obs = sim.observe();
        sim.step(teacher.act(&obs, sim.dt()));
    }
    Ok(out)
}

fn throughput(images: &[Image]) -> Result<()> {
    let dir = std::env::temp_dir().join(format!("oil-bench-bag-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let encoded: Vec<Vec<u8>> = images.iter().map(oil_msgs::encode).collect::<Result<_, _>>()?;
    let bytes: usize = encoded.iter().map(Vec::len).sum();
    let mb = bytes as f64 / 1e6;
    // Baseline: the same bytes written to a file with no bag around them.
    let start = Instant::now();
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("raw.bin"))?);
        for e in &encoded {
            f.write_all(e)?;
        }
        f.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?.sync_all()?;
    }
    let raw = start.elapsed().as_secs_f64();
    println!("{} frames of {}x{} rgb8, {mb:.1} MB of CDR", images.len(), images[0].width, images[0].height);
    println!("  {:<10} {:>9.1} MB/s  (baseline: plain file write)", "raw write", mb / raw);
    for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
        let path = dir.join(format!("bench_{}.mcap", compression.mcap_name()));
        let start = Instant::now();
        let mut w = BagWriter::create(&path, &BagOptions { compression, ..BagOptions::default() })?;
        let ch = w.add_topic::<Image>(oil_msgs::topics::CAMERA_IMAGE.name, &QosDescription::of(oil_msgs::topics::CAMERA_IMAGE.qos))?;
        for (i, e) in encoded.iter().enumerate() {
            let t = i as u64 * 16_666_667;
            w.write_cdr(ch, e, t, t)?;
        }
        w.finish()?;
        std::fs::File::open(&path)?.sync_all()?;
        let s = start.elapsed().as_secs_f64();
        let size = std::fs::metadata(&path)?.len() as f64 / 1e6;
        let name = if compression == Compression::None { "none" } else { compression.mcap_name() };
        println!(
            "  {name:<10} {:>9.1} MB/s  {:>5.2}x raw write time, file {size:.1} MB ({:.0}% of the data), {:.0} frames/s",
            mb / s,
            s / raw,
            100.0 * size / mb,
            images.len() as f64 / s
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

/// utime + stime of a process, seconds (Linux /proc).
fn cpu_seconds(pid: u32) -> Result<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).with_context(|| format!("reading /proc/{pid}/stat"))?;
    // Fields after the command name in parentheses; utime and stime are the 14th and 15th.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).context("unexpected /proc stat format")?;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 =
        f.get(11).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0) + f.get(12).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // SAFETY: sysconf has no memory effects.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    Ok(ticks / hz.max(1.0))
}

fn graph_share(a: &BagBenchArgs) -> Result<()> {
    let exe = std::env::current_exe()?;
    let domain = (150 + std::process::id() % 50).to_string();
    let bag = std::env::temp_dir().join(format!("oil-bench-graph-{}.mcap", std::process::id()));
    let spawn = |args: Vec<String>| -> Result<Child> {
        Ok(Command::new(&exe)
            .args(&args)
            .env("ROS_DOMAIN_ID", &domain)
            .env("ROS_LOCALHOST_ONLY", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()?)
    };
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let recorder = spawn(s(&["bag", "record", "-o", &bag.display().to_string()]))?;
    std::thread::sleep(Duration::from_millis(1500));
    let mut nodes = Vec::new();
    for k in 1..=5 {
        let mut args = s(&["node", "teacher_pid", "--ros-args", "-p", &format!("teacher_id:={k}")]);
        if k == 1 {
            args.extend(s(&["-r", "/teacher_1/cmd:=/cmd"]));
        }
        nodes.push(spawn(args)?);
    }
    let rate = format!("rate_hz:={}", a.rate_hz);
    nodes.push(spawn(s(&["node", "simulator", "--ros-args", "-p", "mode:=realtime", "-p", "camera:=true", "-p", &rate]))?);
    std::thread::sleep(Duration::from_secs(3));
    let (c0, t0) = (cpu_seconds(recorder.id())?, Instant::now());
    std::thread::sleep(Duration::from_secs_f64(a.graph_seconds));
    let (c1, dt) = (cpu_seconds(recorder.id())?, t0.elapsed().as_secs_f64());
    let sim_cpu: f64 = nodes.last().map(|n| cpu_seconds(n.id())).transpose()?.unwrap_or(0.0);
    for n in &nodes {
        interrupt(n);
    }
    for mut n in nodes {
        n.wait().ok();
    }
    interrupt(&recorder);
    let out = recorder.wait_with_output()?;
    anyhow::ensure!(out.status.success(), "the recorder failed");
    let info = BagInfo::read(&bag)?;
    let size = std::fs::metadata(&bag)?.len() as f64 / 1e6;
    println!(
        "recording the car graph at {} Hz with the camera (zstd): recorder {:.1}% of one core over {dt:.0} s; {} messages, {:.0} messages/s, file {size:.1} MB; the simulator itself used {sim_cpu:.1} s of CPU in all",
        a.rate_hz,
        100.0 * (c1 - c0) / dt,
        info.messages,
        info.messages as f64 / info.duration_s().max(1e-9),
    );
    for t in &info.topics {
        println!("  {:<22} {:>7} messages", t.topic, t.count);
    }
    std::fs::remove_file(&bag).ok();
    Ok(())
}

pub fn run(a: BagBenchArgs) -> Result<()> {
    println!("oil bench bag");
    throughput(&frames(a.frames.max(1))?)?;
    if a.graph_seconds > 0.0 {
        graph_share(&a)?;
    }
    Ok(())
}
