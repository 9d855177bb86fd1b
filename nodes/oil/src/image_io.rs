//! Writing RGB images as PNG files.

use anyhow::{Context, Result};
use oil_sim::render::RgbImage;
use std::path::Path;

/// Writes `img` to `path` as an 8-bit RGB PNG.
pub fn write_png(img: &RgbImage, path: &Path) -> Result<()> {
    oil_nodes::out_path::create_parent(path)?;
    let file = std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), img.width, img.height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().with_context(|| format!("writing {}", path.display()))?;
    w.write_image_data(&img.data).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
