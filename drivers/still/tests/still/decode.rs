//! Fixtures load with the EXIF and the samples they were written with.

use crate::support::*;
use vilcap_api::PixelFormat;
use vilcap_still::fixtures::{fixture_samples, jpeg_bytes, test_samples, FixtureExif, FixtureImage};
use vilcap_still::{load_still, read_header, CapturedAt, ExposureSource, LoadOptions};

fn expected_time() -> CapturedAt {
    CapturedAt { year: 2024, month: 5, day: 1, hour: 10, minute: 0, second: 0, nanos: 125_000_000, has_subsec: true, offset_minutes: None }
}

#[test]
fn every_raw_kind_loads_with_its_exif_format_depth_and_samples() {
    let dir = tempdir();
    // (image, format, bit depth, pedestal)
    let cases = [
        (FixtureImage::Mono8, PixelFormat::Mono8, 8, 0.0),
        (FixtureImage::Mono16, PixelFormat::Mono16, 16, 0.0),
        (FixtureImage::Rgb8, PixelFormat::Rgb16, 8, 0.0),
        (FixtureImage::Rgb16, PixelFormat::Rgb16, 16, 0.0),
        (FixtureImage::DngCfa12, PixelFormat::BayerRggb16, 12, 64.0),
        (FixtureImage::DngCfaInSubIfd14, PixelFormat::BayerRggb16, 14, 512.0),
    ];
    for (image, format, bits, pedestal) in cases {
        let f = fixture(image, Some(shot()));
        let path = put(dir.path(), &format!("{image:?}.tif"), &f);
        let still = load_still(&path, &multiplexed()).unwrap_or_else(|e| panic!("{image:?}: {e}"));
        assert_eq!(still.path, path);
        assert_eq!(still.exif.exposure_secs, 1.0 / 125.0, "{image:?}");
        assert_eq!(still.exif.exposure_source, ExposureSource::Exif);
        assert_eq!(still.exif.iso, Some(200), "{image:?}");
        assert_eq!(still.exif.f_number, Some(8.0), "{image:?}");
        assert_eq!(still.exif.captured_at, Some(expected_time()), "{image:?}");
        let m = &still.frame.meta;
        assert_eq!((m.width, m.height), (16, 12), "{image:?}");
        assert_eq!(m.pixel_format, format, "{image:?}");
        assert_eq!(m.bit_depth, bits, "{image:?}");
        assert_eq!(m.pedestal_counts, pedestal, "{image:?}");
        assert_eq!(m.exposure_secs, 1.0 / 125.0);
        // ISO 200 over the default base ISO 100 is one stop of gain.
        assert!((m.gain_db - 20.0 * 2f64.log10()).abs() < 1e-9, "{image:?}: gain {}", m.gain_db);
        assert_eq!(m.device_timestamp_secs, Some(expected_time().camera_clock_secs()));
        // The samples as written, not scaled to the container.
        assert_eq!(still.frame.samples, fixture_samples(&f), "{image:?}");
        assert!(still.frame.samples.iter().all(|&s| u32::from(s) < 1 << bits));
    }
}

#[test]
fn a_dng_white_level_is_kept_and_sets_saturation() {
    let dir = tempdir();
    let path = put(dir.path(), "cfa.dng", &fixture(FixtureImage::DngCfa12, Some(shot())));
    let still = load_still(&path, &multiplexed()).unwrap();
    assert_eq!(still.white_level, Some(4095));
    assert_eq!(still.frame.saturation_counts(), 4095);
    let sub = put(dir.path(), "sub.dng", &fixture(FixtureImage::DngCfaInSubIfd14, Some(shot())));
    let still = load_still(&sub, &multiplexed()).unwrap();
    // The raw SubIFD, not the 4x3 RGB preview in IFD0.
    assert_eq!(still.white_level, Some(16383));
    assert_eq!(still.frame.samples.len(), 16 * 12);
}

#[test]
fn time_zone_offset_and_missing_subseconds_are_read() {
    let dir = tempdir();
    let exif = FixtureExif {
        subsec_time_original: None,
        offset_time_original: Some("-05:30".into()),
        ..FixtureExif::shot(2.5, 1600, 2.8, "2023:12:31 23:59:59", "")
    };
    let path = put(dir.path(), "tz.tif", &fixture(FixtureImage::Mono16, Some(exif)));
    let still = load_still(&path, &multiplexed()).unwrap();
    let at = still.exif.captured_at.unwrap();
    assert_eq!((at.year, at.month, at.day, at.hour, at.minute, at.second), (2023, 12, 31, 23, 59, 59));
    assert!(!at.has_subsec);
    assert_eq!(at.offset_minutes, Some(-330));
    assert_eq!(at.to_string(), "2023-12-31 23:59:59-05:30");
    // Longer than a second: written as microseconds.
    assert_eq!(still.exif.exposure_secs, 2.5);
    assert_eq!(still.exif.iso, Some(1600));
    assert_eq!(still.exif.f_number, Some(2.8));
}

#[test]
fn a_jpeg_loads_for_a_plain_use_with_its_exif() {
    let dir = tempdir();
    let path = put_bytes(dir.path(), "photo.jpg", &jpeg_bytes(16, 12, Some(&shot())).unwrap());
    let still = load_still(&path, &plain()).unwrap();
    assert_eq!(still.exif.exposure_secs, 1.0 / 125.0);
    assert_eq!(still.exif.iso, Some(200));
    assert_eq!(still.exif.f_number, Some(8.0));
    assert_eq!(still.exif.captured_at, Some(expected_time()));
    let m = &still.frame.meta;
    assert_eq!((m.width, m.height, m.pixel_format, m.bit_depth), (16, 12, PixelFormat::Rgb16, 8));
    // Lossy: close to the pattern on average, not equal.
    let pattern = test_samples(16, 12, 3, 8);
    let mean_err: f64 = still.frame.samples.iter().zip(&pattern).map(|(&a, &b)| (a as f64 - b as f64).abs()).sum::<f64>() / pattern.len() as f64;
    assert!(mean_err < 40.0, "mean error {mean_err}");
}

#[test]
fn a_header_reads_the_exif_without_the_pixels() {
    let dir = tempdir();
    let path = put(dir.path(), "a.dng", &step_shot(1.0 / 60.0, 7));
    let h = read_header(&path, &LoadOptions::default()).unwrap();
    assert_eq!(h.exif.exposure_secs, 1.0 / 60.0);
    assert_eq!(h.exif.captured_at.map(|t| t.second), Some(7));
}

#[test]
fn the_fixture_binary_set_is_written_and_loads() {
    let dir = tempdir();
    let written = vilcap_still::fixtures::write_fixture_set(dir.path()).unwrap();
    assert!(written.len() >= 10);
    for name in ["mono8.tif", "mono16.tif", "rgb16.tif", "cfa12.dng", "cfa14-subifd.dng", "sequence/step_003.dng"] {
        let still = load_still(dir.path().join(name), &multiplexed()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(still.exif.exposure_secs > 0.0);
    }
    let set = vilcap_still::PhotoSet::import(dir.path().join("sequence"), multiplexed()).unwrap();
    let exposures: Vec<f64> = set.headers().unwrap().iter().map(|h| h.exif.exposure_secs).collect();
    let planned: Vec<f64> = vilcap_still::fixtures::SEQUENCE.iter().map(|s| s.0).collect();
    assert_eq!(exposures, planned);
}
