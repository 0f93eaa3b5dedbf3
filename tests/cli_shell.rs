//! `completions` and `man` through the real binary.

mod common;

use common::{bad, files_in, ok};

#[test]
fn completions_and_manual_pages_cover_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let out = ok(&["completions", shell], d);
        let text = String::from_utf8_lossy(&out.stdout);
        for word in ["prefilter", "render", "roughness", "fail-above"] {
            assert!(text.contains(word), "{shell} completions lack {word}");
        }
    }
    bad(&["completions", "tcsh"], d, "tcsh", "invalid value");
    let page = ok(&["man"], d);
    let page = String::from_utf8_lossy(&page.stdout);
    assert!(
        page.contains(".TH mirrorball 1") && page.contains("prefilter"),
        "{page}"
    );
    ok(&["man", "-q", "-o", "man"], d);
    let pages = files_in(&d.join("man"));
    assert_eq!(pages.len(), 11, "{pages:?}");
    let render = std::fs::read_to_string(d.join("man/mirrorball-render.1")).unwrap();
    assert!(render.contains(".TH mirrorball-render 1") && render.contains("blend"));
}
