//! Single tags, empty and malformed images, and detector settings.

use vilcap_apriltag::{
    tag_bitmap, AprilTagError, Detector, DetectorConfig, GrayImage, MIN_SIDE_PX,
};

fn detector() -> Detector {
    Detector::new(&DetectorConfig::default()).unwrap()
}

#[test]
fn single_tag_bitmaps_decode_to_their_ids() {
    let mut det = detector();
    for id in [0, 1, 7, 42, 299, 586] {
        let img = tag_bitmap(id).unwrap().to_gray(6).unwrap();
        assert_eq!((img.width, img.height), (60, 60));
        let found = det.detect(&img).unwrap();
        assert_eq!(found.len(), 1, "id {id}: {found:?}");
        assert_eq!((found[0].id, found[0].hamming), (id, 0));
        // The black square spans pixels 6..54 on both axes.
        for c in found[0].corners_px {
            for v in c {
                assert!(
                    (v - 6.0).abs() < 1.0 || (v - 54.0).abs() < 1.0,
                    "id {id} corner {c:?}"
                );
            }
        }
    }
}

#[test]
fn blank_images_give_no_detections() {
    let mut det = detector();
    for value in [0u8, 128, 255] {
        let img = GrayImage::filled(320, 240, value).unwrap();
        assert!(det.detect(&img).unwrap().is_empty(), "value {value}");
    }
}

#[test]
fn tiny_images_give_no_detections() {
    let mut det = detector();
    for (w, h) in [
        (0, 0),
        (1, 1),
        (0, 50),
        (MIN_SIDE_PX - 1, 40),
        (MIN_SIDE_PX, MIN_SIDE_PX),
        (11, 17),
    ] {
        let img = GrayImage::filled(w, h, 200).unwrap();
        assert!(det.detect(&img).unwrap().is_empty(), "{w}x{h}");
    }
}

#[test]
fn wrong_pixel_count_is_a_typed_error() {
    let mut det = detector();
    let img = GrayImage {
        width: 100,
        height: 80,
        pixels: vec![255; 100 * 80 - 1],
    };
    match det.detect(&img) {
        Err(AprilTagError::ImageSize {
            width: 100,
            height: 80,
            expected: 8000,
            actual: 7999,
        }) => {}
        other => panic!("expected ImageSize, got {other:?}"),
    }
    let img = GrayImage {
        width: 10,
        height: 10,
        pixels: vec![255; 101],
    };
    assert!(matches!(
        det.detect(&img),
        Err(AprilTagError::ImageSize { actual: 101, .. })
    ));
}

#[test]
fn bad_detector_settings_are_typed_errors() {
    let cases = [
        (
            DetectorConfig {
                quad_decimate: 0.5,
                ..Default::default()
            },
            "quad_decimate",
        ),
        (
            DetectorConfig {
                quad_decimate: f32::NAN,
                ..Default::default()
            },
            "quad_decimate",
        ),
        (
            DetectorConfig {
                quad_sigma: f32::INFINITY,
                ..Default::default()
            },
            "quad_sigma",
        ),
        (
            DetectorConfig {
                nthreads: 0,
                ..Default::default()
            },
            "nthreads",
        ),
        (
            DetectorConfig {
                decode_sharpening: -1.0,
                ..Default::default()
            },
            "decode_sharpening",
        ),
        (
            DetectorConfig {
                max_hamming: 4,
                ..Default::default()
            },
            "max_hamming",
        ),
    ];
    for (config, want) in cases {
        match Detector::new(&config) {
            Err(AprilTagError::InvalidConfig { field, .. }) => assert_eq!(field, want),
            Err(e) => panic!("{want}: wrong error {e}"),
            Ok(_) => panic!("{want}: accepted"),
        }
    }
}

/// Many detectors created, used and dropped: a double free or a use-after-free of the
/// family would crash here (and shows under valgrind/ASan if run so).
#[test]
fn detectors_can_be_created_used_and_dropped_repeatedly() {
    let img = tag_bitmap(3).unwrap().to_gray(4).unwrap();
    for _ in 0..20 {
        let mut det = detector();
        assert_eq!(det.detect(&img).unwrap().len(), 1);
        assert_eq!(det.detect(&img).unwrap()[0].id, 3);
    }
}

#[test]
fn detector_moves_to_another_thread() {
    let mut det = detector();
    let img = tag_bitmap(11).unwrap().to_gray(5).unwrap();
    let ids = std::thread::spawn(move || {
        det.detect(&img)
            .unwrap()
            .iter()
            .map(|d| d.id)
            .collect::<Vec<_>>()
    })
    .join()
    .unwrap();
    assert_eq!(ids, vec![11]);
}
