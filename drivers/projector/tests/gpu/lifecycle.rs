//! The lifecycle: no light before activation or after deactivation; adapters found,
//! or refused with a typed error.

use crate::support::*;
use std::sync::Arc;
use vilcap_api::{
    DeviceError, FrameContent, Lifecycle, LifecycleState, Projector, ProjectorFrame, ProjectorRead, Unconfigured, WallClock,
};
use vilcap_projector::{AdapterChoice, HeadlessConfig, HeadlessProjector};

fn white() -> ProjectorFrame {
    ProjectorFrame { frame_code: 9, width: W, height: H, content: FrameContent::Uniform([1.0; 3]) }
}

#[test]
fn show_before_activate_is_refused() {
    let _serial = serial();
    // The typed wrappers make this unrepresentable (Inactive hands out only &D); the
    // hooks underneath must refuse it too.
    let (mut p, _clock) = unconfigured();
    let err = p.show(&white()).expect_err("show while unconfigured");
    assert!(matches!(&err, DeviceError::WrongState { state, .. } if state == "unconfigured"), "{err:?}");
    let (mut p, _clock) = active();
    p.on_deactivate().expect("deactivate");
    let err = p.show(&white()).expect_err("show while inactive");
    assert!(matches!(&err, DeviceError::WrongState { state, .. } if state == "inactive"), "{err:?}");
    let err = p.blank().expect_err("blank while inactive");
    assert!(matches!(err, DeviceError::WrongState { .. }), "{err:?}");
}

#[test]
fn deactivation_renders_black() {
    let _serial = serial();
    let (mut p, _clock) = active();
    p.show(&white()).expect("show white");
    assert!(!p.is_blank());
    p.on_deactivate().expect("deactivate");
    assert_eq!(p.state(), LifecycleState::Inactive);
    let (_, _, rgb) = p.last_readback().expect("a read-back of the deactivation");
    assert!(rgb.iter().all(|&b| b == 0), "an inactive projector must emit no light");
    assert!(p.is_blank());
}

#[test]
fn typed_lifecycle_runs_through_and_names_the_software_adapter() {
    let _serial = serial();
    let p = HeadlessProjector::new(config(), Arc::new(WallClock::new()));
    let inactive = match Unconfigured::new(p).configure() {
        Ok(i) => i,
        Err(f) => panic!("no usable GPU adapter (CI installs Mesa's lavapipe): {}", f.error),
    };
    let adapter = inactive.adapter_info().expect("adapter after configure").clone();
    assert_eq!(adapter.device_type, wgpu::DeviceType::Cpu, "asked for a software adapter, got {adapter:?}");
    let info = inactive.info();
    assert!(info.model.contains(&adapter.name), "DeviceInfo.model {:?} should name {:?}", info.model, adapter.name);
    assert!(inactive.device().is_some() && inactive.queue().is_some());
    let mut active = inactive.activate().map_err(|f| f.error).expect("activate");
    let presentation = active.show(&white()).expect("show while active");
    assert_eq!(presentation.frame_code, Some(9));
    let inactive = active.deactivate().map_err(|f| f.error).expect("deactivate");
    inactive.finalize().map_err(|f| f.error).expect("finalize");
}

#[test]
fn no_adapter_is_a_typed_error_not_a_panic() {
    let _serial = serial();
    // An explicit backend set is kept even when WGPU_BACKEND is set (config.rs).
    let config = HeadlessConfig::new("nowhere", W, H).with_adapter(AdapterChoice::Software).with_backends(wgpu::Backends::empty());
    let mut p = HeadlessProjector::new(config, Arc::new(WallClock::new()));
    let err = p.on_configure().expect_err("no backends, so no adapter");
    assert!(matches!(&err, DeviceError::Unsupported { device, what } if device == "nowhere" && what.contains("no GPU adapter")), "{err:?}");
    assert_eq!(p.state(), LifecycleState::Unconfigured);
}

#[test]
fn a_zero_sized_projector_is_refused_at_configure() {
    let _serial = serial();
    let config = HeadlessConfig::new("flat", W, 0).with_adapter(AdapterChoice::Software);
    let mut p = HeadlessProjector::new(config, Arc::new(WallClock::new()));
    let err = p.on_configure().expect_err("a 259x0 output");
    assert!(matches!(&err, DeviceError::Limit { quantity, requested, .. } if quantity == "height_px" && *requested == 0.0), "{err:?}");
}
