//! The two vehicle kinds of the paper: a car on road tracks and a racing UAV.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which vehicle a track, a teacher or a policy is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleKind {
    /// A car on a flat road track: gas/brake and steering.
    Car,
    /// A quadrotor racing through gates: throttle, aileron, elevator, rudder.
    Uav,
}

impl VehicleKind {
    /// Both kinds, car first.
    pub const ALL: [VehicleKind; 2] = [VehicleKind::Car, VehicleKind::Uav];

    /// The lower-case name used in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            VehicleKind::Car => "car",
            VehicleKind::Uav => "uav",
        }
    }

    /// How many scalar outputs a controller of this vehicle produces.
    pub fn command_len(self) -> usize {
        match self {
            VehicleKind::Car => 2,
            VehicleKind::Uav => 4,
        }
    }
}

impl fmt::Display for VehicleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A vehicle name that is neither `car` nor `uav`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown vehicle kind {0:?}: expected \"car\" or \"uav\"")]
pub struct ParseVehicleKindError(pub String);

impl FromStr for VehicleKind {
    type Err = ParseVehicleKindError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "car" => Ok(VehicleKind::Car),
            "uav" | "drone" => Ok(VehicleKind::Uav),
            _ => Err(ParseVehicleKindError(s.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints() {
        assert_eq!("car".parse::<VehicleKind>(), Ok(VehicleKind::Car));
        assert_eq!("UAV".parse::<VehicleKind>(), Ok(VehicleKind::Uav));
        assert!("boat".parse::<VehicleKind>().is_err());
        assert_eq!(VehicleKind::Uav.to_string(), "uav");
        assert_eq!(VehicleKind::Car.command_len(), 2);
        assert_eq!(VehicleKind::Uav.command_len(), 4);
    }
}
