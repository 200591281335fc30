//! Picking the backend from the file name and writing atomically.

use std::io::Write;
use std::path::Path;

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

    /// The temporary file keeps the extension: the PNG encoder picks its
    /// format from it.
    fn suffix(self) -> &'static str {
        match self {
            Format::Svg => ".svg",
            Format::Png => ".png",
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

/// Renders `fig` to `out` (format by extension) through a temporary file in
/// the same folder, renamed into place only when complete, so a failure
/// never leaves a partial figure (and never clobbers an older one).
pub(crate) fn write_figure<F: Figure>(fig: &F, out: &Path) -> Result<(), PlotError> {
    let format = Format::of(out)?;
    if !font::ensure_registered() {
        return Err(PlotError::Draw { path: out.to_path_buf(), message: "the embedded font is unreadable".into() });
    }
    let io = |source| PlotError::Io { path: out.to_path_buf(), source };
    let draw_err = |e: DrawFailure| PlotError::Draw { path: out.to_path_buf(), message: e.0 };
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp =
        tempfile::Builder::new().prefix(".ftrnav-plot-").suffix(format.suffix()).tempfile_in(dir).map_err(io)?;
    let size = fig.size();
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                fig.draw(&root).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.into()))?;
            }
            tmp.write_all(text.as_bytes()).map_err(io)?;
            tmp.flush().map_err(io)?;
        }
        Format::Png => {
            // The bitmap backend writes the file itself on `present`. On an
            // early return it is dropped (and writes) before `tmp`, which
            // then deletes the file.
            let root = BitMapBackend::new(tmp.path(), size).into_drawing_area();
            fig.draw(&root).map_err(draw_err)?;
            root.present().map_err(|e| draw_err(e.into()))?;
        }
    }
    // Temporary files are created owner-only; a figure is an ordinary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644)).map_err(io)?;
    }
    tmp.persist(out).map_err(|e| io(e.error))?;
    Ok(())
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
