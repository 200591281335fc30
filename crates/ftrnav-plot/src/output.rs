//! Picking the backend from the file name and writing atomically.

use std::path::Path;

use image::codecs::png::PngEncoder;
use image::{ColorType, ImageEncoder};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{PlotError, font};

/// The output formats, chosen by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

impl Format {
    fn of(path: &Path) -> Result<Format, PlotError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            _ => Err(PlotError::UnsupportedFormat { path: path.to_path_buf() }),
        }
    }
}

/// A drawing failure inside a figure, carried as text because plotters'
/// error type is generic over the backend.
#[derive(Debug)]
pub(crate) struct DrawFailure(pub(crate) String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawFailure {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawFailure(e.to_string())
    }
}

/// Something that can draw itself on any plotters backend.
pub(crate) trait Figure {
    /// Width and height in pixels (SVG user units).
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure onto `root`, which has [`Figure::size`].
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawFailure>;
}

/// Renders `fig` to `out` (format by extension): drawn and encoded in
/// memory, then written through a temporary file in the same folder and
/// renamed into place ([`ftrnav_map::write_atomic`]), so a failure never
/// leaves a partial figure (and never clobbers an older one), and a
/// process killed while drawing leaves no temporary file.
pub(crate) fn write_figure<F: Figure>(fig: &F, out: &Path) -> Result<(), PlotError> {
    let format = Format::of(out)?;
    if !font::ensure_registered() {
        return Err(PlotError::Draw { path: out.to_path_buf(), message: "the embedded font is unreadable".into() });
    }
    let draw_err = |e: DrawFailure| PlotError::Draw { path: out.to_path_buf(), message: e.0 };
    let size = fig.size();
    let bytes = match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                fig.draw(&root).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.into()))?;
            }
            text.into_bytes()
        }
        Format::Png => {
            let (w, h) = size;
            let mut rgb = vec![0; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                fig.draw(&root).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.into()))?;
            }
            let mut png = Vec::new();
            PngEncoder::new(&mut png)
                .write_image(&rgb, w, h, ColorType::Rgb8)
                .map_err(|e| draw_err(DrawFailure(format!("encoding the PNG: {e}"))))?;
            png
        }
    };
    ftrnav_map::write_atomic(out, &bytes).map_err(|source| PlotError::Io { path: out.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_comes_from_the_extension_case_insensitively() {
        assert_eq!(Format::of(Path::new("a/b.svg")).unwrap(), Format::Svg);
        assert_eq!(Format::of(Path::new("B.PNG")).unwrap(), Format::Png);
        assert!(matches!(Format::of(Path::new("x.jpg")), Err(PlotError::UnsupportedFormat { .. })));
        assert!(matches!(Format::of(Path::new("noext")), Err(PlotError::UnsupportedFormat { .. })));
    }
}
