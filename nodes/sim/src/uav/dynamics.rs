//! The UAV's rigid body in a rapier3d world with the course's colliders.

use super::UavParams;
use crate::physics::world3::World;
use crate::track::{UavTrack, GATE_BAR_M};
use oil_core::{Orientation, UavCommand};
use rapier3d::glamx::{EulerRot, Quat};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

const GRAVITY: f32 = 9.81;

/// Position and attitude of the UAV.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UavPose {
    /// World position (x, y, z), metres.
    pub position: [f32; 3],
    /// Roll, pitch, yaw.
    pub orientation: Orientation,
}

/// The UAV and its world: ground, gates and poles as fixed colliders, the UAV
/// as a dynamic sphere. Clone and serde give a complete snapshot.
#[derive(Clone, Serialize, Deserialize)]
pub struct UavBody {
    params: UavParams,
    world: World,
    handle: RigidBodyHandle,
    collider: ColliderHandle,
    crashed: bool,
}

fn quat_of(o: &Orientation) -> Quat {
    Quat::from_euler(EulerRot::ZYX, o.yaw, o.pitch, o.roll)
}

impl UavBody {
    /// A UAV at `pose`, at rest, among the colliders of `track`.
    pub fn new(params: UavParams, track: &UavTrack, pose: UavPose, dt: f32) -> UavBody {
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let ground = bodies.insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.5)));
        colliders.insert_with_parent(ColliderBuilder::cuboid(2000.0, 2000.0, 0.5), ground, &mut bodies);
        for gate in &track.gates {
            let q = Quat::from_rotation_z(gate.yaw_deg.to_radians());
            let c = Vector::new(gate.position[0], gate.position[1], gate.position[2]);
            let fixed = bodies.insert(RigidBodyBuilder::fixed().pose(Pose::from_parts(c, q)));
            for (offset, half) in gate_boxes(gate.width_m, gate.height_m, gate.position[2]) {
                colliders.insert_with_parent(
                    ColliderBuilder::cuboid(half[0], half[1], half[2]).translation(Vector::new(offset[0], offset[1], offset[2])),
                    fixed,
                    &mut bodies,
                );
            }
        }
        let [ix, iy, iz] = params.inertia;
        let rb = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(Vector::from(pose.position), quat_of(&pose.orientation)))
            .additional_mass_properties(MassProperties::new(Vector::ZERO, params.mass_kg, Vector::new(ix, iy, iz)))
            .can_sleep(false)
            .ccd_enabled(true)
            .build();
        let handle = bodies.insert(rb);
        let collider = colliders.insert_with_parent(ColliderBuilder::ball(params.radius_m).density(0.0), handle, &mut bodies);
        UavBody { params, world: World::new(dt, bodies, colliders), handle, collider, crashed: false }
    }

    /// The parameters this UAV was built with.
    pub fn params(&self) -> &UavParams {
        &self.params
    }

    fn body(&self) -> &RigidBody {
        &self.world.bodies[self.handle]
    }

    fn rotation(&self) -> Quat {
        *self.body().rotation()
    }

    /// Position and attitude.
    pub fn pose(&self) -> UavPose {
        let t = self.body().translation();
        let (yaw, pitch, roll) = self.rotation().to_euler(EulerRot::ZYX);
        UavPose { position: [t.x, t.y, t.z], orientation: Orientation { roll, pitch, yaw } }
    }

    /// World-frame velocity, m/s.
    pub fn velocity(&self) -> [f32; 3] {
        let v = self.body().linvel();
        [v.x, v.y, v.z]
    }

    /// Velocity in the body frame (forward, left, up), m/s.
    pub fn body_velocity(&self) -> [f32; 3] {
        let v = self.rotation().inverse() * self.body().linvel();
        [v.x, v.y, v.z]
    }

    /// Body angular rates (roll, pitch, yaw rate), rad/s.
    pub fn body_rates(&self) -> [f32; 3] {
        let w = self.rotation().inverse() * self.body().angvel();
        [w.x, w.y, w.z]
    }

    /// True once the UAV has touched the ground, a gate or a pole.
    pub fn crashed(&self) -> bool {
        self.crashed
    }

    /// Puts the UAV at `pose`, level and at rest, and clears the crash.
    pub fn teleport(&mut self, pose: UavPose) {
        let b = &mut self.world.bodies[self.handle];
        b.set_position(Pose::from_parts(Vector::from(pose.position), quat_of(&pose.orientation)), true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
        b.reset_forces(true);
        b.reset_torques(true);
        self.crashed = false;
    }

    /// Advances one step under `cmd` (clamped to range).
    pub fn step(&mut self, cmd: UavCommand) {
        let cmd = cmd.clamped();
        let p = &self.params;
        let q = self.rotation();
        let (_, pitch, roll) = q.to_euler(EulerRot::ZYX);
        let rates = self.body_rates();
        let tilt = p.max_tilt_deg.to_radians();
        let roll_sp = cmd.aileron * tilt;
        let pitch_sp = cmd.elevator * tilt;
        let yaw_rate_sp = cmd.rudder * p.max_yaw_rate_deg_s.to_radians();
        let torque_body = Vector::new(
            p.inertia[0] * (p.attitude_kp * (roll_sp - roll) - p.attitude_kd * rates[0]),
            p.inertia[1] * (p.attitude_kp * (pitch_sp - pitch) - p.attitude_kd * rates[1]),
            p.inertia[2] * p.yaw_rate_kp * (yaw_rate_sp - rates[2]),
        );
        let thrust = cmd.throttle * p.thrust_to_weight * p.mass_kg * GRAVITY;
        let v = self.body().linvel();
        let drag = -v * (p.drag_linear + p.drag_quadratic * v.length());
        let force = q * Vector::new(0.0, 0.0, thrust) + drag;
        let b = &mut self.world.bodies[self.handle];
        b.reset_forces(false);
        b.reset_torques(false);
        b.add_force(force, true);
        b.add_torque(q * torque_body, true);
        self.world.step(Vector::new(0.0, 0.0, -GRAVITY));
        if self.world.narrow_phase.contact_pairs_with(self.collider).any(|pair| pair.has_any_active_contact()) {
            self.crashed = true;
        }
    }
}

/// The boxes of one gate in its own frame (x along the flight direction, y
/// left, z up, origin at the centre of the opening): (centre, half extents)
/// of the left and right posts, top and bottom bars, and the pole to the ground.
pub fn gate_boxes(width: f32, height: f32, center_z: f32) -> Vec<([f32; 3], [f32; 3])> {
    let t = GATE_BAR_M;
    let hw = width * 0.5;
    let hh = height * 0.5;
    let mut boxes = vec![
        ([0.0, hw + t * 0.5, 0.0], [t * 0.5, t * 0.5, hh + t]),
        ([0.0, -(hw + t * 0.5), 0.0], [t * 0.5, t * 0.5, hh + t]),
        ([0.0, 0.0, hh + t * 0.5], [t * 0.5, hw + t, t * 0.5]),
        ([0.0, 0.0, -(hh + t * 0.5)], [t * 0.5, hw + t, t * 0.5]),
    ];
    let pole_top = center_z - hh - t;
    if pole_top > 0.05 {
        boxes.push(([0.0, 0.0, -(hh + t) - pole_top * 0.5], [t * 0.4, t * 0.4, pole_top * 0.5]));
    }
    boxes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::{Gate, UavTrack};

    const DT: f32 = 1.0 / 60.0;

    fn course() -> UavTrack {
        let gates = (0..4)
            .map(|i| {
                let a = i as f32 * std::f32::consts::FRAC_PI_2;
                Gate { position: [40.0 * a.cos(), 40.0 * a.sin(), 3.0], yaw_deg: a.to_degrees() + 90.0, width_m: 2.5, height_m: 2.5 }
            })
            .collect();
        UavTrack::new("square".into(), 0, gates, Vec::new())
    }

    fn at(x: f32, y: f32, z: f32) -> UavPose {
        UavPose { position: [x, y, z], orientation: Orientation::default() }
    }

    #[test]
    fn hovers_at_hover_throttle() {
        let p = UavParams::default();
        let mut uav = UavBody::new(p.clone(), &course(), at(0.0, 0.0, 5.0), DT);
        for _ in 0..120 {
            uav.step(UavCommand { throttle: p.hover_throttle(), ..UavCommand::default() });
        }
        assert!((uav.pose().position[2] - 5.0).abs() < 1e-2, "{:?}", uav.pose());
        assert!(!uav.crashed());
    }

    #[test]
    fn elevator_flies_forward_and_aileron_right() {
        let p = UavParams::default();
        let mut uav = UavBody::new(p.clone(), &course(), at(0.0, 0.0, 5.0), DT);
        for _ in 0..60 {
            uav.step(UavCommand { throttle: 0.5, aileron: 0.3, elevator: 0.5, rudder: 0.0 });
        }
        let v = uav.body_velocity();
        assert!(v[0] > 2.0 && v[1] < -0.5, "{v:?}");
    }

    #[test]
    fn ground_and_gates_crash() {
        let p = UavParams::default();
        let mut uav = UavBody::new(p.clone(), &course(), at(0.0, 0.0, 2.0), DT);
        for _ in 0..120 {
            uav.step(UavCommand { throttle: 0.0, ..UavCommand::default() });
        }
        assert!(uav.crashed());
        // Fly into the left post of the gate at (40, 0), which faces +y.
        let mut uav = UavBody::new(p.clone(), &course(), at(40.0 + 1.4, -6.0, 3.0), DT);
        uav.teleport(UavPose {
            position: [40.0 + 1.4, -6.0, 3.0],
            orientation: Orientation { yaw: std::f32::consts::FRAC_PI_2, ..Default::default() },
        });
        let mut crashed = false;
        for _ in 0..240 {
            uav.step(UavCommand { throttle: p.hover_throttle() * 1.05, elevator: 0.3, ..UavCommand::default() });
            crashed |= uav.crashed();
        }
        assert!(crashed, "{:?}", uav.pose());
    }
}
