//! A camera frame brought to the network's input, for a camera other than
//! the simulator's: any of sensor_msgs' rgb8, bgr8, rgba8, bgra8 and mono8
//! encodings, rows padded or not, at any resolution with the network's
//! aspect ratio (within 1%), converted to packed rgb8 and scaled to the
//! network's size with an area-weighted (triangle) filter. What the network
//! sees must still be the view it learned: the same field of view and
//! mounting as the simulated camera — scaling fixes the resolution, not the
//! lens.

use crate::architecture::InputSize;
use crate::PerceptionError;
use image::imageops::{resize, FilterType};
use image::{ImageBuffer, Rgb};
use oil_msgs::sensor_msgs::Image;

/// How far a frame's width / height may be from the network's and still be scaled.
pub const ASPECT_TOLERANCE: f64 = 0.01;

/// `img` as packed rgb8 at `input`'s size; a frame of another aspect ratio,
/// an unknown encoding or inconsistent sizes is refused, saying why.
pub fn fit(img: &Image, input: InputSize) -> Result<Vec<u8>, PerceptionError> {
    img.check(None).map_err(|e| PerceptionError::Image(e.to_string()))?;
    let (w, h) = (img.width as usize, img.height as usize);
    if w == 0 || h == 0 {
        return Err(PerceptionError::Image(format!("{w}x{h} image: nothing to see")));
    }
    let aspect = |w: usize, h: usize| w as f64 / h as f64;
    let (theirs, ours) = (aspect(w, h), aspect(input.width, input.height));
    if (theirs / ours - 1.0).abs() > ASPECT_TOLERANCE {
        return Err(PerceptionError::Image(format!(
            "{w}x{h} image ({theirs:.3}:1), the model takes {}x{} ({ours:.3}:1): crop the camera to its aspect ratio first",
            input.width, input.height
        )));
    }
    let rgb = packed_rgb(img)?;
    if (w, h) == (input.width, input.height) {
        return Ok(rgb);
    }
    let frame: ImageBuffer<Rgb<u8>, Vec<u8>> = ImageBuffer::from_raw(w as u32, h as u32, rgb)
        .ok_or_else(|| PerceptionError::Image(format!("{w}x{h} image: wrong number of bytes")))?;
    Ok(resize(&frame, input.width as u32, input.height as u32, FilterType::Triangle).into_raw())
}

/// The frame's pixels as packed rgb8 rows (a checked image: sizes agree).
fn packed_rgb(img: &Image) -> Result<Vec<u8>, PerceptionError> {
    let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
    // (bytes per pixel, where red, green and blue sit in it)
    let (bpp, [r, g, b]) = match img.encoding.as_str() {
        "rgb8" => (3, [0, 1, 2]),
        "bgr8" => (3, [2, 1, 0]),
        "rgba8" => (4, [0, 1, 2]),
        "bgra8" => (4, [2, 1, 0]),
        "mono8" => (1, [0, 0, 0]),
        other => return Err(PerceptionError::Image(format!("encoding `{other}`: rgb8, bgr8, rgba8, bgra8 or mono8"))),
    };
    let mut out = Vec::with_capacity(w * h * 3);
    for row in img.data.chunks(step).take(h) {
        for px in row[..w * bpp].chunks_exact(bpp) {
            out.extend_from_slice(&[px[r], px[g], px[b]]);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, encoding: &str, step: u32, data: Vec<u8>) -> Image {
        Image { width: w, height: h, encoding: encoding.into(), step, data, ..Default::default() }
    }

    const SMALL: InputSize = InputSize { height: 2, width: 4 };

    #[test]
    fn every_encoding_gives_the_same_rgb_and_padding_is_skipped() {
        let rgb: Vec<u8> = (0..2 * 4 * 3).map(|i| (i * 10) as u8).collect();
        let want = fit(&image(4, 2, "rgb8", 12, rgb.clone()), SMALL).unwrap();
        assert_eq!(want, rgb);
        let bgr: Vec<u8> = rgb.chunks(3).flat_map(|p| [p[2], p[1], p[0]]).collect();
        assert_eq!(fit(&image(4, 2, "bgr8", 12, bgr), SMALL).unwrap(), rgb);
        let bgra: Vec<u8> = rgb.chunks(3).flat_map(|p| [p[2], p[1], p[0], 255]).collect();
        assert_eq!(fit(&image(4, 2, "bgra8", 16, bgra), SMALL).unwrap(), rgb);
        // rgba8 rows padded to 20 bytes
        let padded: Vec<u8> =
            rgb.chunks(12).flat_map(|row| row.chunks(3).flat_map(|p| [p[0], p[1], p[2], 0]).chain([9, 9, 9, 9])).collect();
        assert_eq!(fit(&image(4, 2, "rgba8", 20, padded), SMALL).unwrap(), rgb);
        let grey = fit(&image(4, 2, "mono8", 4, vec![7, 8, 9, 10, 11, 12, 13, 14]), SMALL).unwrap();
        assert_eq!(&grey[..6], &[7, 7, 7, 8, 8, 8]);
    }

    #[test]
    fn a_larger_frame_is_scaled_down_by_area() {
        // 8x4 in 2x2 blocks of one colour each -> the block colours at 4x2
        let block = |x: usize, y: usize| [(x / 2 * 60) as u8, (y / 2 * 200) as u8, 5];
        let data: Vec<u8> = (0..4).flat_map(|y| (0..8).flat_map(move |x| block(x, y))).collect();
        let out = fit(&image(8, 4, "rgb8", 24, data), SMALL).unwrap();
        let want: Vec<u8> = (0..2).flat_map(|y| (0..4).flat_map(move |x| block(2 * x, 2 * y))).collect();
        assert_eq!(out.len(), want.len());
        let worst = out.iter().zip(&want).map(|(a, b)| (*a as i32 - *b as i32).abs()).max().unwrap();
        assert!(worst <= 40, "{out:?} vs {want:?}");
        // a flat frame stays flat at any scale
        let flat = fit(&image(16, 8, "bgr8", 48, [30u8, 20, 10].repeat(128)), SMALL).unwrap();
        assert!(flat.chunks(3).all(|p| p == [10, 20, 30]), "{flat:?}");
    }

    #[test]
    fn another_aspect_ratio_or_a_broken_frame_is_refused() {
        let err = fit(&image(6, 2, "rgb8", 18, vec![0; 36]), SMALL).unwrap_err().to_string();
        assert!(err.contains("6x2 image") && err.contains("aspect ratio"), "{err}");
        let err = fit(&image(4, 2, "yuv422", 8, vec![0; 16]), SMALL).unwrap_err().to_string();
        assert!(err.contains("yuv422"), "{err}");
        let err = fit(&image(4, 2, "rgb8", 12, vec![0; 10]), SMALL).unwrap_err().to_string();
        assert!(err.contains("10 data bytes"), "{err}");
    }
}
