use super::super::{BayerPattern, FrameStamp, RawFrame, SensorError, SensorModel};
use super::flat;
use vilcap_api::{ClockTime, PixelFormat};

fn stamp() -> FrameStamp {
    FrameStamp {
        camera: "cam0".into(),
        sequence_number: 3,
        exposure_start: ClockTime { nanos: 1_000 },
        received: ClockTime { nanos: 9_000 },
        device_timestamp_secs: None,
    }
}

#[test]
fn frame_metadata_is_the_models_truth() {
    let model = SensorModel { gain_db: 6.0, bayer: Some(BayerPattern::Rggb), ..SensorModel::reference() };
    let raw = model.expose(&flat(6, 4, 1e4), 0.02, 1, 1).unwrap();
    let frame = model.to_frame(&raw, stamp()).unwrap();
    assert_eq!(frame.meta.pixel_format, PixelFormat::BayerRggb16);
    assert_eq!(frame.meta.bit_depth, 12);
    assert_eq!(frame.meta.pedestal_counts, 64.0);
    assert_eq!(frame.meta.exposure_secs, 0.02);
    assert_eq!(frame.meta.gain_db, 6.0);
    assert_eq!((frame.meta.width, frame.meta.height), (6, 4));
    assert_eq!(frame.meta.camera, "cam0");
    assert_eq!(frame.samples, raw.samples);
    assert_eq!(frame.saturation_counts(), model.saturation_counts());

    let mono = SensorModel::reference();
    assert_eq!(mono.to_frame(&raw, stamp()).unwrap().meta.pixel_format, PixelFormat::Mono16);
}

#[test]
fn a_raw_frame_of_the_wrong_size_is_refused() {
    let raw = RawFrame { samples: vec![0; 5], width: 2, height: 3, exposure_secs: 0.01, saturated: vec![false; 5] };
    assert!(matches!(SensorModel::reference().to_frame(&raw, stamp()), Err(SensorError::ImageSize { expected: 6, .. })));
}
