//! Snapshot and restore: a restored simulator replays bit for bit, on the same
//! thread, on another thread and after a serde round trip; rollouts from one
//! snapshot are identical whether run in parallel or one after another.

use oil_core::{BoxedPolicy, CarCommand, Command, Observation, Policy, UavCommand, VehicleKind};
use oil_sim::rollout::{parallel_rollouts, rollout, sequential_rollouts};
use oil_sim::track::generate;
use oil_sim::{SimConfig, SimState, Simulator, Track};

/// A deterministic scripted policy: a waypoint follower with a fixed gain.
#[derive(Clone)]
struct Follower {
    vehicle: VehicleKind,
    gain: f32,
    name: String,
}

impl Policy for Follower {
    fn name(&self) -> &str {
        &self.name
    }
    fn vehicle(&self) -> VehicleKind {
        self.vehicle
    }
    fn act(&mut self, obs: &Observation, _dt: f32) -> Command {
        let w = obs.waypoints.0[1];
        let bearing = w.y.atan2(w.x);
        match self.vehicle {
            VehicleKind::Car => Command::Car(CarCommand { throttle: 0.6 - 0.2 * self.gain, steering: self.gain * bearing }),
            VehicleKind::Uav => Command::Uav(UavCommand {
                throttle: 0.4 + 0.2 * obs.waypoints.0[0].z - 0.1 * obs.state.velocity[2],
                aileron: -0.15 * obs.waypoints.0[0].y,
                elevator: 0.25,
                rudder: self.gain * bearing,
            }),
        }
    }
    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}

fn sims() -> Vec<Simulator> {
    vec![
        Simulator::new(&Track::Car(generate::car_track("c", 21).unwrap()), SimConfig::for_vehicle(VehicleKind::Car)),
        Simulator::new(&Track::Uav(generate::uav_track("u", 22).unwrap()), SimConfig::for_vehicle(VehicleKind::Uav)),
    ]
}

/// Every float of the trajectory, as bits.
fn drive(sim: &mut Simulator, steps: usize) -> Vec<u32> {
    let mut p = Follower { vehicle: sim.vehicle(), gain: 1.2, name: "f".into() };
    let mut bits = Vec::new();
    for _ in 0..steps {
        let c = p.act(&sim.observe(), sim.dt());
        let info = sim.step(c);
        bits.extend(sim.position().iter().map(|v| v.to_bits()));
        bits.extend(sim.velocity().iter().map(|v| v.to_bits()));
        bits.push(info.error_m.to_bits());
    }
    bits
}

#[test]
fn restored_run_replays_bit_for_bit_on_any_thread_and_after_serde() {
    for mut sim in sims() {
        drive(&mut sim, 200);
        let snapshot: SimState = sim.state();
        let json = serde_json::to_string(&snapshot).unwrap();
        let reference = drive(&mut sim, 400);
        assert!(reference.len() > 100);

        sim.restore(snapshot.clone()).unwrap();
        assert_eq!(drive(&mut sim, 400), reference, "{} same thread", sim.vehicle());

        let mut moved = sim.clone();
        moved.restore(snapshot).unwrap();
        let other_thread = std::thread::spawn(move || drive(&mut moved, 400)).join().unwrap();
        assert_eq!(other_thread, reference, "{} other thread", sim.vehicle());

        let decoded: SimState = serde_json::from_str(&json).unwrap();
        sim.restore(decoded).unwrap();
        assert_eq!(drive(&mut sim, 400), reference, "{} after serde", sim.vehicle());
    }
}

#[test]
fn parallel_rollouts_equal_sequential_ones() {
    for mut sim in sims() {
        drive(&mut sim, 100);
        let vehicle = sim.vehicle();
        let mut policies: Vec<BoxedPolicy> =
            (0..6).map(|k| Box::new(Follower { vehicle, gain: 0.6 + 0.2 * k as f32, name: format!("f{k}") }) as BoxedPolicy).collect();
        let seq = sequential_rollouts(&sim, &mut policies, 300, true);
        let par = parallel_rollouts(&sim, &mut policies, 300, true);
        assert_eq!(seq, par);
        // Different policies really did different things, and the start is untouched.
        assert_ne!(seq[0].positions, seq[5].positions);
        let (again, _) = rollout(&sim, policies[0].as_mut(), 300, true);
        assert_eq!(again, seq[0]);
    }
}
