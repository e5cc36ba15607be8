//! The configuration loader: a TOML file as `--config` reads it
//! (`Config::from_toml`: parse, then every bound of validation) and as a
//! model stores it (`Config::from_stored_toml`, which fills in keys the
//! model's build did not know). Nothing may panic.

#![no_main]

use libfuzzer_sys::fuzz_target;
use visroad::config::{Config, ConfigSource};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = Config::from_toml(text, ConfigSource::Embedded);
    let _ = Config::from_stored_toml(text, ConfigSource::Embedded);
});
