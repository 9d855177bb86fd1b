//! An 8-bit RGB image, row-major, the layout of sensor_msgs/Image `rgb8`.

use serde::{Deserialize, Serialize};

/// An RGB image with three bytes per pixel and no row padding.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RgbImage {
    /// Columns, pixels.
    pub width: u32,
    /// Rows, pixels.
    pub height: u32,
    /// rgb8, row-major, packed.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// A black image.
    pub fn new(width: u32, height: u32) -> RgbImage {
        RgbImage { width, height, data: vec![0; (width * height * 3) as usize] }
    }

    /// The pixel at column `u`, row `v`.
    pub fn pixel(&self, u: u32, v: u32) -> [u8; 3] {
        let i = ((v * self.width + u) * 3) as usize;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Sets the pixel at index `i` (row-major).
    #[inline]
    pub fn set_index(&mut self, i: usize, c: [u8; 3]) {
        self.data[i * 3..i * 3 + 3].copy_from_slice(&c);
    }
}
