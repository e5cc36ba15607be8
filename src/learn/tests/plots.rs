//! The latent scatter plot: a valid PNG of the stated size, and a clear
//! error when labels and points disagree.

use super::random_points;
use crate::learn::plots::latent_scatter;

#[test]
fn latent_scatter_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    // Two-dimensional latents: the third axis is zero.
    for dim in [5, 2] {
        let x = random_points(50, dim, 41);
        let clusters: Vec<u32> = (0..50).map(|i| i % 4).collect();
        let path = dir.path().join(format!("latent_{dim}.png"));
        latent_scatter(&path, "test", &x, &clusters).unwrap();
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (900, 800));
        // Not a blank canvas: some pixels are not white.
        assert!(buf.iter().any(|&b| b != 255));
    }
    let e = latent_scatter(
        &dir.path().join("bad.png"),
        "test",
        &random_points(5, 3, 1),
        &[0, 1],
    )
    .unwrap_err();
    assert!(e.to_string().contains("2 cluster labels for 5"), "{e}");
}
