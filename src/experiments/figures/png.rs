//! PNG rasterisation of a figure's SVG (resvg), with the bundled DejaVu Sans subset as the
//! only font, so the pixels do not depend on the machine's fonts.

use resvg::{tiny_skia, usvg};

/// The bundled font (`assets/fonts/`, licence beside it).
static FONT_DATA: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans-subset.ttf");

/// Pixels per SVG pixel of a rasterised figure.
pub const PNG_SCALE: f32 = 2.0;

/// Why a figure could not be rasterised.
#[derive(Debug, thiserror::Error)]
pub enum FigurePngError {
    #[error("the figure is not a valid svg document: {0}")]
    Svg(#[from] usvg::Error),
    #[error("the figure is too large to rasterise ({width} x {height} px)")]
    Size { width: u32, height: u32 },
    #[error("png encoding failed: {0}")]
    Encode(String),
}

/// Resolves every font family to the bundled face.
#[derive(Debug)]
struct BundledFont;

impl usvg::FontResolver for BundledFont {
    fn select_font(&self, _: &usvg::Font) -> Option<usvg::FontKey> {
        Some(usvg::FontKey(0))
    }

    fn select_fallback(
        &self,
        _: char,
        _: &usvg::Font,
        _: &[usvg::FontKey],
    ) -> Option<usvg::FontKey> {
        None
    }

    fn load(&self, _: usvg::FontKey) -> Option<usvg::FontData> {
        Some(usvg::FontData::new(FONT_DATA, 0))
    }
}

/// Parses a figure's SVG with the bundled font (every text is laid out in it).
///
/// # Errors
/// Text that is not an SVG document.
pub fn parse(svg: &str) -> Result<usvg::Tree, FigurePngError> {
    let resolvers = usvg::Resolvers {
        font: &BundledFont,
        ..usvg::Resolvers::default()
    };
    Ok(usvg::Tree::from_str(
        svg,
        &usvg::Options::default(),
        &resolvers,
    )?)
}

/// The figure as a PNG image of [`PNG_SCALE`] times its SVG size, on white.
///
/// # Errors
/// An SVG that does not parse, or a canvas too large for one pixmap.
pub fn figure_png(svg: &str) -> Result<Vec<u8>, FigurePngError> {
    let tree = parse(svg)?;
    let size = tree.size().to_int_size().scale_by(PNG_SCALE);
    let (width, height) = size.map_or((0, 0), |s| (s.width(), s.height()));
    let mut pixmap =
        tiny_skia::Pixmap::new(width, height).ok_or(FigurePngError::Size { width, height })?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(PNG_SCALE, PNG_SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| FigurePngError::Encode(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_rasterises_at_twice_its_size_with_its_text_drawn() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="120" height="40">
            <text x="4" y="30" font-family="DejaVu Sans, sans-serif" font-size="24">trilab</text>
            </svg>"#;
        let png = figure_png(svg).unwrap();
        let pixmap = tiny_skia::Pixmap::decode_png(&png).unwrap();
        assert_eq!((pixmap.width(), pixmap.height()), (240, 80));
        let dark = pixmap.pixels().iter().filter(|p| p.red() < 128).count();
        assert!(
            dark > 500,
            "the text is drawn with the bundled font: {dark} dark pixels"
        );
        let blank =
            figure_png(r#"<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"/>"#)
                .unwrap();
        let blank = tiny_skia::Pixmap::decode_png(&blank).unwrap();
        assert!(
            blank
                .pixels()
                .iter()
                .all(|p| p.red() == 255 && p.alpha() == 255)
        );
    }

    #[test]
    fn text_that_is_not_svg_is_an_error() {
        let error = figure_png("not svg").unwrap_err();
        assert!(
            error
                .to_string()
                .starts_with("the figure is not a valid svg document"),
            "{error}"
        );
    }
}
