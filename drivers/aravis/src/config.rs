//! What a rig says about one Aravis camera.

/// How to reach one camera and how to stream from it.
#[derive(Debug, Clone, PartialEq)]
pub struct AravisConfig {
    /// The rig's name for this camera (in errors and frame metadata).
    pub name: String,
    /// Device id (`<vendor>-<serial>`, as `arv-tool-0.8` lists it), physical id, or
    /// IP address. `None` opens the first camera discovery finds. On loopback, where
    /// there is no broadcast, only an address reaches a camera.
    pub device: Option<String>,
    /// Buffers in the stream's pool. A grab waits for one frame at a time, so a few
    /// cover a frame still in flight after a timeout without an underrun.
    pub buffer_count: usize,
    /// Let Aravis receive GigE Vision stream packets through a packet (PF_PACKET)
    /// socket. Faster on real links but needs CAP_NET_RAW; against
    /// `arv-fake-gv-camera-0.8` on loopback it receives nothing, so off by default.
    pub packet_socket: bool,
    /// Ask the camera to resend lost stream packets. The fake camera never resends,
    /// and a frame it cannot complete comes back as `IncompleteFrame` either way.
    pub packet_resend: bool,
    /// Counts the camera adds to every sample (its black level), for `FrameMeta`.
    pub pedestal_counts: f64,
}

impl AravisConfig {
    pub fn new(name: impl Into<String>, device: Option<String>) -> Self {
        AravisConfig {
            name: name.into(),
            device,
            buffer_count: 4,
            packet_socket: false,
            packet_resend: true,
            pedestal_counts: 0.0,
        }
    }
}
