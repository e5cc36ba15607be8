//! The image file readers (`visroad::imageio`): a PNG as a dataset frame,
//! mask, background or goal image is read (`image_size`, `read_picture`,
//! `read_gray`), and the same bytes as a `.jpg` file, which takes the JPEG
//! path. Nothing may panic; a bad file ends in an error naming it.

#![no_main]

use libfuzzer_sys::fuzz_target;
use visroad::imageio;

fuzz_target!(|data: &[u8]| {
    for name in ["frame.png", "frame.jpg"] {
        let path = visroad_fuzz::scratch_file(name, data);
        let _ = imageio::image_size(&path);
        let _ = imageio::read_picture(&path);
        let _ = imageio::read_gray(&path);
    }
});
