//! Reader error cases on small (220x165) datasets written by the writer.

use std::path::Path;

use visroad_camera::GrayImage;

use super::*;
use crate::config::{Config, ConfigSource, DEFAULT_TOML};
use crate::imageio;

fn small_config() -> Config {
    let text = DEFAULT_TOML
        .replace("width = 640", "width = 220")
        .replace("height = 480", "height = 165");
    Config::from_toml(&text, ConfigSource::Embedded).unwrap()
}

fn img(w: u32, h: u32, v: u8) -> GrayImage {
    GrayImage::from_vec(w, h, vec![v; (w * h) as usize]).unwrap()
}

fn write_small(root: &Path, n: u64) {
    let w = DatasetWriter::create(root, false, true).unwrap();
    for i in 0..n {
        w.write_pair(
            i,
            &[img(220, 165, 1), img(220, 165, 2)],
            Some(&[img(220, 165, 0), img(220, 165, 255)]),
        )
        .unwrap();
    }
    w.write_background(0, &img(220, 165, 3)).unwrap();
    w.write_background(1, &img(220, 165, 3)).unwrap();
    w.finish(
        (0..n).collect(),
        (0..n).map(|i| vec![i as f64, 0.5, -1.0]).collect(),
    )
    .unwrap();
}

fn open_err(root: &Path) -> String {
    Dataset::open(root, &small_config())
        .unwrap_err()
        .to_string()
}

#[test]
fn a_written_dataset_reads_back() {
    let tmp = tempfile::tempdir().unwrap();
    write_small(tmp.path(), 4);
    let ds = Dataset::open(tmp.path(), &small_config()).unwrap();
    assert_eq!(ds.len(), 4);
    assert_eq!(ds.angles(3), &[3.0, 0.5, -1.0]);
    assert_eq!(ds.frame(1, 2).unwrap(), img(220, 165, 2));
    assert_eq!(ds.mask(1, 0).unwrap().unwrap(), img(220, 165, 255));
    assert_eq!(ds.background(0).unwrap().unwrap(), img(220, 165, 3));
}

#[test]
fn missing_frame_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    write_small(tmp.path(), 4);
    std::fs::remove_file(frame_path(tmp.path(), 1, 2)).unwrap();
    let e = open_err(tmp.path());
    assert!(
        e.contains("cam1") && e.contains("3 PNG or JPEG frames") && e.contains("4 rows"),
        "{e}"
    );
    // Same count, but the wrong stem: the listed file is missing.
    imageio::write_gray(
        &tmp.path().join("cam1").join("000099.png"),
        &img(220, 165, 0),
    )
    .unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("000002.png") && e.contains("missing"), "{e}");
}

#[test]
fn wrong_size_is_named_with_both_sizes() {
    let tmp = tempfile::tempdir().unwrap();
    write_small(tmp.path(), 3);
    imageio::write_gray(&frame_path(tmp.path(), 0, 1), &img(110, 165, 0)).unwrap();
    let e = open_err(tmp.path());
    assert!(
        e.contains("000001.png") && e.contains("110x165") && e.contains("220x165"),
        "{e}"
    );
}

#[test]
fn csv_problems_are_named_with_the_row() {
    let tmp = tempfile::tempdir().unwrap();
    write_small(tmp.path(), 3);
    let csv = tmp.path().join(JOINTS_CSV);
    std::fs::write(
        &csv,
        "index,j0_deg,j1_deg,j2_deg\n0,1,2,3\n1,1,abc,3\n2,0,0,0\n",
    )
    .unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("joints.csv:3") && e.contains("abc"), "{e}");
    std::fs::write(
        &csv,
        "index,j0_deg,j1_deg,j2_deg\n0,1,2,3\n0,1,2,3\n2,0,0,0\n",
    )
    .unwrap();
    assert!(open_err(tmp.path()).contains("duplicate index 0"));
    std::fs::write(&csv, "index,j0_deg,j1_deg\n0,1,2\n1,1,2\n2,0,0\n").unwrap();
    assert!(open_err(tmp.path()).contains("config learns 3"));
    std::fs::remove_file(&csv).unwrap();
    assert!(open_err(tmp.path()).contains("joints.csv"));
}

#[test]
fn corrupt_png_and_missing_folder_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    write_small(tmp.path(), 2);
    std::fs::write(mask_path(tmp.path(), 0, 1), b"garbage").unwrap();
    let e = open_err(tmp.path());
    assert!(e.contains("masks/cam0/000001.png"), "{e}");
    assert!(open_err(&tmp.path().join("nope")).contains("dataset folder"));
}

#[test]
fn writer_refuses_to_overwrite_without_force() {
    // A folder inside the temporary one: the writer stages beside its
    // root, and a writer dropped unfinished leaves its staging there.
    let tmp = tempfile::tempdir().unwrap();
    let ds = tmp.path().join("ds");
    write_small(&ds, 1);
    assert!(DatasetWriter::create(&ds, false, true).is_err());
    assert!(DatasetWriter::create(&ds, true, true).is_ok());
    assert!(tmp.path().join("ds.visroad-partial").is_dir());
}

fn frames_in(root: &Path) -> usize {
    std::fs::read_dir(root.join("cam0")).unwrap().count()
}

#[test]
fn force_replaces_the_whole_dataset_so_no_frame_of_the_old_one_remains() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("ds");
    write_small(&root, 5);
    std::fs::create_dir_all(root.join(".visroad-cache")).unwrap();
    let w = DatasetWriter::create(&root, true, false).unwrap();
    w.write_pair(0, &[img(220, 165, 1), img(220, 165, 2)], None)
        .unwrap();
    w.write_pair(1, &[img(220, 165, 1), img(220, 165, 2)], None)
        .unwrap();
    w.finish(vec![0, 1], vec![vec![0.0, 0.5, -1.0]; 2]).unwrap();
    assert_eq!(frames_in(&root), 2);
    assert!(!root.join(".visroad-cache").exists());
    assert_eq!(Dataset::open(&root, &small_config()).unwrap().len(), 2);
    assert!(!tmp.path().join("ds.visroad-partial").exists());
}

#[test]
fn a_run_killed_before_it_finishes_leaves_the_old_dataset_and_a_rerun_succeeds() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("ds");
    write_small(&root, 5);
    let w = DatasetWriter::create(&root, true, false).unwrap();
    w.write_pair(0, &[img(220, 165, 9), img(220, 165, 9)], None)
        .unwrap();
    drop(w); // killed: finish never runs
    assert_eq!(Dataset::open(&root, &small_config()).unwrap().len(), 5);
    assert_eq!(frames_in(&root), 5);
    let w = DatasetWriter::create(&root, true, false).unwrap();
    w.write_pair(0, &[img(220, 165, 1), img(220, 165, 2)], None)
        .unwrap();
    w.finish(vec![0], vec![vec![0.0, 0.5, -1.0]]).unwrap();
    assert_eq!(Dataset::open(&root, &small_config()).unwrap().len(), 1);
    assert!(!tmp.path().join("ds.visroad-partial").exists());
}

#[test]
fn force_refuses_a_folder_that_holds_more_than_a_dataset_and_deletes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("home");
    std::fs::create_dir_all(&root).unwrap();
    std::fs::write(root.join("thesis.tex"), "x").unwrap();
    let err = DatasetWriter::create(&root, true, true)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("\"thesis.tex\", which is not part of a dataset"),
        "{err}"
    );
    assert!(root.join("thesis.tex").exists());
}

#[test]
fn jpeg_frames_are_read_and_a_corrupt_one_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    write_small(tmp.path(), 4);
    let png = frame_path(tmp.path(), 0, 1);
    let rgb: Vec<u8> = (0..220 * 165)
        .flat_map(|i| [(i % 200) as u8, 90, 30])
        .collect();
    let mut jpeg = Vec::new();
    jpeg_encoder::Encoder::new(&mut jpeg, 90)
        .encode(&rgb, 220, 165, jpeg_encoder::ColorType::Rgb)
        .unwrap();
    std::fs::remove_file(&png).unwrap();
    let jpg = png.with_extension("jpg");
    std::fs::write(&jpg, &jpeg).unwrap();
    let cfg = small_config();
    let ds = Dataset::open(tmp.path(), &cfg).unwrap();
    assert!(matches!(
        ds.picture(0, 1).unwrap(),
        visroad_camera::Picture::Rgb(_)
    ));
    std::fs::write(&jpg, &jpeg[..jpeg.len() / 3]).unwrap();
    let ds = Dataset::open(tmp.path(), &cfg).unwrap();
    let err = ds.picture(0, 1).unwrap_err().to_string();
    assert!(err.contains("000001.jpg") && err.contains("JPEG"), "{err}");
}

#[test]
fn a_dataset_written_as_jpeg_reads_back_frames_and_backgrounds_in_colour() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("ds");
    let w = DatasetWriter::create(&root, false, false)
        .unwrap()
        .frames_as(imageio::FileFormat::Jpeg(90));
    let rgb = |v: u8| {
        let px: Vec<u8> = (0..220 * 165).flat_map(|_| [v, 40, 200]).collect();
        visroad_camera::RgbImage::from_vec(220, 165, px).unwrap()
    };
    w.write_pair(0, &[rgb(10), rgb(250)], None).unwrap();
    w.write_background(0, &rgb(100)).unwrap();
    w.write_background(1, &rgb(100)).unwrap();
    w.finish(vec![0], vec![vec![0.0, 0.5, -1.0]]).unwrap();
    assert!(frame_path(&root, 1, 0).with_extension("jpg").is_file());
    assert!(!frame_path(&root, 1, 0).is_file());
    let ds = Dataset::open(&root, &small_config()).unwrap();
    let visroad_camera::Picture::Rgb(f) = ds.picture(1, 0).unwrap() else {
        panic!("a colour JPEG frame reads as colour");
    };
    assert!(f.pixels()[0].abs_diff(250) < 6 && f.pixels()[2].abs_diff(200) < 6);
    let [b0, _] = ds.background_pair().unwrap().expect("backgrounds written");
    assert!(b0.bytes()[0].abs_diff(100) < 6, "{}", b0.bytes()[0]);
}
