//! Tracks: closed road loops for the car ([`CarTrack`]) and gate courses for the
//! UAV ([`UavTrack`]), their readable YAML file format ([`Track::from_yaml`],
//! [`Track::to_yaml`]) and seeded generation ([`generate`]).

mod car_track;
mod error;
mod file;
pub mod generate;
mod uav_track;

pub use car_track::CarTrack;
pub use error::TrackError;
pub use uav_track::{Cone, ConeColour, Gate, UavTrack, GATE_BAR_M};

use oil_core::VehicleKind;

/// A track of either vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum Track {
    /// A road course.
    Car(CarTrack),
    /// A gate course.
    Uav(UavTrack),
}

impl Track {
    /// The track's name (from its file).
    pub fn name(&self) -> &str {
        match self {
            Track::Car(t) => &t.name,
            Track::Uav(t) => &t.name,
        }
    }

    /// Lap length along its line (the car's lane centre, the UAV's racing line), metres.
    pub fn length(&self) -> f32 {
        match self {
            Track::Car(t) => t.length(),
            Track::Uav(t) => t.length(),
        }
    }

    /// The seed it was generated from (from its file).
    pub fn seed(&self) -> u64 {
        match self {
            Track::Car(t) => t.seed,
            Track::Uav(t) => t.seed,
        }
    }

    /// The vehicle this track is for.
    pub fn vehicle(&self) -> VehicleKind {
        match self {
            Track::Car(_) => VehicleKind::Car,
            Track::Uav(_) => VehicleKind::Uav,
        }
    }
}
