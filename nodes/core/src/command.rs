//! Commands a policy sends to a vehicle. Every field is a scalar in a fixed
//! range; [`Command::sanitized`] clamps out-of-range values and replaces a
//! command with NaN or infinity by the vehicle's safe command.

use crate::VehicleKind;
use serde::{Deserialize, Serialize};

/// Car command: gas/brake and steering.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CarCommand {
    /// In [-1, 1]: positive is gas (fraction of full engine force), negative is
    /// brake (fraction of full brake force). The car does not reverse.
    pub throttle: f32,
    /// In [-1, 1]: fraction of the maximum steering angle; positive steers left.
    pub steering: f32,
}

/// UAV command in angle mode (self-levelling), as a pilot's sticks.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UavCommand {
    /// In [0, 1]: collective thrust as a fraction of the maximum thrust.
    pub throttle: f32,
    /// In [-1, 1]: roll set-point as a fraction of the maximum tilt; positive banks right.
    pub aileron: f32,
    /// In [-1, 1]: pitch set-point as a fraction of the maximum tilt; positive pitches
    /// the nose down, which flies forward.
    pub elevator: f32,
    /// In [-1, 1]: yaw-rate set-point as a fraction of the maximum yaw rate; positive yaws left.
    pub rudder: f32,
}

/// A command for either vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "vehicle", rename_all = "lowercase")]
pub enum Command {
    /// Throttle / brake and steering.
    Car(CarCommand),
    /// Thrust and attitude.
    Uav(UavCommand),
}

/// Why a command could not be used as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// The command is for the other vehicle.
    #[error("command for a {got} sent to a {expected}")]
    WrongVehicle {
        /// The vehicle driven.
        expected: VehicleKind,
        /// The vehicle the command is for.
        got: VehicleKind,
    },
    /// A field is NaN or infinite.
    #[error("command field {field} is not finite ({value})")]
    NotFinite {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f32,
    },
    /// A raw command (a network's output) of the wrong length.
    #[error("command has {got} values, a {vehicle} command has {expected}")]
    WrongLength {
        /// The vehicle driven.
        vehicle: VehicleKind,
        /// Its command's length.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

impl CarCommand {
    /// The command a car falls back to when it has nothing valid: full brake, wheels straight.
    pub const SAFE: CarCommand = CarCommand { throttle: -1.0, steering: 0.0 };

    /// This command with every field clamped to its range.
    pub fn clamped(self) -> Self {
        CarCommand { throttle: self.throttle.clamp(-1.0, 1.0), steering: self.steering.clamp(-1.0, 1.0) }
    }
}

impl UavCommand {
    /// Throttle that holds a level, resting UAV of the default parameters in the
    /// air is set by the simulator; this safe command levels the airframe and
    /// keeps half thrust, which the watchdog refines to a hover.
    pub const LEVEL: UavCommand = UavCommand { throttle: 0.5, aileron: 0.0, elevator: 0.0, rudder: 0.0 };

    /// This command with every field clamped to its range.
    pub fn clamped(self) -> Self {
        UavCommand {
            throttle: self.throttle.clamp(0.0, 1.0),
            aileron: self.aileron.clamp(-1.0, 1.0),
            elevator: self.elevator.clamp(-1.0, 1.0),
            rudder: self.rudder.clamp(-1.0, 1.0),
        }
    }
}

impl Command {
    /// Which vehicle this command is for.
    pub fn vehicle(&self) -> VehicleKind {
        match self {
            Command::Car(_) => VehicleKind::Car,
            Command::Uav(_) => VehicleKind::Uav,
        }
    }

    /// The fields as a flat vector, in the order of the ROS message and the network outputs.
    pub fn to_vec(&self) -> Vec<f32> {
        match self {
            Command::Car(c) => vec![c.throttle, c.steering],
            Command::Uav(c) => vec![c.throttle, c.aileron, c.elevator, c.rudder],
        }
    }

    /// Builds a command of `vehicle` from a flat slice (the inverse of [`Command::to_vec`]).
    pub fn from_slice(vehicle: VehicleKind, v: &[f32]) -> Result<Command, CommandError> {
        if v.len() != vehicle.command_len() {
            return Err(CommandError::WrongLength { vehicle, expected: vehicle.command_len(), got: v.len() });
        }
        Ok(match vehicle {
            VehicleKind::Car => Command::Car(CarCommand { throttle: v[0], steering: v[1] }),
            VehicleKind::Uav => Command::Uav(UavCommand { throttle: v[0], aileron: v[1], elevator: v[2], rudder: v[3] }),
        })
    }

    /// Checks that every field is finite and that the command is for `vehicle`.
    pub fn validate(&self, vehicle: VehicleKind) -> Result<(), CommandError> {
        if self.vehicle() != vehicle {
            return Err(CommandError::WrongVehicle { expected: vehicle, got: self.vehicle() });
        }
        let names: &[&'static str] = match self {
            Command::Car(_) => &["throttle", "steering"],
            Command::Uav(_) => &["throttle", "aileron", "elevator", "rudder"],
        };
        for (field, value) in names.iter().zip(self.to_vec()) {
            if !value.is_finite() {
                return Err(CommandError::NotFinite { field, value });
            }
        }
        Ok(())
    }

    /// The safe command of `vehicle`: brake for the car, level for the UAV.
    pub fn safe(vehicle: VehicleKind) -> Command {
        match vehicle {
            VehicleKind::Car => Command::Car(CarCommand::SAFE),
            VehicleKind::Uav => Command::Uav(UavCommand::LEVEL),
        }
    }

    /// A command the vehicle can execute: clamped to range when valid, the safe
    /// command with the reason when it is not.
    pub fn sanitized(self, vehicle: VehicleKind) -> (Command, Option<CommandError>) {
        match self.validate(vehicle) {
            Ok(()) => (
                match self {
                    Command::Car(c) => Command::Car(c.clamped()),
                    Command::Uav(c) => Command::Uav(c.clamped()),
                },
                None,
            ),
            Err(e) => (Command::safe(vehicle), Some(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamps_valid_commands() {
        let (c, err) = Command::Car(CarCommand { throttle: 3.0, steering: -2.0 }).sanitized(VehicleKind::Car);
        assert!(err.is_none());
        assert_eq!(c, Command::Car(CarCommand { throttle: 1.0, steering: -1.0 }));
    }

    #[test]
    fn nan_becomes_safe_with_reason() {
        let (c, err) = Command::Uav(UavCommand { throttle: f32::NAN, ..UavCommand::LEVEL }).sanitized(VehicleKind::Uav);
        assert_eq!(c, Command::safe(VehicleKind::Uav));
        assert!(matches!(err, Some(CommandError::NotFinite { field: "throttle", .. })));
    }

    #[test]
    fn wrong_vehicle_is_rejected() {
        let (c, err) = Command::Car(CarCommand::default()).sanitized(VehicleKind::Uav);
        assert_eq!(c, Command::safe(VehicleKind::Uav));
        assert!(matches!(err, Some(CommandError::WrongVehicle { .. })));
    }

    #[test]
    fn flat_round_trip() {
        let c = Command::Uav(UavCommand { throttle: 0.4, aileron: 0.1, elevator: -0.2, rudder: 0.3 });
        assert_eq!(Command::from_slice(VehicleKind::Uav, &c.to_vec()), Ok(c));
        assert!(Command::from_slice(VehicleKind::Car, &[1.0]).is_err());
    }
}
