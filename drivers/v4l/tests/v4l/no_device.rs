//! Without a device: enumeration is an empty list, and every way to reach a missing
//! device is a typed error naming it.

use std::path::Path;
use std::sync::Arc;
use vilcap_api::{Camera, CameraRead, Unconfigured, WallClock};
use vilcap_v4l::{V4lCamera, V4lConfig, V4lError};

fn video_nodes_exist() -> bool {
    std::fs::read_dir("/dev")
        .map(|d| d.flatten().any(|e| e.file_name().to_string_lossy().starts_with("video")))
        .unwrap_or(false)
}

#[test]
fn enumerate_is_an_empty_list_not_an_error_where_there_is_no_device() {
    let nodes = vilcap_v4l::enumerate().expect("enumeration is not an error");
    if video_nodes_exist() {
        eprintln!("this machine has /dev/video* nodes: {:?}", nodes.iter().map(|n| &n.path).collect::<Vec<_>>());
        assert!(!nodes.is_empty());
    } else {
        assert!(nodes.is_empty(), "{nodes:?}");
    }
}

#[test]
fn configuring_a_path_that_does_not_exist_is_a_typed_error_naming_the_path() {
    let path = "/dev/video-vilcap-does-not-exist";
    let cam = V4lCamera::new(V4lConfig::new("left", path), Arc::new(WallClock::new()));
    let failed = Unconfigured::new(cam).configure().expect_err("configured a missing device");
    let e = failed.error;
    assert_eq!(e.cause(), "transport", "{e}");
    assert_eq!(e.device(), "left");
    assert!(e.to_string().contains(path), "{e}");
    // The device came back unconfigured and still refuses commands, and can be configured again.
    let cam = failed.device;
    assert_eq!(cam.info().serial, path);
    let failed = cam.configure().expect_err("configured a missing device twice");
    assert_eq!(failed.error.cause(), "transport");
}

#[test]
fn the_typed_error_says_which_path_could_not_be_opened() {
    match vilcap_v4l::identify(Path::new("/dev/video-vilcap-does-not-exist"), "left") {
        Err(V4lError::Open { device, path, message }) => {
            assert_eq!(device, "left");
            assert_eq!(path, "/dev/video-vilcap-does-not-exist");
            assert!(message.contains("No such file"), "{message}");
        }
        Err(e) => panic!("{e}"),
        Ok((_, info)) => panic!("opened {info:?}"),
    }
}

#[test]
fn a_node_that_is_not_a_video_device_is_refused() {
    // /dev/null opens but answers no V4L2 ioctl.
    let cam = V4lCamera::new(V4lConfig::new("null", "/dev/null"), Arc::new(WallClock::new()));
    let e = Unconfigured::new(cam).configure().expect_err("configured /dev/null").error;
    assert_eq!(e.device(), "null");
    assert!(e.to_string().contains("VIDIOC_QUERYCAP"), "{e}");
}

#[test]
fn an_invalid_configuration_is_refused_before_any_device_is_opened() {
    let config = V4lConfig { buffer_count: 0, ..V4lConfig::new("left", "/dev/video-vilcap-does-not-exist") };
    let cam = V4lCamera::new(config, Arc::new(WallClock::new()));
    let e = Unconfigured::new(cam).configure().expect_err("accepted zero buffers").error;
    assert_eq!(e.cause(), "unsupported", "{e}");
    assert!(e.to_string().contains("buffer_count"), "{e}");
}

#[test]
fn an_unconfigured_camera_refuses_to_stream_or_grab() {
    let mut cam = V4lCamera::new(V4lConfig::new("left", "/dev/video-vilcap-does-not-exist"), Arc::new(WallClock::new()));
    assert_eq!(cam.start_stream().unwrap_err().cause(), "wrong-state");
    assert_eq!(cam.grab(0.5).unwrap_err().cause(), "wrong-state");
    assert!(!cam.is_streaming());
    assert!(matches!(cam.grab_typed(0.5), Err(V4lError::WrongState { .. })));
}
