//! PNG / JPEG decoding and PNG encoding for BOP scene images: 8-bit RGB colour, 16-bit grayscale
//! depth, 8-bit masks. Every error names the file.

use crate::util::write_atomic;
use crate::{Error, Result};
use std::path::Path;

/// A decoded image: `channels` interleaved samples per pixel, 8-bit values or 16-bit values.
pub(crate) struct Decoded {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    /// Samples widened to u16 (8-bit images keep 0–255).
    pub samples: Vec<u16>,
}

fn file_err(path: &Path, message: impl Into<String>) -> Error {
    Error::File {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Decodes a PNG (any colour type and bit depth; palettes and low bit depths are expanded).
pub(crate) fn decode_png(path: &Path) -> Result<Decoded> {
    let bytes = std::fs::read(path).map_err(|e| file_err(path, e.to_string()))?;
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder
        .read_info()
        .map_err(|e| file_err(path, format!("not a readable PNG: {e}")))?;
    let mut buf = vec![0u8; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| file_err(path, format!("corrupt PNG data: {e}")))?;
    let channels = info.color_type.samples();
    let (width, height) = (info.width as usize, info.height as usize);
    let n = width * height * channels;
    let samples: Vec<u16> = match info.bit_depth {
        png::BitDepth::Sixteen => buf[..info.buffer_size()]
            .chunks_exact(info.line_size)
            .flat_map(|row| row[..width * channels * 2].chunks_exact(2))
            .map(|b| u16::from_be_bytes([b[0], b[1]]))
            .collect(),
        _ => buf[..info.buffer_size()]
            .chunks_exact(info.line_size)
            .flat_map(|row| row[..width * channels].iter())
            .map(|&b| b as u16)
            .collect(),
    };
    if samples.len() != n {
        return Err(file_err(path, "PNG data shorter than its header says"));
    }
    Ok(Decoded {
        width,
        height,
        channels,
        samples,
    })
}

/// Decodes a baseline or progressive JPEG (grayscale, RGB or CMYK).
pub(crate) fn decode_jpeg(path: &Path) -> Result<Decoded> {
    let bytes = std::fs::read(path).map_err(|e| file_err(path, e.to_string()))?;
    let mut decoder = jpeg_decoder::Decoder::new(std::io::Cursor::new(bytes));
    let pixels = decoder
        .decode()
        .map_err(|e| file_err(path, format!("not a readable JPEG: {e}")))?;
    let info = decoder
        .info()
        .ok_or_else(|| file_err(path, "JPEG without a frame header"))?;
    let (width, height) = (info.width as usize, info.height as usize);
    let (channels, samples): (usize, Vec<u16>) = match info.pixel_format {
        jpeg_decoder::PixelFormat::L8 => (1, pixels.iter().map(|&b| b as u16).collect()),
        jpeg_decoder::PixelFormat::L16 => (
            1,
            pixels
                .chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]))
                .collect(),
        ),
        jpeg_decoder::PixelFormat::RGB24 => (3, pixels.iter().map(|&b| b as u16).collect()),
        jpeg_decoder::PixelFormat::CMYK32 => (
            3,
            pixels
                .chunks_exact(4)
                .flat_map(|p| {
                    let k = 255 - p[3] as u16;
                    [0, 1, 2].map(|i| (255 - p[i] as u16) * k / 255)
                })
                .collect(),
        ),
    };
    if samples.len() != width * height * channels {
        return Err(file_err(path, "JPEG data shorter than its header says"));
    }
    Ok(Decoded {
        width,
        height,
        channels,
        samples,
    })
}

/// Colour as RGB: gray is replicated, alpha dropped.
pub(crate) fn to_rgb(d: &Decoded, path: &Path) -> Result<Vec<[u8; 3]>> {
    let c = d.channels;
    let px = |s: u16| s.min(255) as u8;
    match c {
        1 | 2 => Ok(d.samples.chunks_exact(c).map(|p| [px(p[0]); 3]).collect()),
        3 | 4 => Ok(d
            .samples
            .chunks_exact(c)
            .map(|p| [px(p[0]), px(p[1]), px(p[2])])
            .collect()),
        _ => Err(file_err(path, format!("unsupported channel count {c}"))),
    }
}

/// The first channel (depth, masks).
pub(crate) fn to_gray(d: &Decoded, path: &Path) -> Result<Vec<u16>> {
    if d.channels == 0 {
        return Err(file_err(path, "image without channels"));
    }
    Ok(d.samples.iter().step_by(d.channels).copied().collect())
}

fn encode(
    path: &Path,
    width: usize,
    height: usize,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<()> {
    let werr = |e: png::EncodingError| Error::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut out = Vec::with_capacity(data.len() / 2 + 1024);
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(colour);
        enc.set_depth(depth);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().map_err(werr)?;
        writer.write_image_data(data).map_err(werr)?;
        writer.finish().map_err(werr)?;
    }
    write_atomic(path, &out)
}

/// Writes an 8-bit RGB PNG.
pub(crate) fn write_rgb_png(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[[u8; 3]],
) -> Result<()> {
    let data: Vec<u8> = rgb.iter().flatten().copied().collect();
    encode(
        path,
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &data,
    )
}

/// Writes a 16-bit grayscale PNG (BOP depth).
pub(crate) fn write_u16_png(path: &Path, width: usize, height: usize, v: &[u16]) -> Result<()> {
    let data: Vec<u8> = v.iter().flat_map(|x| x.to_be_bytes()).collect();
    encode(
        path,
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &data,
    )
}

/// Writes a 0/255 8-bit mask PNG.
pub(crate) fn write_mask_png(path: &Path, width: usize, height: usize, m: &[bool]) -> Result<()> {
    let data: Vec<u8> = m.iter().map(|&b| if b { 255 } else { 0 }).collect();
    encode(
        path,
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Eight,
        &data,
    )
}
