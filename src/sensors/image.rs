//! Camera images: 8-bit RGB colour and 16-bit depth, decoded from PNG or JPEG bytes.

use super::SensorError;
use image::{DynamicImage, ImageFormat};

/// An 8-bit RGB image, row-major.
pub type RgbImage = image::RgbImage;

/// A depth image in raw sensor units (`depth_scale` units per metre, 0 = no reading).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    pub width: u32,
    pub height: u32,
    pub raw: Vec<u16>,
    pub depth_scale: f32,
}

impl DepthImage {
    /// Wraps raw depth units, checking that there is one value per pixel.
    pub fn new(
        width: u32,
        height: u32,
        raw: Vec<u16>,
        depth_scale: f32,
    ) -> Result<Self, SensorError> {
        if raw.len() != width as usize * height as usize {
            return Err(SensorError::invalid(
                "depth",
                format!("{} values for a {width}×{height} image", raw.len()),
            ));
        }
        if !(depth_scale.is_finite() && depth_scale > 0.0) {
            return Err(SensorError::invalid(
                "depth_scale",
                "must be a positive number",
            ));
        }
        Ok(Self {
            width,
            height,
            raw,
            depth_scale,
        })
    }

    /// Depth at pixel (u, v) in metres, `None` where the sensor gave no reading.
    pub fn depth_m(&self, u: u32, v: u32) -> Option<f32> {
        let d = self.raw[(v * self.width + u) as usize];
        (d > 0).then(|| f32::from(d) / self.depth_scale)
    }

    /// Encodes the image as a 16-bit grayscale PNG.
    pub fn to_png(&self) -> Result<Vec<u8>, SensorError> {
        let buf: image::ImageBuffer<image::Luma<u16>, Vec<u16>> =
            image::ImageBuffer::from_raw(self.width, self.height, self.raw.clone())
                .ok_or_else(|| SensorError::invalid("depth", "buffer does not match its size"))?;
        let mut out = std::io::Cursor::new(Vec::new());
        DynamicImage::ImageLuma16(buf)
            .write_to(&mut out, ImageFormat::Png)
            .map_err(|e| SensorError::invalid("depth", e.to_string()))?;
        Ok(out.into_inner())
    }
}

/// Decodes a PNG (8- or 16-bit, grey or colour, with or without alpha) or JPEG into 8-bit RGB.
pub fn decode_rgb(bytes: &[u8]) -> Result<RgbImage, SensorError> {
    let format = image::guess_format(bytes).map_err(|e| decode_error("rgb", e))?;
    if !matches!(format, ImageFormat::Png | ImageFormat::Jpeg) {
        return Err(SensorError::Decode {
            field: "rgb".into(),
            reason: format!("{format:?} is not supported, send PNG or JPEG"),
        });
    }
    let img =
        image::load_from_memory_with_format(bytes, format).map_err(|e| decode_error("rgb", e))?;
    Ok(img.to_rgb8())
}

/// Decodes a depth PNG, which must be 16-bit single channel (8-bit depth has no usable range).
pub fn decode_depth_png(bytes: &[u8], depth_scale: f32) -> Result<DepthImage, SensorError> {
    let format = image::guess_format(bytes).map_err(|e| decode_error("depth", e))?;
    if format != ImageFormat::Png {
        return Err(SensorError::Decode {
            field: "depth".into(),
            reason: format!("depth must be a 16-bit PNG, got {format:?}"),
        });
    }
    let img =
        image::load_from_memory_with_format(bytes, format).map_err(|e| decode_error("depth", e))?;
    match img {
        DynamicImage::ImageLuma16(buf) => {
            let (w, h) = buf.dimensions();
            DepthImage::new(w, h, buf.into_raw(), depth_scale)
        }
        other => Err(SensorError::invalid(
            "depth",
            format!(
                "must be a 16-bit single-channel PNG, got {:?}",
                other.color()
            ),
        )),
    }
}

fn decode_error(field: &str, e: impl std::fmt::Display) -> SensorError {
    SensorError::Decode {
        field: field.into(),
        reason: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(img: DynamicImage) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, ImageFormat::Png).unwrap();
        out.into_inner()
    }

    #[test]
    fn depth_round_trips_through_png() {
        let d = DepthImage::new(3, 2, vec![0, 5000, 10000, 1, 2, 65535], 5000.0).unwrap();
        let back = decode_depth_png(&d.to_png().unwrap(), 5000.0).unwrap();
        assert_eq!(back, d);
        assert_eq!(back.depth_m(1, 0), Some(1.0));
        assert_eq!(back.depth_m(0, 0), None);
    }

    #[test]
    fn eight_bit_depth_is_refused() {
        let bytes = png(DynamicImage::ImageLuma8(image::GrayImage::new(4, 4)));
        let err = decode_depth_png(&bytes, 5000.0).unwrap_err();
        assert_eq!(err.field(), "depth");
        assert!(err.to_string().contains("16-bit"));
    }

    #[test]
    fn rgb_decodes_png_and_refuses_garbage() {
        let bytes = png(DynamicImage::ImageRgb8(RgbImage::from_pixel(
            5,
            4,
            image::Rgb([1, 2, 3]),
        )));
        let img = decode_rgb(&bytes).unwrap();
        assert_eq!(img.dimensions(), (5, 4));
        assert_eq!(img.get_pixel(2, 2).0, [1, 2, 3]);
        assert!(decode_rgb(b"not an image").is_err());
        assert!(decode_rgb(&bytes[..bytes.len() / 2]).is_err());
    }
}
