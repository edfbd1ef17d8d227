//! What is shown is what is read back: exactly, for frames from the CPU.

use crate::support::*;
use vilcap_api::{ClockTime, DeviceError, FrameContent, PresentationSource, Projector, ProjectorFrame, ProjectorRead};

#[test]
fn test_pattern_reads_back_byte_for_byte() {
    let _serial = serial();
    let (mut p, _clock) = active();
    let want = pattern();
    p.show(&frame_of(&want, 7)).expect("show the test pattern");
    let (w, h, got) = p.last_readback().expect("a read-back after show");
    assert_eq!((w, h), (W, H));
    assert_same_image(&got, &want);
    assert!(!p.is_blank());
}

#[test]
fn uniform_frame_reads_back_as_rounded_levels_everywhere() {
    let _serial = serial();
    let (mut p, _clock) = active();
    // 0.5·255 = 127.5 rounds up; 0.7333·255 = 186.99; out of range clamps, NaN is dark.
    for (v, want) in [([0.2, 0.5, 0.7333], [51u8, 128, 187]), ([-0.5, 1.5, f32::NAN], [0, 255, 0])] {
        let frame = ProjectorFrame { frame_code: 3, width: W, height: H, content: FrameContent::Uniform(v) };
        p.show(&frame).expect("show a uniform frame");
        let (_, _, got) = p.last_readback().expect("a read-back after show");
        assert_eq!(got.len(), (W * H * 3) as usize);
        let wrong = got.chunks_exact(3).filter(|px| *px != want).count();
        assert_eq!(wrong, 0, "uniform {v:?}: {wrong} pixels differ from {want:?}");
    }
}

#[test]
fn blank_reads_back_all_zeros_and_is_blank() {
    let _serial = serial();
    let (mut p, _clock) = active();
    p.show(&frame_of(&pattern(), 1)).expect("show the test pattern");
    assert!(!p.is_blank(), "a pattern is not blank");
    let presentation = p.blank().expect("blank");
    assert_eq!(presentation.frame_code, None);
    let (_, _, got) = p.last_readback().expect("a read-back after blank");
    assert!(got.iter().all(|&b| b == 0), "blank left {} non-zero bytes", got.iter().filter(|&&b| b != 0).count());
    assert!(p.is_blank());
    assert_eq!(p.last_readback_frame().map(|r| r.frame_code), Some(None));
}

#[test]
fn presentation_carries_the_frame_code_and_the_clock_time() {
    let _serial = serial();
    let (mut p, clock) = active();
    let t = ClockTime::from_secs_f64(12.5);
    clock.set_time(t).expect("nobody sleeps on the clock");
    let presentation = p.show(&frame_of(&pattern(), 42)).expect("show");
    assert_eq!(presentation.frame_code, Some(42));
    assert_eq!(presentation.presented_at, t);
    assert_eq!(presentation.source, PresentationSource::Estimated);
    assert_eq!(p.last_presentation(), Some(presentation));
    let r = p.last_readback_frame().expect("a read-back");
    assert_eq!((r.frame_code, r.presented_at), (Some(42), t));
}

#[test]
fn a_frame_of_the_wrong_size_is_refused_and_the_output_is_unchanged() {
    let _serial = serial();
    let (mut p, _clock) = active();
    let want = pattern();
    p.show(&frame_of(&want, 1)).expect("show the test pattern");
    let small = ProjectorFrame { frame_code: 2, width: 10, height: 10, content: FrameContent::Uniform([1.0; 3]) };
    let err = p.show(&small).expect_err("a 10x10 frame on a 259x67 projector");
    assert!(matches!(&err, DeviceError::Unsupported { what, .. } if what.contains("10x10")), "{err:?}");
    // Right size, wrong number of values.
    let short = ProjectorFrame { frame_code: 3, width: W, height: H, content: FrameContent::Pixels(vec![0.5; 12].into()) };
    let err = p.show(&short).expect_err("12 values for a whole frame");
    assert!(matches!(&err, DeviceError::Unsupported { what, .. } if what.contains("12 drive values")), "{err:?}");
    let r = p.last_readback_frame().expect("the earlier read-back");
    assert_eq!(r.frame_code, Some(1));
    assert_same_image(&r.rgb, &want);
}
