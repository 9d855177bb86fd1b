//! `oil bench graph`: DDS latency on this machine, in one process with two
//! participants on loopback. A "camera" node publishes 320x180 rgb8 images
//! (best effort, depth 5) at each rate; a "controller" node answers each one
//! with a CarControl carrying the image's stamp (reliable); the camera side
//! measures image publish -> command received, and the controller side the
//! first hop (publish -> image received). Percentiles over all frames.

use anyhow::Result;
use clap::Args;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::oil_msgs::CarControl;
use oil_msgs::sensor_msgs::Image;
use oil_msgs::std_msgs::Header;
use oil_ros::{qos, DdsEnv, RosArgs, RosNode};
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
    let epoch = Instant::now();
    let now_ns = move || epoch.elapsed().as_nanos() as i64;
    let mut camera = RosNode::new("bench_camera", RosArgs::default())?;
    let images = camera.publisher::<Image>("/bench/image_raw", qos::sensor_data())?;
    let commands = camera.subscription::<CarControl>("/bench/cmd", qos::commands())?;
    let stop = Arc::new(AtomicBool::new(false));
    let first_hop = Arc::new(Mutex::new(Vec::<f64>::new()));
    let controller = {
        let (stop, first_hop) = (stop.clone(), first_hop.clone());
        let mut node = RosNode::new("bench_controller", RosArgs::default())?;
        let sub = node.subscription::<Image>("/bench/image_raw", qos::sensor_data())?;
        let publisher = node.publisher::<CarControl>("/bench/cmd", qos::commands())?;
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                match sub.take() {
                    Ok(Some((img, _))) => {
                        let stamp = img.header.stamp;
                        if let Ok(mut v) = first_hop.lock() {
                            v.push((now_ns() - stamp.as_nanos()) as f64 * 1e-6);
                        }
                        let _ = publisher.publish(CarControl { header: Header::new(stamp, "base_link"), throttle: 0.5, steering: 0.0 });
                    }
                    _ => std::thread::sleep(Duration::from_micros(20)),
                }
            }
            node
        })
    };
    // Discovery, then a warm-up second that is not counted.
    let pixels = vec![128u8; 320 * 180 * 3];
    std::thread::sleep(Duration::from_millis(1500));
    for (k, rate) in std::iter::once(30.0).chain(a.rates.iter().copied()).enumerate() {
        let warmup = k == 0;
        let period = Duration::from_secs_f64(1.0 / rate.max(1.0));
        let frames = if warmup { rate as usize } else { (a.seconds * rate) as usize };
        if let Ok(mut v) = first_hop.lock() {
            v.clear();
        }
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
        if warmup {
            continue;
        }
        let mut hop1 = first_hop.lock().map(|v| v.clone()).unwrap_or_default();
        let n = total.len();
        let (p50, p99) = (percentile(&mut total, 0.5), percentile(&mut total, 0.99));
        let (h50, h99) = (percentile(&mut hop1, 0.5), percentile(&mut hop1, 0.99));
        println!(
            "  {rate:>4.0} Hz  {n:>4}/{frames} answered  image -> command p50 {p50:.3} ms  p99 {p99:.3} ms   (image hop p50 {h50:.3} ms  p99 {h99:.3} ms; command hop p50 {:.3} ms)",
            p50 - h50
        );
    }
    stop.store(true, Ordering::Relaxed);
    let _ = controller.join();
    Ok(())
}
