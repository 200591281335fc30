//! The one font every figure uses, embedded so that text never depends on
//! system fonts or fontconfig (a fresh CI machine has neither).

use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

/// DejaVu Sans 2.37, unmodified; licence in `fonts/LICENSE`.
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// The family every text style of this crate names. Registering the
/// embedded font under the generic name keeps SVG output portable: its
/// `<text>` elements say `font-family="sans-serif"`, which any viewer can
/// honour, while plotters lays the text out with DejaVu Sans' metrics.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters once per process. Returns
/// false only if the embedded file were not a font (a build defect, which
/// the tests catch); text would then fail to lay out.
pub(crate) fn ensure_registered() -> bool {
    static DONE: OnceLock<bool> = OnceLock::new();
    *DONE.get_or_init(|| {
        // Bold and italic requests fall back to the normal face.
        register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok()
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn embedded_font_registers_and_measures_text() {
        use plotters::style::IntoFont;
        assert!(super::ensure_registered());
        let (w, h) = (super::FAMILY, 20.0).into_font().box_size("Fuzzy controller").unwrap();
        assert!(w > 100 && w < 300, "{w}");
        assert!(h > 5 && h < 40, "{h}");
    }
}
