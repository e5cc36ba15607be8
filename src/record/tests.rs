//! Recordings written and read back: round trips of every frame format,
//! what the mcap crate sees in the file, damage with its offset, playback,
//! and dataset export/import.

use std::path::Path;

use visroad_camera::{Frame, FrameSource, PixelFormat};

use super::export::{ExportOptions, export};
use super::import::import;
use super::*;
use crate::config::{Config, ConfigSource, DEFAULT_TOML};
use crate::dataset::{Dataset, DatasetWriter};

fn config() -> Config {
    Config::embedded().unwrap()
}

fn small_config() -> Config {
    let text = DEFAULT_TOML
        .replace("width = 640", "width = 220")
        .replace("height = 480", "height = 165");
    Config::from_toml(&text, ConfigSource::Embedded).unwrap()
}

fn info() -> RecordingInfo {
    RecordingInfo::new(DEFAULT_TOML, "test", 30.0, ["a".into(), "b".into()])
}

fn frame(format: PixelFormat, seq: u64, t_ns: u64, width: u32, height: u32) -> Frame {
    let len = format.frame_len(width, height).unwrap_or(0);
    Frame {
        seq,
        t_ns,
        format,
        width,
        height,
        data: (0..len).map(|i| (i as u64 * 7 + seq) as u8).collect(),
    }
}

/// Where the configuration text in the metadata record ends.
fn after_config(bytes: &[u8]) -> usize {
    let tail = DEFAULT_TOML.trim_end().as_bytes();
    let tail = &tail[tail.len() - 40..];
    bytes
        .windows(tail.len())
        .position(|w| w == tail)
        .expect("the configuration text is in the metadata record")
        + tail.len()
}

fn jpeg(seq: u64) -> Frame {
    let (w, h) = (32u16, 16u16);
    let gray: Vec<u8> = (0..w as usize * h as usize)
        .map(|i| (i as u64 + seq * 5) as u8)
        .collect();
    let mut data = Vec::new();
    jpeg_encoder::Encoder::new(&mut data, 80)
        .encode(&gray, w, h, jpeg_encoder::ColorType::Luma)
        .unwrap();
    Frame {
        seq,
        t_ns: 0,
        format: PixelFormat::Mjpeg,
        width: 32,
        height: 16,
        data,
    }
}

/// cam0 gray, cam1 YUYV, 40 frames each at 30 fps with a gap in cam1's
/// sequence, and joints every other frame.
fn write_sample(path: &Path) -> (Vec<Frame>, Vec<Frame>, Vec<JointSample>) {
    let mut w = RecordingWriter::create(path, &config().record, &info(), false).unwrap();
    let names: Vec<String> = ["waist", "shoulder", "elbow"].map(String::from).to_vec();
    let (mut f0, mut f1, mut js) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..40u64 {
        let t = 5_000_000_000 + k * 33_333_333;
        let a = frame(PixelFormat::Gray8, k, t, 16, 8);
        let b = frame(
            PixelFormat::Yuyv,
            if k < 20 { k } else { k + 1 },
            t + 2_000_000,
            16,
            8,
        );
        w.write_frame(0, &a).unwrap();
        w.write_frame(1, &b).unwrap();
        f0.push(a);
        f1.push(b);
        if k % 2 == 0 {
            let s = JointSample {
                t_ns: t,
                names: names.clone(),
                deg: vec![k as f64, -(k as f64) / 2.0, 30.0],
            };
            w.write_joints(s.t_ns, &s.names, &s.deg).unwrap();
            js.push(s);
        }
    }
    let counts = w.finish().unwrap();
    assert_eq!(counts.frames, [40, 40]);
    assert_eq!(counts.joints, 20);
    (f0, f1, js)
}

fn read_all(
    path: &Path,
) -> (
    Vec<Frame>,
    Vec<Frame>,
    Vec<JointSample>,
    Result<(), RecordError>,
) {
    let (mut f0, mut f1, mut js) = (Vec::new(), Vec::new(), Vec::new());
    let mut r = match RecordingReader::open(path) {
        Ok(r) => r,
        Err(e) => return (f0, f1, js, Err(e)),
    };
    loop {
        match r.next_entry() {
            Ok(Some(Entry::Frame { cam: 0, frame })) => f0.push(frame),
            Ok(Some(Entry::Frame { frame, .. })) => f1.push(frame),
            Ok(Some(Entry::Joints(s))) => js.push(s),
            Ok(None) => return (f0, f1, js, Ok(())),
            Err(e) => return (f0, f1, js, Err(e)),
        }
    }
}

#[test]
fn record_then_read_gives_the_same_frames_timestamps_and_sequence_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    let (f0, f1, js) = write_sample(&path);
    let (r0, r1, rj, end) = read_all(&path);
    end.unwrap();
    assert_eq!(r0, f0);
    assert_eq!(r1, f1);
    assert_eq!(rj.len(), js.len());
    for (a, b) in rj.iter().zip(&js) {
        assert_eq!((a.t_ns, &a.names), (b.t_ns, &b.names));
        for (x, y) in a.deg.iter().zip(&b.deg) {
            assert!((x - y).abs() < 1e-9, "{x} vs {y}");
        }
    }
    let r = RecordingReader::open(&path).unwrap();
    assert_eq!(r.info().unwrap(), &info());
}

#[test]
fn playback_is_a_frame_source_that_keeps_timing_and_pairs() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    let (f0, f1, _) = write_sample(&path);
    // Paced at 4x: 39 frame periods take ~0.33 s.
    let pace = Pace::new(4.0);
    let mut a = Playback::open(&path, 0, Some(pace.clone()), false).unwrap();
    let mut b = Playback::open(&path, 1, Some(pace), false).unwrap();
    let started = std::time::Instant::now();
    let mut paired = visroad_camera::pairing::PairedSources::new(&mut a, &mut b, 16_666_667);
    let mut pairs = Vec::new();
    while let Some(p) = paired.next_pair().unwrap() {
        pairs.push(p);
    }
    let elapsed = started.elapsed().as_secs_f64();
    assert!(
        (0.3..1.5).contains(&elapsed),
        "paced playback took {elapsed} s"
    );
    assert_eq!(pairs.len(), 40);
    assert_eq!(paired.stats().seq_gaps, [0, 1]);
    for (p, (a, b)) in pairs.iter().zip(f0.iter().zip(&f1)) {
        assert_eq!(&p.frames, &[a.clone(), b.clone()]);
        assert_eq!(p.skew_ns(), 2_000_000);
    }
    drop(paired);
    assert!(a.next_frame().unwrap().is_none());
}

#[test]
fn mjpeg_and_rgb_frames_round_trip() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    let mut w = RecordingWriter::create(&path, &config().record, &info(), false).unwrap();
    let mut sent = Vec::new();
    for k in 0..5u64 {
        let mut j = jpeg(k);
        j.t_ns = 1_000 + k * 1_000;
        let rgb = frame(PixelFormat::Rgb8, k, j.t_ns, 4, 3);
        w.write_frame(0, &j).unwrap();
        w.write_frame(1, &rgb).unwrap();
        sent.push((j, rgb));
    }
    // A camera cannot change format mid-recording.
    let e = w
        .write_frame(1, &frame(PixelFormat::Gray8, 9, 99_000, 4, 3))
        .unwrap_err();
    assert!(e.to_string().contains("changed"), "{e}");
    w.finish().unwrap();
    let (r0, r1, _, end) = read_all(&path);
    end.unwrap();
    assert_eq!(r1, sent.iter().map(|s| s.1.clone()).collect::<Vec<_>>());
    for (got, (want, _)) in r0.iter().zip(&sent) {
        assert_eq!(
            (got.seq, got.t_ns, got.format, got.width, got.height),
            (want.seq, want.t_ns, want.format, 32, 16)
        );
        // The encoder wrote its tables, so nothing was inserted.
        assert_eq!(got.data, want.data);
        assert_eq!(
            crate::vision::to_gray(got).unwrap(),
            crate::vision::to_gray(want).unwrap()
        );
    }
}

#[test]
fn the_mcap_crate_sees_the_channels_and_schemas() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    write_sample(&path);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().unwrap();
            (
                c.topic.clone(),
                c.message_encoding.clone(),
                s.name.clone(),
                s.encoding.clone(),
            )
        })
        .collect();
    topics.sort();
    let t = |a: &str, b: &str, c: &str, d: &str| (a.into(), b.into(), c.into(), d.into());
    assert_eq!(
        topics,
        vec![
            t("/cam0/frame_meta", "json", FRAME_META_SCHEMA, "jsonschema"),
            t("/cam0/image", "protobuf", "foxglove.RawImage", "protobuf"),
            t("/cam1/frame_meta", "json", FRAME_META_SCHEMA, "jsonschema"),
            t("/cam1/image", "protobuf", "foxglove.RawImage", "protobuf"),
            t("/joints", "protobuf", "foxglove.JointStates", "protobuf"),
        ]
    );
    let stats = summary.stats.unwrap();
    assert_eq!(stats.message_count, 40 * 4 + 20);
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "lz4"));
    assert_eq!(summary.metadata_indexes.len(), 1);
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(meta.name, METADATA_NAME);
    assert_eq!(meta.metadata["config"], DEFAULT_TOML);
    assert_eq!(meta.metadata["version"], env!("CARGO_PKG_VERSION"));
    let n = mcap::MessageStream::new(&bytes).unwrap().count();
    assert_eq!(n as u64, stats.message_count);
}

#[test]
fn log_times_are_on_the_wall_clock_and_playback_gives_back_the_monotonic_stamps() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    let before = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as i64;
    let (cam0, _, _) = write_sample(&path);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    let offset: i64 = meta.metadata[LOG_OFFSET_KEY].parse().unwrap();
    // The sample's stamps are small monotonic values: log time is the stamp
    // plus the offset, which is the wall clock minus the uptime, give or
    // take the time the test took.
    let stats = summary.stats.unwrap();
    let first = cam0[0].t_ns as i64;
    assert_eq!(stats.message_start_time as i64, first + offset);
    let uptime = visroad_camera::clock::monotonic_ns() as i64;
    assert!(
        (offset + uptime - before).abs() < 60_000_000_000,
        "offset {offset}"
    );
    // 2025-01-01T00:00:00Z: Foxglove's timeline shows this century.
    assert!(offset + uptime > 1_735_689_600_000_000_000);
    let (frames, _, _, end) = read_all(&path);
    end.unwrap();
    assert_eq!(frames, cam0);
}

#[test]
fn a_truncated_file_names_the_offset_and_keeps_what_was_read() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    let mut cfg = config().record;
    cfg.chunk_size_kib = 64; // many chunks, so a cut leaves some whole
    let mut w = RecordingWriter::create(&path, &cfg, &info(), false).unwrap();
    for k in 0..60u64 {
        w.write_frame(0, &frame(PixelFormat::Gray8, k, 1_000 + k, 120, 100))
            .unwrap();
    }
    w.finish().unwrap();
    let full = std::fs::read(&path).unwrap();
    // Two thirds into the frames, whatever the size of the configuration text.
    let after_config = after_config(&full);
    let cut = after_config + (full.len() - after_config) * 2 / 3;
    std::fs::write(&path, &full[..cut]).unwrap();
    let (r0, _, _, end) = read_all(&path);
    let e = end.unwrap_err();
    let msg = e.to_string();
    assert!(e.is_damage(), "{msg}");
    assert!(
        msg.contains("rec.mcap") && msg.contains("truncated"),
        "{msg}"
    );
    assert!(msg.contains(&format!("at byte {cut} of {cut}")), "{msg}");
    assert!(
        r0.len() >= 20 && r0.len() < 60,
        "{} frames readable",
        r0.len()
    );
    assert!(r0.iter().enumerate().all(|(k, f)| f.seq == k as u64));
    // Played back with salvage, the readable frames come out and the stream ends.
    let mut p = Playback::open(&path, 0, None, true).unwrap();
    let n = std::iter::from_fn(|| p.next_frame().unwrap()).count();
    assert_eq!(n, r0.len());
    assert!(p.damage().is_some());
    // Without salvage it is an error naming the file.
    let mut p = Playback::open(&path, 0, None, false).unwrap();
    let e = loop {
        match p.next_frame() {
            Ok(Some(_)) => {}
            Ok(None) => panic!("damage not reported"),
            Err(e) => break e.to_string(),
        }
    };
    assert!(e.contains("truncated"), "{e}");
}

#[test]
fn a_corrupt_chunk_is_an_error_with_its_offset() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    write_sample(&path);
    let clean = std::fs::read(&path).unwrap();
    // The metadata record holds the whole configuration text; the chunk, its
    // message indexes and the summary follow it. Where each lies moves with
    // the version string in the metadata, so corrupt spots all across them:
    // wherever the damage falls it is reported as damage at an offset, never
    // as a message that fails to decode, never not at all.
    let start = after_config(&clean);
    for mid in (start..clean.len() - 64).step_by(61) {
        let mut bytes = clean.clone();
        for b in &mut bytes[mid..mid + 64] {
            *b ^= 0x5A;
        }
        std::fs::write(&path, &bytes).unwrap();
        let (_, _, _, end) = read_all(&path);
        let msg = end.expect_err(&format!("corrupted at {mid}")).to_string();
        assert!(
            msg.contains("rec.mcap") && msg.contains("at byte "),
            "corrupted at {mid}: {msg}"
        );
    }
    // Not an MCAP at all.
    std::fs::write(&path, b"hello").unwrap();
    let e = match RecordingReader::open(&path) {
        Ok(mut r) => r.next_entry().unwrap_err(),
        Err(e) => e,
    };
    assert!(e.to_string().contains("rec.mcap"), "{e}");
    let missing = RecordingReader::open(&tmp.path().join("none.mcap"))
        .err()
        .unwrap();
    assert!(missing.to_string().contains("none.mcap"), "{missing}");
}

#[test]
fn a_string_length_past_its_record_is_damage_not_a_huge_allocation() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    write_sample(&path);
    let mut bytes = std::fs::read(&path).unwrap();
    // The metadata record follows the 8-byte magic and the header record;
    // its first field is the name's u32 length. The fuzzer's input declared
    // almost 4 GiB there, which the mcap crate would reserve before reading.
    let header_len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    let meta = 8 + 9 + header_len;
    assert_eq!(bytes[meta], 0x0C, "the metadata record");
    bytes[meta + 9..meta + 13].copy_from_slice(&0xFFFF_FF00u32.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let e = match RecordingReader::open(&path) {
        Ok(mut r) => r.next_entry().unwrap_err(),
        Err(e) => e,
    };
    assert!(e.is_damage(), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("rec.mcap") && msg.contains("at byte ") && msg.contains("4294967040 bytes"),
        "{msg}"
    );
}

#[test]
fn an_existing_file_is_kept_unless_overwriting() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    std::fs::write(&path, b"keep").unwrap();
    let e = RecordingWriter::create(&path, &config().record, &info(), false)
        .err()
        .unwrap();
    assert!(e.to_string().contains("--force"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), b"keep");
    assert!(RecordingWriter::create(&path, &config().record, &info(), true).is_ok());
}

fn write_dataset(root: &Path, n: u64) {
    let w = DatasetWriter::create(root, false, false).unwrap();
    for i in 0..n {
        let img = |c: u8| {
            visroad_camera::GrayImage::from_vec(
                220,
                165,
                (0..220 * 165)
                    .map(|p| (p as u64 * 3 + i + c as u64) as u8)
                    .collect(),
            )
            .unwrap()
        };
        w.write_pair(i, &[img(0), img(1)], None).unwrap();
    }
    w.finish(
        (0..n).collect(),
        (0..n).map(|i| vec![i as f64 * 1.5, -10.0, 20.25]).collect(),
    )
    .unwrap();
}

fn opts() -> ExportOptions {
    ExportOptions {
        label: super::export::LabelMode::Interpolated {
            max_sigma_deg: 1e9,
            timing_ns: 0,
        },
        overwrite: false,
        salvage: false,
        max_label_gap_ns: 250_000_000,
    }
}

#[test]
fn dataset_import_then_export_reproduces_frames_and_labels() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small_config();
    let (src, rec, out) = (
        tmp.path().join("src"),
        tmp.path().join("r.mcap"),
        tmp.path().join("out"),
    );
    write_dataset(&src, 12);
    let counts = import(&src, &cfg, DEFAULT_TOML, &rec, 30.0, false, &|_, _| {}).unwrap();
    assert_eq!(counts.frames, [12, 12]);
    let report = export(&rec, &cfg, &out, &opts(), &|_, _| {}).unwrap();
    assert_eq!((report.pairs, report.unlabeled), (12, 0));
    let (a, b) = (
        Dataset::open(&src, &cfg).unwrap(),
        Dataset::open(&out, &cfg).unwrap(),
    );
    assert_eq!(a.indices(), b.indices());
    for k in 0..12 {
        assert_eq!(a.angles(k), b.angles(k));
        for cam in 0..2 {
            assert_eq!(a.frame(cam, k).unwrap(), b.frame(cam, k).unwrap());
        }
    }
    assert_eq!(
        std::fs::read(src.join("joints.csv")).unwrap(),
        std::fs::read(out.join("joints.csv")).unwrap()
    );
}

#[test]
fn export_interpolates_labels_and_drops_pairs_outside_the_readings() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small_config();
    let path = tmp.path().join("r.mcap");
    let mut w = RecordingWriter::create(&path, &cfg.record, &info(), false).unwrap();
    let names: Vec<String> = ["waist", "shoulder", "elbow", "wrist_roll"]
        .map(String::from)
        .to_vec();
    // Readings at 0.1 s and 0.3 s; frames at 0.05, 0.1, 0.2, 0.3, 0.4 s.
    w.write_joints(100_000_000, &names, &[0.0, 10.0, -20.0, 5.0])
        .unwrap();
    for (k, t) in [50u64, 100, 200, 300, 400].iter().enumerate() {
        for cam in 0..2 {
            w.write_frame(
                cam,
                &frame(PixelFormat::Gray8, k as u64, t * 1_000_000, 220, 165),
            )
            .unwrap();
        }
    }
    w.write_joints(300_000_000, &names, &[20.0, 10.0, -40.0, 5.0])
        .unwrap();
    w.finish().unwrap();
    let out = tmp.path().join("out");
    let report = export(&path, &cfg, &out, &opts(), &|_, _| {}).unwrap();
    assert_eq!((report.pairs, report.unlabeled), (3, 2));
    assert_eq!(report.exported[1].seq, [2, 2]);
    assert!(
        tmp.path()
            .join("out")
            .join(super::export::LABELS_SIGMA_CSV)
            .is_file()
    );
    let ds = Dataset::open(&out, &cfg).unwrap();
    assert_eq!(ds.angles(0), &[0.0, 10.0, -20.0]);
    assert_eq!(ds.angles(1), &[10.0, 10.0, -30.0]);
    assert_eq!(ds.angles(2), &[20.0, 10.0, -40.0]);
    // Frames of the wrong size for the config are refused, naming both sizes.
    let e = export(
        &path,
        &config(),
        &tmp.path().join("o2"),
        &opts(),
        &|_, _| {},
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("220x165") && e.to_string().contains("640x480"),
        "{e}"
    );
}

#[test]
fn export_without_joints_or_with_other_joints_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small_config();
    let path = tmp.path().join("r.mcap");
    let mut w = RecordingWriter::create(&path, &cfg.record, &info(), false).unwrap();
    w.write_frame(0, &frame(PixelFormat::Gray8, 0, 1000, 220, 165))
        .unwrap();
    w.finish().unwrap();
    let e = export(&path, &cfg, &tmp.path().join("o"), &opts(), &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("no /joints"), "{e}");
    let mut w = RecordingWriter::create(&path, &cfg.record, &info(), true).unwrap();
    w.write_joints(1000, &["a".to_string()], &[1.0]).unwrap();
    w.finish().unwrap();
    let e = export(&path, &cfg, &tmp.path().join("o"), &opts(), &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("`waist`"), "{e}");
}

#[test]
fn import_of_a_dataset_with_a_missing_frame_names_it() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small_config();
    let src = tmp.path().join("src");
    write_dataset(&src, 4);
    std::fs::remove_file(src.join("cam1").join("000002.png")).unwrap();
    let rec = tmp.path().join("r.mcap");
    let e = import(&src, &cfg, DEFAULT_TOML, &rec, 30.0, false, &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("cam1"), "{e}");
    assert!(!rec.exists(), "nothing is written for a bad dataset");
}

#[test]
fn jpeg_images_come_back_as_mjpeg_frames_close_to_what_was_captured() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    let mut cfg = config().record;
    cfg.images = crate::config::RecordImages::Jpeg;
    cfg.jpeg_quality = 95;
    let (w, h) = (64u32, 32u32);
    let gray = Frame {
        seq: 3,
        t_ns: 7_000_000_000,
        format: PixelFormat::Gray8,
        width: w,
        height: h,
        data: (0..w * h)
            .map(|i| ((i % w) * 3 + (i / w) * 2) as u8)
            .collect(),
    };
    let rgb = Frame {
        seq: 4,
        format: PixelFormat::Rgb8,
        data: (0..w * h)
            .flat_map(|i| [((i % w) * 4) as u8, ((i / w) * 8) as u8, 128])
            .collect(),
        ..gray.clone()
    };
    let mut writer = RecordingWriter::create(&path, &cfg, &info(), false).unwrap();
    writer.write_frame(0, &gray).unwrap();
    writer.write_frame(1, &rgb).unwrap();
    writer.finish().unwrap();
    let (f0, f1, _, end) = read_all(&path);
    end.unwrap();
    for (sent, got) in [(&gray, &f0[0]), (&rgb, &f1[0])] {
        assert_eq!(got.format, PixelFormat::Mjpeg);
        assert_eq!(
            (got.seq, got.t_ns, got.width, got.height),
            (sent.seq, sent.t_ns, sent.width, sent.height)
        );
        let back = crate::vision::to_gray(got).unwrap();
        let want = crate::vision::to_gray(sent).unwrap();
        let err: f64 = back
            .pixels()
            .iter()
            .zip(want.pixels())
            .map(|(&x, &y)| (f64::from(x) - f64::from(y)).abs())
            .sum::<f64>()
            / f64::from(w * h);
        assert!(err < 3.0, "mean luma error {err}");
    }
}

#[test]
fn cameras_are_written_as_calibrations_and_poses_foxglove_can_place() {
    use prost::Message as _;
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("rec.mcap");
    let cfg = config();
    let mut w = RecordingWriter::create(&path, &cfg.record, &info(), false).unwrap();
    w.write_cameras(1_000, &cfg.cameras).unwrap();
    w.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut seen = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        seen.push(m.channel.topic.clone());
        let schema = m.channel.schema.as_ref().unwrap().name.clone();
        if m.channel.topic == "/cam1/calibration" {
            assert_eq!(schema, "foxglove.CameraCalibration");
            let c = foxglove::CameraCalibration::decode(&m.data[..]).unwrap();
            let cam = &cfg.cameras[1];
            assert_eq!(
                (c.width, c.height, c.frame_id.as_str()),
                (cam.width, cam.height, "cam1")
            );
            assert_eq!(c.k[0], cam.focal_px);
            assert_eq!(c.k[2], f64::from(cam.width) / 2.0);
        }
        if m.channel.topic == "/tf" {
            assert_eq!(schema, "foxglove.FrameTransforms");
            let tf = foxglove::FrameTransforms::decode(&m.data[..]).unwrap();
            assert_eq!(tf.transforms.len(), cfg.cameras.len());
            for (t, cam) in tf.transforms.iter().zip(&cfg.cameras) {
                let p = t.translation.unwrap();
                assert_eq!([p.x, p.y, p.z], cam.position_m);
                let r = t.rotation.unwrap();
                let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    r.w, r.x, r.y, r.z,
                ));
                // The optical axis (z) points at the look-at point; image
                // down (y) has no upward component.
                let forward = q * nalgebra::Vector3::z();
                let want = (nalgebra::Vector3::from(cam.look_at_m)
                    - nalgebra::Vector3::from(cam.position_m))
                .normalize();
                assert!((forward - want).norm() < 1e-9, "{forward:?} vs {want:?}");
                assert!((q * nalgebra::Vector3::y()).z <= 0.0);
            }
        }
    }
    seen.sort();
    assert_eq!(seen, ["/cam0/calibration", "/cam1/calibration", "/tf"]);
}
