//! A dataset's `joints.csv` through `Dataset::open` (the only way in): the
//! labels are parsed and bounded by the embedded configuration's arm
//! before the frame folders are looked at, and this dataset has none, so
//! an accepted file ends in "frame folder missing". Nothing may panic.

#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use visroad::config::Config;
use visroad::dataset::{Dataset, JOINTS_CSV};

fuzz_target!(|data: &[u8]| {
    static CFG: OnceLock<Config> = OnceLock::new();
    let cfg = CFG.get_or_init(|| Config::embedded().expect("the embedded configuration"));
    let root = visroad_fuzz::scratch_dir().join("dataset");
    std::fs::create_dir_all(&root).expect("create the dataset folder");
    std::fs::write(root.join(JOINTS_CSV), data).expect("write joints.csv");
    let _ = Dataset::open(&root, cfg);
});
