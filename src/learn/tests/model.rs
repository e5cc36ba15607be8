//! The model file: round trip, and a clear error for every kind of damage.

use std::collections::BTreeMap;
use std::path::Path;

use visroad_camera::GrayImage;

use super::random_points;
use crate::learn::calibration::{Calibration, JointCalibration};
use crate::learn::gating::{Neighbourhood, Reason, Rule};
use crate::learn::{
    AnyMethod, AnyReducer, Basis, GpSettings, HyperSettings, Isomap, LbfgsSettings, LengthScales,
    Lle, Method, Model, ModelError, PcaReducer, Pipeline, Points, Randomized, Silhouettes,
};

fn settings() -> GpSettings {
    GpSettings {
        hyper: HyperSettings {
            kind: LengthScales::Ard,
            subset: 40,
            restarts: 1,
            lbfgs: LbfgsSettings {
                max_iters: 20,
                ..Default::default()
            },
        },
        shared: true,
        variance_neighbors: 10,
        seed: 3,
    }
}

/// A small but complete model with the given reducer + GP.
pub fn small_model(reducer: AnyReducer) -> Model {
    small_model_with(AnyMethod::Pipeline(Pipeline::new(reducer, settings())))
}

/// A small but complete model with `method` fitted on it.
pub fn small_model_with(mut method: AnyMethod) -> Model {
    let n = 60;
    let feats = random_points(n, 12, 31);
    let f32s: Vec<f32> = feats.as_slice().iter().map(|&v| v as f32).collect();
    let sketch = Randomized {
        oversample: 2,
        power_iters: 1,
        seed: 1,
    };
    let basis = Basis::fit(&f32s, n, 12, 6, &sketch).unwrap();
    let y = basis.project_all(&f32s, n).unwrap();
    let angles = Points::new(
        n,
        3,
        y.rows()
            .flat_map(|r| [10.0 * r[0], 5.0 * r[1], r[0] * r[1]])
            .collect(),
    );
    method.fit(&y, &angles).unwrap();
    if let AnyMethod::Pipeline(p) = &mut method {
        // Fit-time diagnostics are not stored in the file.
        p.report = None;
        p.embedding = None;
    }
    let mut silhouettes = Silhouettes::new(5, 3);
    let fill: Vec<f32> = (0..15).map(|i| i as f32 / 15.0).collect();
    for _ in 0..n {
        silhouettes.push([&fill, &fill], 0.5);
    }
    let mut extra = BTreeMap::new();
    extra.insert(*b"TEST", vec![1, 2, 3]);
    let dims = method.inputs_used().unwrap_or(y.dim());
    let neighbourhood = Neighbourhood::new(&y, &angles, dims);
    Model {
        config_toml: "# config text\n".into(),
        backgrounds: Some([
            GrayImage::new(4, 3).into(),
            visroad_camera::RgbImage::from_vec(2, 2, (0..12).collect())
                .unwrap()
                .into(),
        ]),
        basis,
        pipeline: method,
        nodes: angles,
        silhouettes,
        neighbourhood,
        calibration: Calibration::from_joints(vec![
            JointCalibration {
                scale: 1.5,
                wide: 2.5,
            };
            3
        ])
        .unwrap(),
        extra,
    }
}

#[test]
fn every_reducer_round_trips_and_predicts_the_same() {
    for reducer in [
        AnyReducer::Pca(PcaReducer::new(3)),
        AnyReducer::Isomap(Isomap::new(3, 8)),
        AnyReducer::Lle(Lle::new(3, 8, 1e-3)),
    ] {
        assert_round_trip(reducer);
    }
}

/// A small model with `reducer` decodes to itself and predicts the same.
pub fn assert_round_trip(reducer: AnyReducer) {
    assert_model_round_trip(&small_model(reducer));
}

/// `model` decodes to itself and predicts the same.
pub fn assert_model_round_trip(model: &Model) {
    let back = Model::from_bytes(&model.to_bytes(), Path::new("m.vrm")).unwrap();
    assert_eq!(&back, model);
    let q = vec![0.1; 6];
    assert_eq!(
        back.pipeline.predict(&q).unwrap(),
        model.pipeline.predict(&q).unwrap()
    );
}

#[test]
fn the_model_reports_the_calibrated_sigma_and_a_file_without_calibration_still_loads() {
    let mut model = small_model(AnyReducer::Pca(PcaReducer::new(3)));
    let y = vec![0.1f32; 12];
    let z = model
        .basis
        .project_first(&y, model.pipeline.inputs_used())
        .unwrap();
    let raw = model.pipeline.predict(&z).unwrap();
    let p = model.predict(&y).unwrap();
    assert_eq!(p.mean, raw.mean);
    for (s, r) in p.sigma.iter().zip(&raw.sigma) {
        assert!((s - 1.5 * r).abs() < 1e-12, "{s} from {r}");
    }
    let judged = model
        .judge(
            &y,
            &Rule::from_config(&crate::config::Config::embedded().unwrap()),
        )
        .unwrap();
    assert_eq!(
        judged.prediction, p,
        "the acceptance rule sees the calibrated σ"
    );
    model.calibration = Calibration::default();
    let back = Model::from_bytes(&model.to_bytes(), Path::new("m.vrm")).unwrap();
    assert!(back.calibration.is_identity());
    assert_eq!(back.predict(&y).unwrap(), raw);
}

#[test]
fn a_damaged_calibration_is_refused_naming_its_section() {
    let mut model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    model.calibration = Calibration::from_joints(vec![
        JointCalibration {
            scale: 2.0,
            ..JointCalibration::IDENTITY
        };
        2
    ])
    .unwrap();
    let e = Model::from_bytes(&model.to_bytes(), Path::new("m.vrm")).unwrap_err();
    assert!(
        e.to_string().contains("CALI"),
        "two joints' calibration for three joints: {e}"
    );
}

#[test]
fn save_and_load_through_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.vrm");
    let model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    model.save(&path).unwrap();
    assert_eq!(Model::load(&path).unwrap(), model);
    let missing = Model::load(&dir.path().join("none.vrm")).unwrap_err();
    assert!(matches!(missing, ModelError::Io { .. }), "{missing}");
}

#[test]
fn damage_of_every_kind_is_a_clear_error() {
    let bytes = small_model(AnyReducer::Pca(PcaReducer::new(2))).to_bytes();
    let p = Path::new("m.vrm");
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x40;
    let e = Model::from_bytes(&flipped, p).unwrap_err();
    assert!(
        matches!(e, ModelError::Checksum { .. }) && e.to_string().contains("m.vrm"),
        "{e}"
    );
    let e = Model::from_bytes(&bytes[..bytes.len() - 100], p).unwrap_err();
    assert!(
        matches!(e, ModelError::Truncated { .. }) && e.to_string().contains("truncated"),
        "{e}"
    );
    let e = Model::from_bytes(&bytes[..10], p).unwrap_err();
    assert!(matches!(e, ModelError::Truncated { .. }), "{e}");
    let mut other = bytes.clone();
    other[8..12].copy_from_slice(&7u32.to_le_bytes());
    let e = Model::from_bytes(&other, p).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::Version {
                found: 7,
                supported: 3,
                ..
            }
        ),
        "{e}"
    );
    let e = Model::from_bytes(b"PNG\x89 not a model at all, no", p).unwrap_err();
    assert!(
        matches!(e, ModelError::NotAModel { .. }) && e.to_string().contains("not a visroad model"),
        "{e}"
    );
    let e = Model::from_bytes(&[], p).unwrap_err();
    assert!(matches!(e, ModelError::NotAModel { .. }), "{e}");
}

#[test]
fn a_damaged_section_with_a_valid_checksum_is_refused() {
    // Shrink the NODE section's row count but fix up the CRC: decoding must notice.
    let model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    let mut bytes = model.to_bytes();
    let pos = bytes.windows(4).position(|w| w == b"NODE").unwrap();
    let rows = pos + 4 + 8;
    bytes[rows..rows + 8].copy_from_slice(&59u64.to_le_bytes());
    let body = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..body]);
    bytes[body..].copy_from_slice(&crc.to_le_bytes());
    let e = Model::from_bytes(&bytes, Path::new("m.vrm")).unwrap_err();
    assert!(matches!(e, ModelError::Section { .. }), "{e}");
}

#[test]
fn a_file_of_before_the_gating_section_is_refused_with_what_to_do() {
    // Versions 1 and 2 had no HOOD section: the daemon could not judge a
    // goal's input with them.
    let mut bytes = small_model(AnyReducer::Pca(PcaReducer::new(2))).to_bytes();
    bytes[8..12].copy_from_slice(&2u32.to_le_bytes());
    let e = Model::from_bytes(&with_crc(bytes), Path::new("old.vrm")).unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(e, ModelError::Version { found: 2, .. })
            && text.contains("old.vrm")
            && text.contains("retrain it with `visroad train`"),
        "{text}"
    );
}

#[test]
fn gating_inputs_that_do_not_pair_with_the_nodes_are_refused() {
    // One training input fewer than training configurations.
    let mut model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    let inputs = model.neighbourhood.inputs();
    let rows: Vec<Vec<f64>> = inputs.rows().skip(1).map(<[f64]>::to_vec).collect();
    let fewer = Points::from_rows(&rows);
    model.neighbourhood = Neighbourhood::new(&fewer, &model.nodes.clone(), fewer.dim());
    let e = load_error(&model.to_bytes());
    assert!(
        e.contains("section HOOD") && e.contains("60 training configurations"),
        "{e}"
    );
}

#[test]
fn the_stored_neighbourhood_judges_as_the_fitted_one() {
    let model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    let back = Model::from_bytes(&model.to_bytes(), Path::new("m.vrm")).unwrap();
    let rule = Rule {
        max_sigma_deg: 1e9,
        neighbours: 3,
        max_spread_deg: 1e9,
        max_novelty: 2.0,
    };
    // Features whose basis coordinates are training pair 0's input (the
    // components are orthonormal), and features far from every pair's.
    let b = &model.basis;
    let z = model.neighbourhood.inputs().row(0).to_vec();
    let d = b.mean.len();
    let mut own = b.mean.clone();
    for (c, &zk) in b.components.chunks_exact(d).zip(&z) {
        for (v, &ci) in own.iter_mut().zip(c) {
            *v += zk as f32 * ci;
        }
    }
    let far: Vec<f32> = b.mean.iter().map(|m| m + 1e4).collect();
    for (y, unseen) in [(&own, false), (&far, true)] {
        let y: &[f32] = y;
        let a = model.judge(y, &rule).unwrap();
        assert_eq!(a, back.judge(y, &rule).unwrap());
        assert_eq!(
            a.refusal.map(|r| r.reason) == Some(Reason::Unseen),
            unseen,
            "{a:?}"
        );
    }
}

/// Why the bytes of a model file `m.vrm` are refused.
fn load_error(bytes: &[u8]) -> String {
    Model::from_bytes(bytes, Path::new("m.vrm"))
        .unwrap_err()
        .to_string()
}

/// `bytes` with its checksum recomputed, as a crafted file would have.
fn with_crc(mut bytes: Vec<u8>) -> Vec<u8> {
    let body = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..body]);
    bytes[body..].copy_from_slice(&crc.to_le_bytes());
    bytes
}

#[test]
fn a_nan_in_the_basis_is_refused_even_with_a_valid_checksum() {
    let model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    let mut bytes = model.to_bytes();
    let pos = bytes.windows(4).position(|w| w == b"BASE").unwrap();
    // Tag, section length, then the mean's length and its first f32.
    let first = pos + 4 + 8 + 8;
    bytes[first..first + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = load_error(&with_crc(bytes));
    assert!(
        e.contains("section BASE") && e.contains("PCA basis mean: value 0 is NaN"),
        "{e}"
    );
}

#[test]
fn a_section_given_twice_is_refused() {
    let model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    let mut bytes = model.to_bytes();
    bytes.truncate(bytes.len() - 4);
    // Append a second TEST section and fix up the payload length.
    bytes.extend_from_slice(b"TEST");
    bytes.extend_from_slice(&1u64.to_le_bytes());
    bytes.push(9);
    let payload = u64::from_le_bytes(bytes[16..24].try_into().unwrap());
    bytes[16..24].copy_from_slice(&(payload + 13).to_le_bytes());
    bytes.extend_from_slice(&[0; 4]);
    let e = load_error(&with_crc(bytes));
    assert!(e.contains("section TEST: appears twice"), "{e}");
}

#[test]
fn training_configurations_far_outside_the_arm_limits_are_refused() {
    let arm = crate::config::Config::embedded().unwrap().arm;
    let mut model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    let n = model.nodes.len();
    let mut q = vec![0.0; n * 3];
    model.nodes = Points::new(n, 3, q.clone());
    model.check_nodes(&arm, Path::new("m.vrm")).unwrap();
    q[3 * 5 + 1] = 1e200;
    model.nodes = Points::new(n, 3, q);
    let e = model
        .check_nodes(&arm, Path::new("m.vrm"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("section NODE") && e.contains("configuration 5: joint 1 = 1e200"),
        "{e}"
    );
}

#[test]
fn a_failed_save_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    // A folder where the model should go: the rename onto it fails.
    let path = dir.path().join("m.vrm");
    std::fs::create_dir(&path).unwrap();
    let model = small_model(AnyReducer::Pca(PcaReducer::new(2)));
    assert!(matches!(model.save(&path), Err(ModelError::Write { .. })));
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "{left:?}");
}
