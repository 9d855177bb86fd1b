//! The committed tracks, compiled in (params/tracks/), so that a node runs
//! anywhere with nothing to read: the training and test sets of each
//! vehicle, a track file given instead, and a track found by name.

use crate::NodeError;
use oil_core::VehicleKind;
use oil_sim::Track;
use std::path::{Path, PathBuf};

/// Which set a committed track belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Split {
    /// The tracks OIL and the baselines train on.
    Train,
    /// The tracks the protocol evaluates on.
    Test,
}

/// A committed track: its path in the repository and its text.
pub struct EmbeddedTrack {
    /// Its path in the repository (the origin its errors name).
    pub path: &'static str,
    /// The vehicle it is for.
    pub vehicle: VehicleKind,
    /// Its set.
    pub split: Split,
    /// The track file's YAML.
    pub text: &'static str,
}

macro_rules! track {
    ($vehicle:ident, $split:ident, $file:literal) => {
        EmbeddedTrack {
            path: concat!("params/tracks/", $file),
            vehicle: VehicleKind::$vehicle,
            split: Split::$split,
            text: include_str!(concat!("../../../params/tracks/", $file)),
        }
    };
}

/// Every committed track.
pub const TRACKS: &[EmbeddedTrack] = &[
    track!(Car, Train, "car/train_1.yaml"),
    track!(Car, Train, "car/train_2.yaml"),
    track!(Car, Train, "car/train_3.yaml"),
    track!(Car, Train, "car/train_4.yaml"),
    track!(Car, Train, "car/train_5.yaml"),
    track!(Car, Train, "car/train_6.yaml"),
    track!(Car, Test, "car/test_1.yaml"),
    track!(Car, Test, "car/test_2.yaml"),
    track!(Car, Test, "car/test_3.yaml"),
    track!(Car, Test, "car/test_4.yaml"),
    track!(Uav, Train, "uav/train_1.yaml"),
    track!(Uav, Train, "uav/train_2.yaml"),
    track!(Uav, Train, "uav/train_3.yaml"),
    track!(Uav, Train, "uav/train_4.yaml"),
    track!(Uav, Train, "uav/train_5.yaml"),
    track!(Uav, Train, "uav/train_6.yaml"),
    track!(Uav, Test, "uav/test_1.yaml"),
    track!(Uav, Test, "uav/test_2.yaml"),
    track!(Uav, Test, "uav/test_3.yaml"),
    track!(Uav, Test, "uav/test_4.yaml"),
];

/// The tracks in `files`, or (none given) the committed set `split` of `vehicle`.
pub fn load_tracks(vehicle: VehicleKind, files: &[PathBuf], split: Split) -> Result<Vec<Track>, NodeError> {
    if files.is_empty() {
        return TRACKS
            .iter()
            .filter(|t| t.vehicle == vehicle && t.split == split)
            .map(|t| Ok(Track::from_yaml_for(t.text, t.path, vehicle)?))
            .collect();
    }
    files.iter().map(|f| load_track_file(f, Some(vehicle))).collect()
}

/// Every committed track of `vehicle`: the test set, then the training set.
pub fn committed_tracks(vehicle: VehicleKind) -> Result<Vec<Track>, NodeError> {
    let mut all = load_tracks(vehicle, &[], Split::Test)?;
    all.extend(load_tracks(vehicle, &[], Split::Train)?);
    Ok(all)
}

/// The track in `file`: checked to be for `vehicle`, or (`None`) for
/// whichever vehicle the file names.
pub fn load_track_file(file: &Path, vehicle: Option<VehicleKind>) -> Result<Track, NodeError> {
    let text =
        std::fs::read_to_string(file).map_err(|source| NodeError::Io { what: "reading track file", path: file.to_path_buf(), source })?;
    let origin = file.display().to_string();
    Ok(match vehicle {
        Some(vehicle) => Track::from_yaml_for(&text, &origin, vehicle)?,
        None => Track::from_yaml(&text, &origin)?,
    })
}

/// The track in `file`, or the committed track called `name` (test tracks,
/// then training tracks; no name: the first test track).
pub fn find_track(vehicle: VehicleKind, name: Option<&str>, file: Option<&Path>) -> Result<Track, NodeError> {
    if let Some(f) = file {
        return load_track_file(f, Some(vehicle));
    }
    let all = committed_tracks(vehicle)?;
    match name {
        None => all.into_iter().next().ok_or_else(|| NodeError::Config("no committed track".into())),
        Some(name) => {
            let names: Vec<String> = all.iter().map(|t| t.name().to_string()).collect();
            all.into_iter()
                .find(|t| t.name() == name)
                .ok_or_else(|| NodeError::Config(format!("no {vehicle} track `{name}`: one of {}", names.join(", "))))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_committed_track_loads_for_its_vehicle() {
        for vehicle in [VehicleKind::Car, VehicleKind::Uav] {
            assert_eq!(load_tracks(vehicle, &[], Split::Train).unwrap().len(), 6);
            assert_eq!(load_tracks(vehicle, &[], Split::Test).unwrap().len(), 4);
        }
        let err = find_track(VehicleKind::Car, Some("nowhere"), None).err().unwrap().to_string();
        assert!(err.contains("no car track `nowhere`"), "{err}");
    }
}
