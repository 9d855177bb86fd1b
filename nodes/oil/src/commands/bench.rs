//! `oil bench sim|train|race`: simulator throughput, each figure next to a
//! baseline measured in the same run (physics alone, or the sequential
//! rollouts); OIL's and DDPG's training rates; steps until OIL beats the
//! teachers ([`super::bench_race`]).

use crate::setup::{load_tracks, VehicleArgs};
use anyhow::Result;
use clap::{Args, Subcommand};
use oil_core::{BoxedPolicy, Command, VehicleKind};
use oil_sim::render::{Kernels, RgbImage, SceneRenderer};
use oil_sim::rollout::{parallel_rollouts, sequential_rollouts};
use oil_sim::Simulator;
use std::hint::black_box;
use std::time::Instant;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Physics steps/s with and without the camera; 6 policies x 300 steps from one snapshot.
    Sim(SimBenchArgs),
    /// OIL's phases: observe and rehearse environment steps/s, Adam updates/s; DDPG updates/s.
    Train(TrainBenchArgs),
    /// Environment steps and wall time until OIL (all teachers) first beats each teacher on the test tracks.
    Race(super::bench_race::RaceBenchArgs),
    /// DDS latency: 320x180 image publish -> command received, p50/p99 per hop, at 30 and 60 Hz.
    Graph(super::bench_graph::GraphBenchArgs),
    /// The controller of `oil bench graph --secure`, as a process of its own.
    #[command(hide = true)]
    GraphPeer,
    /// Bag writing MB/s with zstd, lz4 and none; the recorder's CPU share on the live car graph.
    Bag(super::bench_bag::BagBenchArgs),
    /// Perception CNN: training images/s, inference p50/p99 with tract against onnxruntime.
    Perception(super::bench_perception::PerceptionBenchArgs),
    /// Lockstep steps/s over DDS (teacher; camera; camera + perception; OIL) against the same loops in process.
    Lockstep(super::bench_lockstep::LockstepBenchArgs),
    /// OIL's rollouts on 1, 2, ... rollout worker processes (simulated hosts) against in process: rollouts/s, bytes, overhead.
    Rollouts(super::bench_rollouts::RolloutsBenchArgs),
    /// The supervisor's side of `oil bench rollouts`, as a process of its own.
    #[command(hide = true)]
    RolloutsDriver(super::bench_rollouts::RolloutsDriverArgs),
    /// The realtime graph on a lossy link (network namespace, root): control cycles answered, watchdog stops, lap score per loss level.
    Loss(super::bench_loss::LossBenchArgs),
}

#[derive(Args)]
pub struct TrainBenchArgs {
    /// Observe phases to time per vehicle.
    #[arg(long, default_value_t = 40)]
    phases: usize,
    /// Adam updates to time per vehicle.
    #[arg(long, default_value_t = 2000)]
    updates: usize,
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
    let a = match cmd {
        BenchCommand::Sim(a) => a,
        BenchCommand::Train(t) => return run_train(t),
        BenchCommand::Race(r) => return super::bench_race::run(r),
        BenchCommand::Graph(g) => return super::bench_graph::run(g),
        BenchCommand::GraphPeer => return super::bench_graph::peer(),
        BenchCommand::Bag(b) => return super::bench_bag::run(b),
        BenchCommand::Perception(p) => return super::bench_perception::run(p),
        BenchCommand::Lockstep(l) => return super::bench_lockstep::run(l),
        BenchCommand::Loss(l) => return super::bench_loss::run(l),
        BenchCommand::Rollouts(r) => return super::bench_rollouts::run(r),
        BenchCommand::RolloutsDriver(d) => return super::bench_rollouts::driver(d),
    };
    sim_bench(a)
}

/// `oil bench sim`: per vehicle, physics alone, the closed loop, the camera and rollouts from one snapshot.
fn sim_bench(a: SimBenchArgs) -> Result<()> {
    println!("oil bench sim — {} rayon threads, one core per single-threaded figure", rayon::current_num_threads());
    for vehicle in VehicleKind::ALL {
        let setup = VehicleArgs { vehicle, params: None, overrides: Vec::new() }.setup()?;
        let track = load_tracks(vehicle, &[], oil_nodes::tracks::Split::Test)?.remove(0);
        let mut teacher = setup.teacher(3)?;
        let start = Simulator::new(&track, setup.sim.clone());
        let physics = physics_rate(&start, &mut teacher, a.steps);
        teacher.reset();
        let closed = rate(a.steps, drive(&mut start.clone(), &mut teacher, a.steps, None));
        // With the camera: one frame per step, then frames alone.
        let renderer = SceneRenderer::for_simulator(&start, setup.sim.camera.clone());
        let mut img = RgbImage::new(setup.sim.camera.width, setup.sim.camera.height);
        let mut sim = start.clone();
        teacher.reset();
        let with_camera = rate(a.frames, drive(&mut sim, &mut teacher, a.frames, Some((&renderer, &mut img))));
        // Frames alone, from 200 places along the teacher's drive (gates
        // near and far, straights and turns): the portable kernels, then the
        // CPU's best (the same images: tested), then those on every core,
        // in bands of rows (eight a core, since sky rows cost less).
        let mut places = Vec::with_capacity(200);
        let mut along = start.clone();
        teacher.reset();
        for _ in 0..200 {
            drive(&mut along, &mut teacher, 10, None);
            places.push(along.clone());
        }
        let best = Kernels::detect();
        let frames_at = |renderer: &SceneRenderer, bands: usize, img: &mut RgbImage| {
            let t = Instant::now();
            for k in 0..a.frames {
                renderer.render_into_parallel(&places[k % places.len()], img, bands);
                black_box(&*img);
            }
            rate(a.frames, t.elapsed().as_secs_f64())
        };
        let portable = frames_at(&renderer.clone().with_kernels(Kernels::Portable), 1, &mut img);
        let frames = frames_at(&renderer, 1, &mut img);
        let cores = rayon::current_num_threads();
        let frames_all = frames_at(&renderer, 8 * cores, &mut img);
        let mut policies = setup.teachers()?;
        policies.push(setup.teacher(1)?);
        let (steps, seq, par) = rollout_times(&start, &mut teacher, &mut policies, a.rollout_reps);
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
        println!("  camera frames, portable    {portable:>12.0} frames/s on one core");
        println!("  camera frames, {:<11} {frames:>12.0} frames/s on one core   ({:.2}x portable)", best.name(), frames / portable);
        println!("  camera frames, {cores} cores     {frames_all:>12.0} frames/s   ({:.2}x one core)", frames_all / frames);
        println!("  6 x {steps} rollouts sequential {:>9.2} ms", seq * 1e3);
        println!("  6 x {steps} rollouts parallel   {:>9.2} ms   ({:.2}x speed-up)", par * 1e3, seq / par);
    }
    Ok(())
}

/// Physics alone: steps/s under the teacher's commands, recorded once beforehand.
fn physics_rate(start: &Simulator, teacher: &mut BoxedPolicy, steps: usize) -> f64 {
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
    for i in 0..steps {
        black_box(sim.step(cmds[i % cmds.len()]));
        if sim.is_terminal() {
            sim.place_at(sim.track_position().progress);
        }
    }
    rate(steps, t.elapsed().as_secs_f64())
}

/// Seconds for `steps` of observe + teacher + step (a camera frame first, when given).
fn drive(sim: &mut Simulator, teacher: &mut BoxedPolicy, steps: usize, mut camera: Option<(&SceneRenderer, &mut RgbImage)>) -> f64 {
    let t = Instant::now();
    for _ in 0..steps {
        if let Some((renderer, img)) = camera.as_mut() {
            renderer.render_into(sim, img);
            black_box(&*img);
        }
        let c = teacher.act(&sim.observe(), sim.dt());
        black_box(sim.step(c));
        if sim.is_terminal() {
            sim.place_at(sim.track_position().progress);
        }
    }
    t.elapsed().as_secs_f64()
}

/// 6 policies x 300 steps from one snapshot (120 steps of `teacher` in):
/// (steps, seconds sequential, seconds parallel), each the mean of `reps`.
fn rollout_times(start: &Simulator, teacher: &mut BoxedPolicy, policies: &mut [BoxedPolicy], reps: usize) -> (usize, f64, f64) {
    let steps = 300;
    let mut snap = start.clone();
    for _ in 0..120 {
        let c = teacher.act(&snap.observe(), snap.dt());
        snap.step(c);
    }
    let t = Instant::now();
    for _ in 0..reps {
        black_box(sequential_rollouts(&snap, policies, steps, false));
    }
    let seq = t.elapsed().as_secs_f64() / reps as f64;
    let t = Instant::now();
    for _ in 0..reps {
        black_box(parallel_rollouts(&snap, policies, steps, false));
    }
    (steps, seq, t.elapsed().as_secs_f64() / reps as f64)
}

fn run_train(a: TrainBenchArgs) -> Result<()> {
    use oil_train::{observe, shadow_labels, Learner};
    println!("oil bench train — {} rayon threads", rayon::current_num_threads());
    for vehicle in VehicleKind::ALL {
        let setup = VehicleArgs { vehicle, params: None, overrides: Vec::new() }.setup()?;
        let cfg = super::train::run_config(&setup)?;
        let track = load_tracks(vehicle, &[], oil_nodes::tracks::Split::Train)?.remove(0);
        let mut teachers = setup.teachers()?;
        let mut learner = Learner::new(vehicle, cfg.train.clone());
        let start = Simulator::new(&track, setup.sim.clone());
        let lap = start.lap_length() as f64;
        let n = cfg.oil.rollout_steps;
        // Observe: every teacher and the learner from states spread over the lap.
        let (mut steps, t) = (0u64, Instant::now());
        let mut last = None;
        for k in 0..a.phases {
            let mut s1 = start.clone();
            s1.place_at(lap * k as f64 / a.phases as f64);
            let o = observe(&s1, &mut teachers, &learner.policy(), n, &cfg.reward);
            steps += o.steps;
            last = Some((s1, o));
        }
        let observe_rate = rate(steps as usize, t.elapsed().as_secs_f64());
        // Rehearse: the learner's rollout from s1 plus t*'s shadow labels.
        let Some((s1, o)) = last else { continue };
        let (mut steps, t) = (0u64, Instant::now());
        let mut r_last = o.learner_rollout.clone();
        for _ in 0..a.phases {
            let mut p = learner.policy();
            let (r, _) = oil_sim::rollout::rollout(&s1, &mut p, n, true);
            let mut teacher = teachers[o.best].boxed_clone();
            shadow_labels(teacher.as_mut(), &r.observations, s1.dt(), &mut learner);
            steps += r.stats.steps as u64;
            r_last = r;
        }
        let rehearse_rate = rate(steps as usize, t.elapsed().as_secs_f64());
        let t = Instant::now();
        learner.train(a.updates);
        let update_rate = rate(a.updates, t.elapsed().as_secs_f64());
        println!("\n{vehicle} (N = {n}, {} teachers, batch {}):", teachers.len(), cfg.train.batch_size);
        println!("  observe  (parallel rollouts)   {observe_rate:>10.0} env steps/s");
        println!("  rehearse (rollout + labels)    {rehearse_rate:>10.0} env steps/s   ({:.2}x observe)", rehearse_rate / observe_rate);
        println!(
            "  Adam updates                   {update_rate:>10.0} updates/s   ({:.0} env steps of observe per update)",
            observe_rate / update_rate
        );
        let ddpg_rate = ddpg_update_rate(vehicle, &cfg, &r_last.observations, a.updates);
        println!("  DDPG updates (actor + critic)  {ddpg_rate:>10.0} updates/s   ({:.2}x Adam updates)", ddpg_rate / update_rate);
    }
    Ok(())
}

/// DDPG updates/s: one critic and one actor step per update, targets outside
/// the graph, on a replay buffer of `observations`.
fn ddpg_update_rate(vehicle: VehicleKind, cfg: &oil_train::RunConfig, observations: &[oil_core::Observation], updates: usize) -> f64 {
    let space = oil_learn::ActionSpace::for_vehicle(vehicle, &cfg.ddpg);
    let inputs = oil_learn::feature_len(vehicle);
    let mut ddpg = oil_learn::DdpgTrainer::new(inputs, space.clone(), cfg.ddpg.clone(), 0);
    let mut buffer = oil_learn::ReplayBuffer::new(inputs, space.len(), 10_000);
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
    for r in observations {
        let f = oil_learn::features(vehicle, r);
        buffer.push(&f, &ddpg.act(&f), 0.5, &f, false);
    }
    let t = Instant::now();
    for _ in 0..updates {
        ddpg.update(&buffer.sample(cfg.ddpg.batch_size, &mut rng));
    }
    rate(updates, t.elapsed().as_secs_f64())
}
