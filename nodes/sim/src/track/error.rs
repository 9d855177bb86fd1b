//! Errors reading or building a track; each names the file and, where there is
//! one, the field at fault.

/// Why a track could not be read or built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackError {
    /// Not YAML, or not a track's layout.
    #[error("{origin}: not a valid track file: {message}")]
    Syntax {
        /// The file.
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// A field with a value a track cannot have.
    #[error("{origin}: field `{field}`: {message}")]
    Field {
        /// The file.
        origin: String,
        /// The field.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A track of the other vehicle.
    #[error("{origin}: track is for a {found}, expected a {expected}")]
    WrongVehicle {
        /// The file.
        origin: String,
        /// The vehicle asked for.
        expected: oil_core::VehicleKind,
        /// The file's.
        found: oil_core::VehicleKind,
    },
    /// No valid track came from the seed.
    #[error("could not generate a valid {vehicle} track from seed {seed} after {attempts} attempts")]
    Generation {
        /// The vehicle.
        vehicle: oil_core::VehicleKind,
        /// The seed.
        seed: u64,
        /// Tries made.
        attempts: u32,
    },
    /// More tracks asked of a set than its seeds allow.
    #[error("generated track set {set} of {n} tracks: at most {max} tracks to a set, seeds within 64 bits")]
    SetSize {
        /// The set.
        set: u64,
        /// Tracks asked for.
        n: usize,
        /// The most a set holds.
        max: usize,
    },
    /// Too few of a set's seeds give a valid track.
    #[error("generated track set {set}: {n} tracks asked for, only {found} of its seeds give a valid track")]
    SetShort {
        /// The set.
        set: u64,
        /// Tracks asked for.
        n: usize,
        /// Valid ones found.
        found: usize,
    },
}
