//! Errors reading or building a track; each names the file and, where there is
//! one, the field at fault.

/// Why a track could not be read or built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackError {
    #[error("{origin}: not a valid track file: {message}")]
    Syntax { origin: String, message: String },
    #[error("{origin}: field `{field}`: {message}")]
    Field { origin: String, field: String, message: String },
    #[error("{origin}: track is for a {found}, expected a {expected}")]
    WrongVehicle { origin: String, expected: oil_core::VehicleKind, found: oil_core::VehicleKind },
    #[error("could not generate a valid {vehicle} track from seed {seed} after {attempts} attempts")]
    Generation { vehicle: oil_core::VehicleKind, seed: u64, attempts: u32 },
    #[error("generated track set {set} of {n} tracks: at most {max} tracks to a set, seeds within 64 bits")]
    SetSize { set: u64, n: usize, max: usize },
    #[error("generated track set {set}: {n} tracks asked for, only {found} of its seeds give a valid track")]
    SetShort { set: u64, n: usize, found: usize },
}
