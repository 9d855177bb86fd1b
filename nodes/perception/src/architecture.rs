//! The paper's perception CNN as numbers: five valid convolutions (5x5
//! stride 2 three times, then 3x3 stride 1 twice, as in PilotNet-style
//! networks: at 180x320 this leaves 32 maps of 15x33, the 15840 inputs of
//! the first fully connected layer), then {1800, 800, 100} units and the
//! waypoint outputs. Input sizes: the paper's 180x320 and a 90x160 preset
//! for fast runs.

use crate::PerceptionError;
use oil_core::{VehicleKind, NUM_WAYPOINTS};
use serde::{Deserialize, Serialize};

/// Filters of the five convolutions.
pub const FILTERS: [usize; 5] = [20, 24, 28, 30, 32];
/// Their kernel sizes.
pub const KERNELS: [usize; 5] = [5, 5, 5, 3, 3];
/// Their strides.
pub const STRIDES: [usize; 5] = [2, 2, 2, 1, 1];
/// The network regresses waypoints in units of this many metres (labels of
/// order one train faster); the exported model's last layer is scaled back,
/// so its outputs are metres.
pub const LABEL_SCALE_M: f32 = 10.0;

/// Units of the fully connected layers.
pub const FC: [usize; 3] = [1800, 800, 100];

/// An input image size, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputSize {
    /// Rows, pixels.
    pub height: usize,
    /// Columns, pixels.
    pub width: usize,
}

impl InputSize {
    /// The paper's 180x320.
    pub const PAPER: InputSize = InputSize { height: 180, width: 320 };
    /// The fast preset, 90x160.
    pub const SMALL: InputSize = InputSize { height: 90, width: 160 };

    /// `paper`, `small` or `HxW` (e.g. `90x160`).
    pub fn parse(s: &str) -> Result<InputSize, PerceptionError> {
        let size = match s {
            "paper" | "full" => InputSize::PAPER,
            "small" => InputSize::SMALL,
            other => {
                let (h, w) = other
                    .split_once('x')
                    .and_then(|(h, w)| Some((h.parse().ok()?, w.parse().ok()?)))
                    .ok_or_else(|| PerceptionError::Input(format!("`{other}`: paper, small or HEIGHTxWIDTH")))?;
                InputSize { height: h, width: w }
            }
        };
        size.conv_output()?;
        Ok(size)
    }

    /// Height and width of the last convolution's maps; an error if the image is too small.
    pub fn conv_output(&self) -> Result<(usize, usize), PerceptionError> {
        let (mut h, mut w) = (self.height, self.width);
        for (i, (k, s)) in KERNELS.iter().zip(STRIDES).enumerate() {
            if h < *k || w < *k {
                return Err(PerceptionError::Input(format!(
                    "{}x{} is too small: convolution {} gets {h}x{w} maps for its {k}x{k} kernel (at least 61x61 is needed)",
                    self.height,
                    self.width,
                    i + 1
                )));
            }
            h = (h - k) / s + 1;
            w = (w - k) / s + 1;
        }
        Ok((h, w))
    }

    /// Inputs of the first fully connected layer.
    pub fn flat_len(&self) -> Result<usize, PerceptionError> {
        let (h, w) = self.conv_output()?;
        Ok(FILTERS[4] * h * w)
    }

    /// Values of one image as the network takes it (3 x H x W).
    pub fn pixels(&self) -> usize {
        3 * self.height * self.width
    }
}

impl std::fmt::Display for InputSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.height, self.width)
    }
}

/// Coordinates regressed per waypoint: (x, y) for the car, (x, y, z) for the UAV.
pub fn coords(vehicle: VehicleKind) -> usize {
    match vehicle {
        VehicleKind::Car => 2,
        VehicleKind::Uav => 3,
    }
}

/// Outputs of the network for `vehicle`.
pub fn outputs(vehicle: VehicleKind) -> usize {
    NUM_WAYPOINTS * coords(vehicle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_size_gives_the_papers_first_layer() {
        assert_eq!(InputSize::PAPER.conv_output().unwrap(), (15, 33));
        assert_eq!(InputSize::PAPER.flat_len().unwrap(), 15840);
        assert_eq!(InputSize::SMALL.flat_len().unwrap(), 32 * 4 * 13);
        assert_eq!(InputSize::parse("90x160").unwrap(), InputSize::SMALL);
        assert!(InputSize::parse("40x40").is_err());
        assert!(InputSize::parse("big").is_err());
    }
}
