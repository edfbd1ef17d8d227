//! Each refusal, with the file, the field and the reason it names.

use crate::support::*;
use vilcap_still::fixtures::{cut_short, jpeg_bytes, tiff_bytes, FixtureExif, FixtureImage};
use vilcap_still::{load_still, read_header, ExposureSource, LoadOptions, StillError};

#[test]
fn a_jpeg_is_refused_for_a_multiplexed_sequence_as_non_linear() {
    let dir = tempdir();
    let path = put_bytes(dir.path(), "IMG_0001.JPG", &jpeg_bytes(16, 12, Some(&shot())).unwrap());
    for err in [load_still(&path, &multiplexed()).unwrap_err(), read_header(&path, &multiplexed()).unwrap_err()] {
        match &err {
            StillError::NonLinear { path: p, format, reason } => {
                assert_eq!(p, &path);
                assert_eq!(*format, "JPEG");
                assert!(reason.contains("not proportional to exposure"), "{reason}");
            }
            other => panic!("expected NonLinear, got {other:?}"),
        }
        let text = err.to_string();
        assert!(text.contains("IMG_0001.JPG") && text.contains("multiplexed"), "{text}");
    }
}

#[test]
fn a_file_without_exposure_is_refused_naming_file_field_and_why() {
    let dir = tempdir();
    // No Exif IFD at all, and an Exif IFD that has everything but ExposureTime.
    let bare = put(dir.path(), "bare.tif", &fixture(FixtureImage::Mono16, None));
    let partial = put(dir.path(), "partial.dng", &fixture(FixtureImage::DngCfa12, Some(FixtureExif { exposure: None, ..shot() })));
    let jpeg = put_bytes(dir.path(), "bare.jpg", &jpeg_bytes(16, 12, None).unwrap());
    for (path, options) in [(&bare, multiplexed()), (&partial, multiplexed()), (&jpeg, plain())] {
        let err = load_still(path, &options).unwrap_err();
        match &err {
            StillError::MissingExif { path: p, field, why } => {
                assert_eq!(p, path);
                assert_eq!(*field, "ExposureTime");
                assert!(why.contains("stated_exposure_secs"), "{why}");
            }
            other => panic!("{}: expected MissingExif, got {other:?}", path.display()),
        }
        assert!(err.to_string().contains(path.file_name().unwrap().to_str().unwrap()));
    }
}

#[test]
fn a_file_without_exposure_is_accepted_with_a_stated_exposure() {
    let dir = tempdir();
    let bare = put(dir.path(), "bare.tif", &fixture(FixtureImage::Mono16, None));
    let options = LoadOptions { stated_exposure_secs: Some(0.5), ..multiplexed() };
    let still = load_still(&bare, &options).unwrap();
    assert_eq!(still.exif.exposure_secs, 0.5);
    assert_eq!(still.exif.exposure_source, ExposureSource::Stated);
    assert_eq!(still.frame.meta.exposure_secs, 0.5);
    assert_eq!(still.exif.iso, None);
    assert_eq!(still.exif.captured_at, None);
    assert_eq!(still.frame.meta.gain_db, 0.0);
}

#[test]
fn a_stated_exposure_never_overrides_the_files_own() {
    let dir = tempdir();
    let path = put(dir.path(), "a.tif", &fixture(FixtureImage::Mono16, Some(shot())));
    let still = load_still(&path, &LoadOptions { stated_exposure_secs: Some(0.5), ..multiplexed() }).unwrap();
    assert_eq!(still.exif.exposure_secs, 1.0 / 125.0);
    assert_eq!(still.exif.exposure_source, ExposureSource::Exif);
}

#[test]
fn a_stated_exposure_that_is_not_positive_is_refused() {
    let dir = tempdir();
    let bare = put(dir.path(), "bare.tif", &fixture(FixtureImage::Mono16, None));
    let err = load_still(&bare, &LoadOptions { stated_exposure_secs: Some(0.0), ..multiplexed() }).unwrap_err();
    assert_eq!(err.cause(), "invalid-exif", "{err}");
}

#[test]
fn a_zero_exposure_or_impossible_date_is_invalid_exif() {
    let dir = tempdir();
    let zero = put(dir.path(), "zero.tif", &fixture(FixtureImage::Mono16, Some(FixtureExif { exposure: Some((0, 1)), ..shot() })));
    match load_still(&zero, &multiplexed()).unwrap_err() {
        StillError::InvalidExif { field, value, .. } => {
            assert_eq!(field, "ExposureTime");
            assert_eq!(value, "0/1");
        }
        other => panic!("{other:?}"),
    }
    let date = put(dir.path(), "date.tif", &fixture(FixtureImage::Mono16, Some(FixtureExif { date_time_original: Some("2024:02:30 10:00:00".into()), ..shot() })));
    match load_still(&date, &multiplexed()).unwrap_err() {
        StillError::InvalidExif { field, value, .. } => {
            assert_eq!(field, "DateTimeOriginal");
            assert_eq!(value, "2024:02:30 10:00:00");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_half_written_import_is_incomplete_with_the_reason() {
    let dir = tempdir();
    // Directory first, pixels after (as cameras write): the strip runs past the end.
    let cfa = tiff_bytes(&fixture(FixtureImage::DngCfa12, Some(shot()))).unwrap();
    let strip = put_bytes(dir.path(), "strip.dng", &cut_short(&cfa, cfa.len() - 10));
    match load_still(&strip, &multiplexed()).unwrap_err() {
        StillError::Incomplete { path, reason, waited_secs } => {
            assert_eq!(path, strip);
            assert!(reason.contains("strip 0") && reason.contains("past the end"), "{reason}");
            assert_eq!(waited_secs, None);
        }
        other => panic!("{other:?}"),
    }
    // Pixels first, directory last (as the tiff crate writes): the directory is missing.
    let mono = tiff_bytes(&fixture(FixtureImage::Mono16, Some(shot()))).unwrap();
    let dirless = put_bytes(dir.path(), "dirless.tif", &cut_short(&mono, mono.len() / 2));
    let err = load_still(&dirless, &multiplexed()).unwrap_err();
    assert_eq!(err.cause(), "incomplete", "{err}");
    assert!(err.to_string().contains("past the end"), "{err}");
    // A JPEG without its end marker.
    let jpeg = jpeg_bytes(16, 12, Some(&shot())).unwrap();
    let cut = put_bytes(dir.path(), "cut.jpg", &cut_short(&jpeg, jpeg.len() - 20));
    let err = load_still(&cut, &plain()).unwrap_err();
    assert!(matches!(&err, StillError::Incomplete { reason, .. } if reason.contains("end-of-image")), "{err}");
    // Never a panic, whatever the cut.
    for keep in (0..cfa.len()).step_by(37) {
        let p = put_bytes(dir.path(), "any.dng", &cut_short(&cfa, keep));
        let err = load_still(&p, &multiplexed()).unwrap_err();
        assert!(err.may_be_incomplete(), "cut at {keep}: {err}");
    }
}

#[test]
fn a_file_that_is_neither_tiff_nor_jpeg_is_unsupported() {
    let dir = tempdir();
    let path = put_bytes(dir.path(), "x.dng", b"FUJIFILMCCD-RAW 0201FF383501");
    match load_still(&path, &plain()).unwrap_err() {
        StillError::Unsupported { path: p, field, reason } => {
            assert_eq!(p, path);
            assert_eq!(field, "file format");
            assert!(reason.contains("46 55 4a 49"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let err = load_still("/nonexistent/IMG_9.dng", &multiplexed()).unwrap_err();
    assert_eq!(err.cause(), "io");
    assert!(err.to_string().contains("IMG_9.dng"));
}

#[test]
fn a_cfa_other_than_rggb_is_refused_not_mislabelled() {
    let dir = tempdir();
    let mut bytes = tiff_bytes(&fixture(FixtureImage::DngCfa12, Some(shot()))).unwrap();
    // The CFAPattern entry (tag 33422, BYTE, count 4, inline RGGB), made GRBG.
    let entry = [0x8E, 0x82, 1, 0, 4, 0, 0, 0, 0, 1, 1, 2];
    let at = bytes.windows(entry.len()).position(|w| w == entry).expect("CFAPattern entry (little-endian fixture)");
    bytes[at + 8..at + 12].copy_from_slice(&[1, 0, 2, 1]);
    let path = put_bytes(dir.path(), "grbg.dng", &bytes);
    match load_still(&path, &multiplexed()).unwrap_err() {
        StillError::Unsupported { field, reason, .. } => {
            assert_eq!(field, "CFAPattern");
            assert!(reason.contains("GRBG"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}
