//! Any image size through layout detection, and any size and layout through the conversion of
//! a blank image to a map: a layout or a clean error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mirrorball_io::{detect_layout, image_to_env, Layout};

fuzz_target!(|data: (u16, u16, u8)| {
    let (w, h, k) = (data.0 as u32 % 512, data.1 as u32 % 512, data.2);
    let detected = detect_layout(w, h);
    if w == 0 || h == 0 {
        assert!(detected.is_none());
        return;
    }
    let layouts = Layout::ALL;
    let layout = layouts[k as usize % layouts.len()];
    let img = mirrorball_core::Image::new(w, h, glam::Vec4::ONE);
    if let Ok(map) = image_to_env(img, layout) {
        assert_eq!(map.projection(), layout.projection());
    }
    if let Some(l) = detected {
        let img = mirrorball_core::Image::new(w, h, glam::Vec4::ONE);
        assert!(image_to_env(img, l).is_ok(), "{w}x{h} detected as {l:?} but does not fit it");
    }
});
