//! Fixture helpers shared by the test modules.

use std::path::{Path, PathBuf};
use vilcap_still::fixtures::{tiff_bytes, write_file, FixtureExif, FixtureImage, TiffFixture};
use vilcap_still::{LoadOptions, StillUse, WatchOptions};

pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

/// The shot most tests use: 1/125 s, ISO 200, f/8, 2024-05-01 10:00:00.125.
pub fn shot() -> FixtureExif {
    FixtureExif::shot(1.0 / 125.0, 200, 8.0, "2024:05:01 10:00:00", "125")
}

pub fn fixture(image: FixtureImage, exif: Option<FixtureExif>) -> TiffFixture {
    TiffFixture { image, width: 16, height: 12, exif }
}

/// Writes a TIFF fixture to `dir/name` and returns its path.
pub fn put(dir: &Path, name: &str, f: &TiffFixture) -> PathBuf {
    let path = dir.join(name);
    write_file(&path, &tiff_bytes(f).expect("fixture encodes")).expect("fixture written");
    path
}

pub fn put_bytes(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    write_file(&path, bytes).expect("fixture written");
    path
}

/// A sequence step shot: DNG-like CFA with the given exposure and time (10:00:SS.100).
pub fn step_shot(exposure_secs: f64, second: u32) -> TiffFixture {
    fixture(
        FixtureImage::DngCfa12,
        Some(FixtureExif::shot(exposure_secs, 100, 8.0, &format!("2024:05:01 10:00:{second:02}"), "100")),
    )
}

pub fn multiplexed() -> LoadOptions {
    LoadOptions { usage: StillUse::Multiplexed, ..LoadOptions::default() }
}

pub fn plain() -> LoadOptions {
    LoadOptions { usage: StillUse::Plain, ..LoadOptions::default() }
}

/// Fast polling for tests; real-time bounds in the tests keep a wide margin over these.
pub fn quick_watch(load: LoadOptions) -> WatchOptions {
    WatchOptions { load, poll_interval_secs: 0.01, settle_secs: 0.05, ..WatchOptions::default() }
}
