//! The layering rules and where their errors point.

use std::path::PathBuf;

use super::{Layer, merge};
use crate::config::{ConfigError, ConfigSource};

fn layer(name: &str, text: &str) -> Layer {
    Layer {
        source: ConfigSource::File(PathBuf::from(name)),
        text: text.to_string(),
    }
}

#[test]
fn no_layer_is_the_embedded_default_verbatim() {
    let l = merge(&[]).unwrap();
    assert_eq!(l.text, crate::config::DEFAULT_TOML);
    assert!(l.files.is_empty());
}

#[test]
fn a_partial_file_sets_its_keys_and_keeps_the_rest() {
    let embedded = crate::config::Config::embedded().unwrap();
    let l = merge(&[layer(
        "lab.toml",
        "[serial]\nport = \"/dev/ttyUSB7\"\n[daemon]\nipc_prefix = \"lab_\"\ndivergence_deg = 4.0\n",
    )])
    .unwrap();
    assert_eq!(l.config.serial.port, "/dev/ttyUSB7");
    assert_eq!(l.config.daemon.ipc_prefix, "lab_");
    assert_eq!(l.config.daemon.divergence_deg, 4.0);
    assert_eq!(l.config.serial.baud, embedded.serial.baud);
    assert_eq!(l.config.cameras.len(), embedded.cameras.len());
    assert_eq!(l.files, vec![PathBuf::from("lab.toml")]);
    // The effective text reads back as the same configuration.
    let again = crate::config::Config::from_toml(&l.text, ConfigSource::Embedded).unwrap();
    assert_eq!(again.daemon.ipc_prefix, "lab_");
}

#[test]
fn camera_entries_fill_from_the_entry_at_their_index() {
    let embedded = crate::config::Config::embedded().unwrap();
    let l = merge(&[layer(
        "cams.toml",
        "[[cameras]]\ndevice = \"/dev/video0\"\n\n[[cameras]]\ndevice = \"/dev/video2\"\n",
    )])
    .unwrap();
    let c = &l.config.cameras;
    assert_eq!(c[0].device, "/dev/video0");
    assert_eq!(c[1].device, "/dev/video2");
    assert_eq!(c[0].name, embedded.cameras[0].name);
    assert_eq!(c[1].name, embedded.cameras[1].name);
}

#[test]
fn a_later_layer_wins() {
    let l = merge(&[
        layer(
            "system.toml",
            "[daemon]\nipc_prefix = \"sys_\"\ndivergence_deg = 4.0\n",
        ),
        layer("user.toml", "[daemon]\nipc_prefix = \"me_\"\n"),
    ])
    .unwrap();
    assert_eq!(l.config.daemon.ipc_prefix, "me_");
    assert_eq!(l.config.daemon.divergence_deg, 4.0);
}

#[test]
fn an_unknown_key_is_refused_at_its_file_and_line() {
    let err = merge(&[
        layer("system.toml", "[daemon]\nipc_prefix = \"sys_\"\n"),
        layer("user.toml", "# mine\n\n[vision.vibe]\nradiuss = 20\n"),
    ])
    .unwrap_err();
    match &err {
        ConfigError::Invalid {
            source_name,
            key,
            line,
            message,
        } => {
            assert_eq!(source_name, &ConfigSource::File(PathBuf::from("user.toml")));
            assert_eq!(key, "vision.vibe.radiuss");
            assert_eq!(*line, Some(4));
            assert!(message.contains("unknown field"), "{message}");
        }
        other => panic!("expected Invalid, got {other:?}"),
    }
}

#[test]
fn a_value_of_the_wrong_type_names_its_key() {
    let err = merge(&[layer("lab.toml", "[sim]\nfps = \"fast\"\n")]).unwrap_err();
    let text = err.to_string();
    assert!(text.starts_with("lab.toml:2: key `sim.fps`"), "{text}");
}

#[test]
fn an_invalid_value_is_blamed_on_the_top_layer_that_sets_it() {
    let err = merge(&[
        layer("system.toml", "[daemon]\ndivergence_deg = 4.0\n"),
        layer("user.toml", "\n[daemon]\ndivergence_deg = -1.0\n"),
    ])
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("user.toml:3: key `daemon.divergence_deg`"),
        "{text}"
    );
}

#[test]
fn a_syntax_error_points_into_its_own_file() {
    let err = merge(&[layer("bad.toml", "[daemon\n")]).unwrap_err();
    let text = err.to_string();
    assert!(text.starts_with("bad.toml: "), "{text}");
    assert!(text.contains("[daemon"), "{text}");
}
