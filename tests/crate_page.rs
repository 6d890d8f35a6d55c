//! The animation on the crate's docs.rs page: `src/lib.rs` inlines
//! `docs/crate-page/animation.gif.b64` as a `data:` URI, so that text file must be exactly the
//! committed `animation.gif` in standard base64 (one line, padded, no trailing newline: a
//! newline would end the Markdown image's URL).

use base64::Engine;
use base64::engine::general_purpose::STANDARD;

const GIF: &[u8] = include_bytes!("../docs/crate-page/animation.gif");
const BASE64: &str = include_str!("../docs/crate-page/animation.gif.b64");

#[test]
fn committed_base64_is_the_committed_gif() {
    let decoded = STANDARD
        .decode(BASE64)
        .expect("animation.gif.b64 is not valid base64");
    assert!(
        decoded == GIF,
        "animation.gif.b64 decodes to {} bytes that differ from animation.gif ({} bytes): \
         re-encode it (see docs/design/plot.md)",
        decoded.len(),
        GIF.len()
    );
    // Canonical form too: the same text an encoder writes, so no stray line break or space.
    assert!(
        STANDARD.encode(GIF) == BASE64,
        "animation.gif.b64 is not in canonical form"
    );
}

#[test]
fn crate_page_gif_is_a_small_animation() {
    // Small enough to inline in the crate docs (the README's full-size copy is ~660 KB).
    assert!(GIF.len() <= 150_000, "{} bytes", GIF.len());
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(GIF).expect("not a GIF");
    let (width, height) = (decoder.width(), decoder.height());
    let mut frames = 0;
    while let Some(frame) = decoder.read_next_frame().expect("a broken frame") {
        assert!(frame.delay > 0, "frame {frames} has no delay");
        assert!(frame.left + frame.width <= width && frame.top + frame.height <= height);
        frames += 1;
    }
    assert!(frames >= 5, "only {frames} frames");
}

#[test]
fn crate_docs_inline_the_base64_file() {
    let lib = include_str!("../src/lib.rs");
    assert!(lib.contains("(data:image/gif;base64,"));
    assert!(lib.contains("include_str!(\"../docs/crate-page/animation.gif.b64\")"));
}
