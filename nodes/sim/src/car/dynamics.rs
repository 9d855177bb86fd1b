//! The car's rigid body in a rapier2d world and the tire model that drives it.

use super::CarParams;
use crate::physics::world2::World;
use oil_core::CarCommand;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

const GRAVITY: f32 = 9.81;

/// Position and heading of the car on the ground plane.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CarPose {
    /// World x, metres.
    pub x: f32,
    /// World y, metres.
    pub y: f32,
    /// Heading, radians (counter-clockwise from +x).
    pub yaw: f32,
}

/// The car: its rapier2d world (one dynamic body, no gravity in the ground
/// plane), the steering actuator's state and the physical parameters.
/// Clone and serde give a complete snapshot.
#[derive(Clone, Serialize, Deserialize)]
pub struct CarBody {
    params: CarParams,
    world: World,
    handle: RigidBodyHandle,
    /// Current front-wheel angle, rad.
    steer: f32,
}

impl CarBody {
    /// A car at rest at `pose`, stepping `dt` seconds at a time.
    pub fn new(params: CarParams, pose: CarPose, dt: f32) -> CarBody {
        let mut bodies = RigidBodySet::new();
        let rb = RigidBodyBuilder::dynamic()
            .translation(Vector::new(pose.x, pose.y))
            .rotation(pose.yaw)
            .additional_mass_properties(MassProperties::new(Vector::ZERO, params.mass_kg, params.yaw_inertia))
            .can_sleep(false)
            .build();
        let handle = bodies.insert(rb);
        CarBody { params, world: World::new(dt, bodies, ColliderSet::new()), handle, steer: 0.0 }
    }

    /// The parameters this car was built with.
    pub fn params(&self) -> &CarParams {
        &self.params
    }

    fn body(&self) -> &RigidBody {
        &self.world.bodies[self.handle]
    }

    /// Position and heading.
    pub fn pose(&self) -> CarPose {
        let b = self.body();
        let t = b.translation();
        CarPose { x: t.x, y: t.y, yaw: b.rotation().angle() }
    }

    /// Velocity in the body frame (forward, left), m/s.
    pub fn body_velocity(&self) -> (f32, f32) {
        let b = self.body();
        let v = b.linvel();
        let yaw = b.rotation().angle();
        let (s, c) = yaw.sin_cos();
        (c * v.x + s * v.y, -s * v.x + c * v.y)
    }

    /// Yaw rate, rad/s (positive: turning left).
    pub fn yaw_rate(&self) -> f32 {
        self.body().angvel()
    }

    /// Current front-wheel angle, rad.
    pub fn steer_angle(&self) -> f32 {
        self.steer
    }

    /// Puts the car at `pose` moving straight ahead at `speed`, wheels straight.
    pub fn teleport(&mut self, pose: CarPose, speed: f32) {
        let b = &mut self.world.bodies[self.handle];
        b.set_position(Pose::new(Vector::new(pose.x, pose.y), pose.yaw), true);
        let (s, c) = pose.yaw.sin_cos();
        b.set_linvel(Vector::new(c * speed, s * speed), true);
        b.set_angvel(0.0, true);
        b.reset_forces(true);
        b.reset_torques(true);
        self.steer = 0.0;
    }

    /// Advances one step under `cmd` (clamped to range).
    pub fn step(&mut self, cmd: CarCommand) {
        let cmd = cmd.clamped();
        let p = &self.params;
        let dt = self.world.integration.dt;
        let max_steer = p.max_steer_deg.to_radians();
        let target = cmd.steering * max_steer;
        let max_delta = p.steer_rate_deg_s.to_radians() * dt;
        self.steer += (target - self.steer).clamp(-max_delta, max_delta);
        let (vx, vy) = self.body_velocity();
        let r = self.yaw_rate();
        let (fx, fy, mz) = tire_forces(p, self.steer, cmd.throttle, vx, vy, r, dt);
        let yaw = self.body().rotation().angle();
        let (s, c) = yaw.sin_cos();
        let force = Vector::new(c * fx - s * fy, s * fx + c * fy);
        let b = &mut self.world.bodies[self.handle];
        b.reset_forces(false);
        b.reset_torques(false);
        b.add_force(force, true);
        b.add_torque(mz, true);
        self.world.step(Vector::ZERO);
    }
}

/// Body-frame force (forward, left) and yaw moment of the dynamic bicycle model.
fn tire_forces(p: &CarParams, steer: f32, throttle: f32, vx: f32, vy: f32, r: f32, dt: f32) -> (f32, f32, f32) {
    let wheelbase = p.cg_to_front_m + p.cg_to_rear_m;
    let fz_front = p.mass_kg * GRAVITY * p.cg_to_rear_m / wheelbase;
    let fz_rear = p.mass_kg * GRAVITY * p.cg_to_front_m / wheelbase;
    // Slip angles; below walking pace the kinematic limit takes over.
    let vx_eff = vx.abs().max(2.0);
    let alpha_f = steer - ((vy + p.cg_to_front_m * r) / vx_eff).atan();
    let alpha_r = -((vy - p.cg_to_rear_m * r) / vx_eff).atan();
    let pacejka = |alpha: f32, stiffness: f32, peak: f32| {
        let c = p.pacejka_shape;
        let b = stiffness / (c * peak.max(1.0));
        peak * (c * (b * alpha).atan()).sin()
    };
    // Longitudinal forces: the engine drives the rear axle; the brakes act on
    // both axles in proportion to their load. Each uses at most 90% of its
    // axle's grip (traction control / ABS); the friction ellipse leaves the
    // rest for cornering.
    let grip_front = p.friction * fz_front;
    let grip_rear = p.friction * fz_rear;
    let (fx_front, fx_rear) = if throttle >= 0.0 {
        let drive = throttle * p.engine_force_n.min(p.engine_power_w / vx.abs().max(0.1));
        (0.0, drive.min(0.9 * grip_rear))
    } else {
        let brake = -throttle * p.brake_force_n * vx.signum();
        (
            (-brake * p.cg_to_rear_m / wheelbase).clamp(-0.9 * grip_front, 0.9 * grip_front),
            (-brake * p.cg_to_front_m / wheelbase).clamp(-0.9 * grip_rear, 0.9 * grip_rear),
        )
    };
    let ellipse = |grip: f32, fx: f32| (grip * grip - fx * fx).max(0.0).sqrt();
    let fy_front = pacejka(alpha_f, p.cornering_stiffness_front, ellipse(grip_front, fx_front));
    let fy_rear = pacejka(alpha_r, p.cornering_stiffness_rear, ellipse(grip_rear, fx_rear));
    let fx_drive = fx_front * steer.cos() + fx_rear;
    let resist = (p.rolling_resistance_n + p.drag_coefficient * vx * vx) * vx.signum();
    let mut fx = fx_drive - fy_front * steer.sin() - resist;
    let fy_extra = fx_front * steer.sin();
    // Braking and resistance stop the car; they never push it backwards.
    if throttle <= 0.0 {
        let stop = -vx * p.mass_kg / dt;
        if (vx >= 0.0 && fx < stop) || (vx < 0.0 && fx > stop) {
            fx = stop;
        }
    }
    let fy = fy_front * steer.cos() + fy_rear + fy_extra;
    let mz = p.cg_to_front_m * (fy_front * steer.cos() + fx_front * steer.sin()) - p.cg_to_rear_m * fy_rear;
    (fx, fy, mz)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f32 = 1.0 / 60.0;

    #[test]
    fn accelerates_straight_and_stops() {
        let mut car = CarBody::new(CarParams::default(), CarPose::default(), DT);
        for _ in 0..300 {
            car.step(CarCommand { throttle: 1.0, steering: 0.0 });
        }
        let (vx, vy) = car.body_velocity();
        assert!(vx > 10.0 && vy.abs() < 1e-3, "vx {vx} vy {vy}");
        assert!(car.pose().y.abs() < 1e-3);
        for _ in 0..600 {
            car.step(CarCommand { throttle: -1.0, steering: 0.0 });
        }
        let (vx, _) = car.body_velocity();
        assert!(vx.abs() < 1e-3, "vx {vx}");
    }

    #[test]
    fn positive_steering_turns_left() {
        let mut car = CarBody::new(CarParams::default(), CarPose::default(), DT);
        car.teleport(CarPose::default(), 10.0);
        for _ in 0..60 {
            car.step(CarCommand { throttle: 0.2, steering: 0.5 });
        }
        assert!(car.pose().yaw > 0.3 && car.pose().y > 0.5, "{:?}", car.pose());
    }

    #[test]
    fn tires_saturate_at_speed() {
        // Full lock at 30 m/s cannot produce the kinematic yaw rate: the car slides.
        let mut car = CarBody::new(CarParams::default(), CarPose::default(), DT);
        car.teleport(CarPose::default(), 30.0);
        for _ in 0..60 {
            car.step(CarCommand { throttle: 0.0, steering: 1.0 });
        }
        let (vx, _) = car.body_velocity();
        let kinematic = vx * (30f32.to_radians()).tan() / 2.6;
        let lat_acc = vx * car.yaw_rate();
        assert!(car.yaw_rate() < 0.6 * kinematic, "yaw rate {} kinematic {}", car.yaw_rate(), kinematic);
        assert!(lat_acc < 1.2 * 0.9 * 9.81, "lateral acceleration {lat_acc}");
    }
}
