//! The embedded defaults: params/*.yaml and the committed tracks, compiled
//! into the binary so that `oil` runs anywhere with nothing to download.

use oil_core::VehicleKind;

/// Which set a committed track belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Split {
    Train,
    Test,
}

/// A committed track: its path in the repository and its text.
pub struct EmbeddedTrack {
    pub path: &'static str,
    pub vehicle: VehicleKind,
    pub split: Split,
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
