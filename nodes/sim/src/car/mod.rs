//! The car: a rapier2d rigid body driven by a dynamic bicycle model with
//! Pacejka-style saturating tire forces, applied as forces and a yaw torque
//! every step. Tires slip when asked for more grip than they have, so a car
//! that enters a tight turn too fast understeers off the road.

mod dynamics;
mod params;

pub use dynamics::{CarBody, CarPose};
pub use params::CarParams;
