//! `sensor_msgs`: Image (the camera frame), CameraInfo (its intrinsics),
//! RegionOfInterest and CompressedImage (a marker's texture). [`Image::check`] validates a frame from outside before
//! anyone reads its pixels.

use crate::schema::message;
use crate::std_msgs::{Header, HEADER};
use crate::MsgError;
use serde::{Deserialize, Serialize};

/// An uncompressed image; `data` holds `height` rows of `step` bytes.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Image {
    /// Stamp: when the image was taken; frame of the camera.
    pub header: Header,
    /// Rows, pixels.
    pub height: u32,
    /// Columns, pixels.
    pub width: u32,
    /// Pixel encoding: `rgb8`, `bgr8`, `rgba8`, `bgra8`, `mono8`, ...
    pub encoding: String,
    /// 1 when multi-byte pixels are big-endian.
    pub is_bigendian: u8,
    /// Row length in bytes.
    pub step: u32,
    #[serde(with = "serde_bytes")]
    /// The pixels, row by row.
    pub data: Vec<u8>,
}

/// Bytes per pixel of the 8-bit encodings this package reads.
pub fn bytes_per_pixel(encoding: &str) -> Option<u32> {
    match encoding {
        "rgb8" | "bgr8" => Some(3),
        "rgba8" | "bgra8" => Some(4),
        "mono8" => Some(1),
        _ => None,
    }
}

impl Image {
    /// A tightly packed rgb8 image.
    pub fn rgb8(header: Header, width: u32, height: u32, data: Vec<u8>) -> Image {
        Image { header, height, width, encoding: "rgb8".into(), is_bigendian: 0, step: width * 3, data }
    }

    /// Checks that the frame is self-consistent and, when given, of the
    /// expected size and encoding; the error says what is wrong.
    pub fn check(&self, expected: Option<(u32, u32, &str)>) -> Result<(), MsgError> {
        let bpp = bytes_per_pixel(&self.encoding)
            .ok_or_else(|| MsgError::Image(format!("unsupported encoding `{}` (rgb8, bgr8, rgba8, bgra8, mono8)", self.encoding)))?;
        if let Some((w, h, enc)) = expected {
            if (self.width, self.height) != (w, h) {
                return Err(MsgError::Image(format!("{}x{} image, expected {w}x{h}", self.width, self.height)));
            }
            if self.encoding != enc {
                return Err(MsgError::Image(format!("encoding `{}`, expected `{enc}`", self.encoding)));
            }
        }
        let row = self.width as u64 * bpp as u64;
        if (self.step as u64) < row {
            return Err(MsgError::Image(format!("step {} is shorter than a row of {} pixels ({row} bytes)", self.step, self.width)));
        }
        let need = self.step as u64 * self.height as u64;
        if self.data.len() as u64 != need {
            return Err(MsgError::Image(format!(
                "{} data bytes, a {}x{} {} image with step {} has {need}",
                self.data.len(),
                self.width,
                self.height,
                self.encoding,
                self.step
            )));
        }
        Ok(())
    }
}

/// A sub-window of the full image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RegionOfInterest {
    /// Leftmost column of the region.
    pub x_offset: u32,
    /// Top row of the region.
    pub y_offset: u32,
    /// Rows in the region (0: the whole image).
    pub height: u32,
    /// Columns in the region (0: the whole image).
    pub width: u32,
    /// Rectify the region.
    pub do_rectify: bool,
}

/// Calibration of a pinhole camera.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraInfo {
    /// Stamp and camera frame, as the images'.
    pub header: Header,
    /// Rows, pixels.
    pub height: u32,
    /// Columns, pixels.
    pub width: u32,
    /// `plumb_bob` and the like.
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// Intrinsics [fx 0 cx; 0 fy cy; 0 0 1], row-major.
    pub k: [f64; 9],
    /// Rectification rotation, row-major.
    pub r: [f64; 9],
    /// Projection [fx' 0 cx' Tx; 0 fy' cy' Ty; 0 0 1 0], row-major.
    pub p: [f64; 12],
    /// Horizontal binning.
    pub binning_x: u32,
    /// Vertical binning.
    pub binning_y: u32,
    /// The region of interest.
    pub roi: RegionOfInterest,
}

impl CameraInfo {
    /// An undistorted pinhole camera of focal length `f` pixels, centred.
    pub fn pinhole(header: Header, width: u32, height: u32, f: f64) -> CameraInfo {
        let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
        CameraInfo {
            header,
            height,
            width,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            binning_x: 0,
            binning_y: 0,
            roi: RegionOfInterest::default(),
        }
    }
}

/// A compressed image (`jpeg`, `png`); here only as the texture field of a marker.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Stamp and frame of the camera.
    pub header: Header,
    /// `jpeg` or `png`.
    pub format: String,
    #[serde(with = "serde_bytes")]
    /// The compressed bytes.
    pub data: Vec<u8>,
}

message!(
    CompressedImage,
    COMPRESSED_IMAGE,
    "sensor_msgs/msg/CompressedImage",
    "std_msgs/Header header\nstring format\nuint8[] data\n",
    [HEADER]
);
message!(
    Image,
    IMAGE,
    "sensor_msgs/msg/Image",
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n",
    [HEADER]
);
message!(
    RegionOfInterest,
    REGION_OF_INTEREST,
    "sensor_msgs/msg/RegionOfInterest",
    "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
    []
);
message!(
    CameraInfo,
    CAMERA_INFO,
    "sensor_msgs/msg/CameraInfo",
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nRegionOfInterest roi\n",
    [HEADER, REGION_OF_INTEREST]
);
