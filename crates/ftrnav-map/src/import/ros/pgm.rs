//! The `map_server` image: a PGM (or any Netpbm image) decoded by the
//! `image` crate's PNM decoder, with errors that name the file.
//!
//! `image` 0.24 is the version `plotters` already builds (its `pnm` feature
//! adds one module), so reading images costs the build nothing new. Binary
//! and ASCII greyscale (`P5`, `P2`), bitmaps (`P1`, `P4`), colour (`P3`,
//! `P6`, averaged to grey as `map_server` does) and 16-bit samples are read;
//! samples come back scaled to the full 8- or 16-bit range.

use std::path::Path;

use image::ImageDecoder;
use image::codecs::pnm::PnmDecoder;

use crate::MapError;

/// A decoded image: grey samples row-major, first row = top of the image.
pub(super) struct Pgm {
    pub(super) width: usize,
    pub(super) height: usize,
    /// The largest sample value (255 or 65535).
    pub(super) maxval: u16,
    pub(super) samples: Vec<u16>,
}

/// Decodes a Netpbm image; `path` names the file in errors.
pub(super) fn parse_pgm(bytes: &[u8], path: &Path) -> Result<Pgm, MapError> {
    let fail = |message: String| MapError::Parse { path: path.to_path_buf(), message };
    if bytes.starts_with(b"\x89PNG") {
        return Err(fail("PNG images are not supported; convert the image to PGM (P5)".into()));
    }
    let decoder = PnmDecoder::new(bytes).map_err(|e| fail(format!("not a readable PGM image: {e}")))?;
    let (width, height) = decoder.dimensions();
    let (width, height) = (width as usize, height as usize);
    if width == 0 || height == 0 {
        return Err(fail(format!("PGM header: the image is {width} × {height} px; it must not be empty")));
    }
    let color = decoder.color_type();
    let (channels, wide) = (usize::from(color.channel_count()), color.bytes_per_pixel() > color.channel_count());
    let total =
        usize::try_from(decoder.total_bytes()).map_err(|_| fail(format!("{width} × {height} px is too large")))?;
    // The densest encoding (P4) holds 8 pixels a byte: a header that
    // claims more samples than that is refused before they are allocated
    // (a corrupt header asked for 10 GB; found by the fuzz target `pgm`).
    if total / 8 / color.bytes_per_pixel().max(1) as usize > bytes.len() {
        return Err(fail(format!(
            "PGM header: {width} × {height} px cannot be held in a file of {} bytes",
            bytes.len()
        )));
    }
    let mut buf = vec![0u8; total];
    decoder.read_image(&mut buf).map_err(|e| {
        fail(format!(
            "image data: {e} (the header says {width} × {height} px, {total} bytes of samples; the file holds {} \
             bytes in all, header included)",
            bytes.len()
        ))
    })?;
    let samples: Vec<u16> = if wide {
        buf.chunks_exact(2).map(|c| u16::from_ne_bytes([c[0], c[1]])).collect()
    } else {
        buf.iter().map(|&b| u16::from(b)).collect()
    };
    // Colour pixels become the mean of their channels.
    let samples = if channels == 1 {
        samples
    } else {
        let n = u32::try_from(channels).unwrap_or(1);
        samples.chunks_exact(channels).map(|px| (px.iter().map(|&s| u32::from(s)).sum::<u32>() / n) as u16).collect()
    };
    Ok(Pgm { width, height, maxval: if wide { u16::MAX } else { 255 }, samples })
}
