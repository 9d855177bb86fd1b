//! A camera frame brought to the network's input, for a camera other than
//! the simulator's: any of sensor_msgs' rgb8, bgr8, rgba8, bgra8 and mono8
//! encodings, rows padded or not, at any resolution with the network's
//! aspect ratio (within 1%), converted to packed rgb8 and scaled to the
//! network's size by area: a whole number of pixels per pixel (1280x720 to
//! 160x90) is averaged in one pass from the frame's own encoding, any other
//! ratio goes through image's triangle filter. What the network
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
    let layout = layout(&img.encoding)?;
    if (w, h) == (input.width, input.height) {
        return Ok(packed_rgb(img, layout));
    }
    let k = w / input.width;
    if k * input.width == w && k * input.height == h {
        return Ok(average_blocks(img, layout, k));
    }
    let rgb = packed_rgb(img, layout);
    let frame: ImageBuffer<Rgb<u8>, Vec<u8>> = ImageBuffer::from_raw(w as u32, h as u32, rgb)
        .ok_or_else(|| PerceptionError::Image(format!("{w}x{h} image: wrong number of bytes")))?;
    Ok(resize(&frame, input.width as u32, input.height as u32, FilterType::Triangle).into_raw())
}

/// Bytes per pixel and where red, green and blue sit in one.
type Layout = (usize, [usize; 3]);

fn layout(encoding: &str) -> Result<Layout, PerceptionError> {
    Ok(match encoding {
        "rgb8" => (3, [0, 1, 2]),
        "bgr8" => (3, [2, 1, 0]),
        "rgba8" => (4, [0, 1, 2]),
        "bgra8" => (4, [2, 1, 0]),
        "mono8" => (1, [0, 0, 0]),
        other => return Err(PerceptionError::Image(format!("encoding `{other}`: rgb8, bgr8, rgba8, bgra8 or mono8"))),
    })
}

/// Packed rgb8, each pixel the mean (rounded) of a k x k block of the
/// frame's (a checked image whose sides are k times the output's).
fn average_blocks(img: &Image, (bpp, rgb): Layout, k: usize) -> Vec<u8> {
    let (ow, oh, step) = (img.width as usize / k, img.height as usize / k, img.step as usize);
    let (n, mut sums) = ((k * k) as u32, vec![0u32; ow * 3]);
    let mut out = Vec::with_capacity(ow * oh * 3);
    for block_row in img.data.chunks(step * k).take(oh) {
        sums.iter_mut().for_each(|s| *s = 0);
        for row in block_row.chunks(step) {
            for (sum, pixels) in sums.chunks_exact_mut(3).zip(row[..ow * k * bpp].chunks_exact(k * bpp)) {
                let mut block = [0u32; 3];
                for px in pixels.chunks_exact(bpp) {
                    block[0] += px[rgb[0]] as u32;
                    block[1] += px[rgb[1]] as u32;
                    block[2] += px[rgb[2]] as u32;
                }
                sum.iter_mut().zip(block).for_each(|(s, b)| *s += b);
            }
        }
        out.extend(sums.iter().map(|s| ((s + n / 2) / n) as u8));
    }
    out
}

/// The frame's pixels as packed rgb8 rows (a checked image: sizes agree).
fn packed_rgb(img: &Image, (bpp, [r, g, b]): Layout) -> Vec<u8> {
    let (w, h, step) = (img.width as usize, img.height as usize, img.step as usize);
    let mut out = Vec::with_capacity(w * h * 3);
    for row in img.data.chunks(step).take(h) {
        for px in row[..w * bpp].chunks_exact(bpp) {
            out.extend_from_slice(&[px[r], px[g], px[b]]);
        }
    }
    out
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
        // 8x4 in 2x2 blocks of one colour each -> exactly the block colours at 4x2
        let block = |x: usize, y: usize| [(x / 2 * 60) as u8, (y / 2 * 200) as u8, 5];
        let data: Vec<u8> = (0..4).flat_map(|y| (0..8).flat_map(move |x| block(x, y))).collect();
        let want: Vec<u8> = (0..2).flat_map(|y| (0..4).flat_map(move |x| block(2 * x, 2 * y))).collect();
        assert_eq!(fit(&image(8, 4, "rgb8", 24, data), SMALL).unwrap(), want);
        // a block is its pixels' rounded mean, read through the encoding and the row padding
        let bgra = vec![10, 0, 1, 255, 20, 0, 2, 255, 7, 7, 13, 0, 0, 0, 3, 255, 9, 9, 9, 9, 9, 9, 9, 9];
        assert_eq!(fit(&image(2, 2, "bgra8", 12, bgra), InputSize { height: 1, width: 1 }).unwrap(), [4, 2, 10]);
        // 6x3 to 4x2 (1.5 pixels a pixel) through the filter: a flat frame stays flat
        let flat = fit(&image(6, 3, "bgr8", 18, [30u8, 20, 10].repeat(18)), SMALL).unwrap();
        assert!(flat.len() == 24 && flat.chunks(3).all(|p| p == [10, 20, 30]), "{flat:?}");
        // a left-to-right ramp stays one, at any scale
        let ramp: Vec<u8> = (0..3).flat_map(|_| (0..6).flat_map(|x| [(x * 40) as u8; 3])).collect();
        let out = fit(&image(6, 3, "rgb8", 18, ramp), SMALL).unwrap();
        assert!(out[..12].chunks(3).zip(out[3..12].chunks(3)).all(|(a, b)| a[0] < b[0]), "{out:?}");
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
