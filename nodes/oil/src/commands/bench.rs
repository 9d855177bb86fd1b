//! `oil bench sim`: simulator throughput, each figure next to a baseline
//! measured in the same run (physics alone, or the sequential rollouts).

use crate::setup::{load_tracks, VehicleArgs};
use anyhow::Result;
use clap::{Args, Subcommand};
use oil_core::{Command, VehicleKind};
use oil_sim::render::{RgbImage, SceneRenderer};
use oil_sim::rollout::{parallel_rollouts, sequential_rollouts};
use oil_sim::Simulator;
use std::hint::black_box;
use std::time::Instant;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Physics steps/s with and without the camera; 6 policies x 300 steps from one snapshot.
    Sim(SimBenchArgs),
}

#[derive(Args)]
pub struct SimBenchArgs {
    /// Physics steps per measurement.
    #[arg(long, default_value_t = 200_000)]
    steps: usize,
    /// Camera frames per measurement.
    #[arg(long, default_value_t = 2_000)]
    frames: usize,
    /// Repetitions of the rollout measurement.
    #[arg(long, default_value_t = 50)]
    rollout_reps: usize,
}

fn rate(n: usize, secs: f64) -> f64 {
    n as f64 / secs.max(1e-9)
}

pub fn run(cmd: BenchCommand) -> Result<()> {
    let BenchCommand::Sim(a) = cmd;
    println!("oil bench sim — {} rayon threads, one core per single-threaded figure", rayon::current_num_threads());
    for vehicle in VehicleKind::ALL {
        let setup = VehicleArgs { vehicle, params: None, overrides: Vec::new() }.setup()?;
        let track = load_tracks(vehicle, &[], crate::defaults::Split::Test)?.remove(0);
        let mut teacher = setup.teacher(3)?;
        let start = Simulator::new(&track, setup.sim.clone());

        // Physics alone, under the teacher's commands recorded once.
        let mut sim = start.clone();
        let mut cmds: Vec<Command> = Vec::with_capacity(4096);
        for _ in 0..4096 {
            let c = teacher.act(&sim.observe(), sim.dt());
            cmds.push(c);
            sim.step(c);
            if sim.is_terminal() {
                sim = start.clone();
            }
        }
        let mut sim = start.clone();
        let t = Instant::now();
        for i in 0..a.steps {
            black_box(sim.step(cmds[i % cmds.len()]));
            if sim.is_terminal() {
                sim.place_at(sim.track_position().progress);
            }
        }
        let physics = rate(a.steps, t.elapsed().as_secs_f64());

        // Closed loop: observe + teacher + step.
        let mut sim = start.clone();
        teacher.reset();
        let t = Instant::now();
        for _ in 0..a.steps {
            let obs = sim.observe();
            let c = teacher.act(&obs, sim.dt());
            black_box(sim.step(c));
            if sim.is_terminal() {
                sim.place_at(sim.track_position().progress);
            }
        }
        let closed = rate(a.steps, t.elapsed().as_secs_f64());

        // With the camera: one frame per step.
        let renderer = SceneRenderer::for_simulator(&start, setup.sim.camera.clone());
        let mut img = RgbImage::new(setup.sim.camera.width, setup.sim.camera.height);
        let mut sim = start.clone();
        teacher.reset();
        let t = Instant::now();
        for _ in 0..a.frames {
            renderer.render_into(&sim, &mut img);
            black_box(&img);
            let c = teacher.act(&sim.observe(), sim.dt());
            sim.step(c);
            if sim.is_terminal() {
                sim.place_at(sim.track_position().progress);
            }
        }
        let with_camera = rate(a.frames, t.elapsed().as_secs_f64());
        let t = Instant::now();
        for _ in 0..a.frames {
            renderer.render_into(&sim, &mut img);
            black_box(&img);
        }
        let frames = rate(a.frames, t.elapsed().as_secs_f64());

        // 6 policies x 300 steps from one snapshot.
        let mut policies = setup.teachers()?;
        policies.push(setup.teacher(1)?);
        let steps = 300;
        let mut snap = start.clone();
        for _ in 0..120 {
            let c = teacher.act(&snap.observe(), snap.dt());
            snap.step(c);
        }
        let t = Instant::now();
        for _ in 0..a.rollout_reps {
            black_box(sequential_rollouts(&snap, &mut policies, steps, false));
        }
        let seq = t.elapsed().as_secs_f64() / a.rollout_reps as f64;
        let t = Instant::now();
        for _ in 0..a.rollout_reps {
            black_box(parallel_rollouts(&snap, &mut policies, steps, false));
        }
        let par = t.elapsed().as_secs_f64() / a.rollout_reps as f64;
        let cam = &setup.sim.camera;
        println!("\n{vehicle}:");
        println!("  physics step only          {physics:>12.0} steps/s");
        println!("  observe + teacher + step   {closed:>12.0} steps/s   ({:.2}x physics)", closed / physics);
        println!(
            "  + camera {}x{}            {with_camera:>12.0} steps/s   ({:.3}x physics)",
            cam.width,
            cam.height,
            with_camera / physics
        );
        println!("  camera frames alone        {frames:>12.0} frames/s");
        println!("  6 x {steps} rollouts sequential {:>9.2} ms", seq * 1e3);
        println!("  6 x {steps} rollouts parallel   {:>9.2} ms   ({:.2}x speed-up)", par * 1e3, seq / par);
    }
    Ok(())
}
