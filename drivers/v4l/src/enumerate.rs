//! Which V4L2 nodes exist and what each is (`VIDIOC_QUERYCAP`), so a rig can find its
//! camera. A machine without any `/dev/video*` simply has an empty list: that is not an
//! error. A node that cannot be opened or queried is listed with its error, since a
//! camera that is there but busy or forbidden is worth telling apart from no camera.

use crate::error::{ioctl, shielded, V4lError};
use std::path::{Path, PathBuf};
use v4l::capability::Flags;

/// What a node says it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeInfo {
    pub driver: String,
    pub card: String,
    pub bus: String,
    /// The kernel driver's version (major, minor, patch).
    pub version: (u8, u8, u8),
    /// The node's capabilities (`device_caps`), by their V4L2 names.
    pub capabilities: Vec<&'static str>,
    /// Why this driver cannot stream from the node, if it cannot.
    pub unusable: Option<String>,
}

/// One `/dev/video*` node.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoNode {
    pub path: PathBuf,
    pub info: Result<NodeInfo, V4lError>,
}

const NAMED: &[(Flags, &str)] = &[
    (Flags::VIDEO_CAPTURE, "VIDEO_CAPTURE"),
    (Flags::VIDEO_CAPTURE_MPLANE, "VIDEO_CAPTURE_MPLANE"),
    (Flags::VIDEO_OUTPUT, "VIDEO_OUTPUT"),
    (Flags::VIDEO_OUTPUT_MPLANE, "VIDEO_OUTPUT_MPLANE"),
    (Flags::VIDEO_M2M, "VIDEO_M2M"),
    (Flags::VIDEO_M2M_MPLANE, "VIDEO_M2M_MPLANE"),
    (Flags::META_CAPTURE, "META_CAPTURE"),
    (Flags::META_OUTPUT, "META_OUTPUT"),
    (Flags::READ_WRITE, "READWRITE"),
    (Flags::STREAMING, "STREAMING"),
    (Flags::EXT_PIX_FORMAT, "EXT_PIX_FORMAT"),
    (Flags::TOUCH, "TOUCH"),
];

/// The capability names set in `flags`.
pub fn capability_names(flags: Flags) -> Vec<&'static str> {
    NAMED.iter().filter(|(f, _)| flags.contains(*f)).map(|(_, n)| *n).collect()
}

/// Why this driver cannot stream from a node with these capabilities (`None`: it can).
/// It needs single-planar capture with streaming I/O, which is what the v4l crate's
/// mmap stream does.
pub fn unusable_reason(flags: Flags) -> Option<String> {
    if !flags.contains(Flags::VIDEO_CAPTURE) {
        return Some(if flags.contains(Flags::VIDEO_CAPTURE_MPLANE) {
            "multi-planar capture only; this driver streams single-planar buffers".into()
        } else if flags.contains(Flags::META_CAPTURE) {
            "a metadata node, not a video capture node (UVC cameras have one beside their video node)".into()
        } else {
            format!("no video capture capability (it has: {})", capability_names(flags).join(", "))
        });
    }
    if !flags.contains(Flags::STREAMING) {
        return Some("no streaming I/O (read()-only devices are not supported)".into());
    }
    None
}

/// Open a node and ask what it is.
pub fn identify(path: &Path, name: &str) -> Result<(v4l::Device, NodeInfo), V4lError> {
    let device = v4l::Device::with_path(path).map_err(|e| V4lError::Open {
        device: name.into(),
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let caps = ioctl(name, "VIDIOC_QUERYCAP", || device.query_caps())?;
    let info = NodeInfo {
        driver: caps.driver,
        card: caps.card,
        bus: caps.bus,
        version: caps.version,
        capabilities: capability_names(caps.capabilities),
        unusable: unusable_reason(caps.capabilities),
    };
    Ok((device, info))
}

/// Every `/dev/video*` node, sorted by path, with what it is. Empty where there is none.
pub fn enumerate() -> Result<Vec<VideoNode>, V4lError> {
    let nodes = shielded("v4l2", "list /dev/video*", v4l::context::enum_devices)?;
    let mut paths: Vec<PathBuf> = nodes.iter().map(|n| n.path().to_path_buf()).collect();
    paths.sort();
    Ok(paths
        .into_iter()
        .map(|path| {
            let name = path.display().to_string();
            let info = identify(&path, &name).map(|(_, info)| info);
            VideoNode { path, info }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_streaming_capture_node_is_usable() {
        let flags = Flags::VIDEO_CAPTURE | Flags::STREAMING | Flags::EXT_PIX_FORMAT;
        assert_eq!(unusable_reason(flags), None);
        assert_eq!(capability_names(flags), ["VIDEO_CAPTURE", "STREAMING", "EXT_PIX_FORMAT"]);
    }

    #[test]
    fn other_nodes_are_unusable_with_a_reason() {
        for (flags, why) in [
            (Flags::VIDEO_CAPTURE_MPLANE | Flags::STREAMING, "multi-planar"),
            (Flags::META_CAPTURE | Flags::STREAMING, "metadata node"),
            (Flags::VIDEO_OUTPUT | Flags::STREAMING, "VIDEO_OUTPUT"),
            (Flags::VIDEO_CAPTURE | Flags::READ_WRITE, "no streaming"),
        ] {
            let reason = unusable_reason(flags).unwrap();
            assert!(reason.contains(why), "{reason}");
        }
    }

    #[test]
    fn opening_a_missing_node_names_the_path() {
        let path = Path::new("/dev/video-vilcap-missing");
        match identify(path, "cam") {
            Err(V4lError::Open { device, path: p, .. }) => assert_eq!((device.as_str(), p.as_str()), ("cam", "/dev/video-vilcap-missing")),
            other => panic!("{:?}", other.map(|(_, i)| i)),
        }
    }
}
