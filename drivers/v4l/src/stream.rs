//! Streaming: a pool of mmap buffers (`v4l::io::mmap::Stream`) and the grab rule that
//! hands back only frames exposed after the request (see `timing`).
//!
//! The v4l crate starts streaming (queues every buffer, `VIDIOC_STREAMON`) at the
//! first `next()`, and re-queues the previous buffer at each later one. After a failed
//! dequeue (a timeout) its bookkeeping would queue an already-queued buffer, so the
//! stream is stopped then (`VIDIOC_STREAMOFF` returns every buffer) and the next grab
//! starts it afresh. Its `Drop` panics on errors other than ENODEV, so it is dropped
//! behind `shielded`.

use crate::convert::{self, RawImage, Samples};
use crate::error::{ioctl, shielded, V4lError};
use crate::timing::{self, SequenceTracker, Stamp};
use std::time::Duration;
use v4l::buffer::{Flags, Type};
use v4l::io::mmap::Stream;
use v4l::io::traits::{CaptureStream, Stream as _};

/// The negotiated image layout (`VIDIOC_S_FMT`'s answer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    pub fourcc: [u8; 4],
    pub width: u32,
    pub height: u32,
    pub bytes_per_line: u32,
}

pub(crate) struct GrabRequest {
    pub timeout_secs: f64,
    pub exposure_secs: f64,
    /// An upper bound on the sensor's readout (one frame period), for end-of-frame stamps.
    pub readout_bound_secs: f64,
    pub layout: Layout,
}

pub(crate) struct Grabbed {
    pub samples: Samples,
    pub sequence: u64,
    pub stamp: Stamp,
    /// CLOCK_MONOTONIC when the grab was asked for.
    pub request_mono_secs: f64,
    /// The earliest the exposure can have begun, where the stamp says.
    pub earliest_start_mono_secs: Option<f64>,
}

pub(crate) struct Acquisition {
    stream: Option<Stream<'static>>,
    /// Buffers the kernel granted (it may give more than asked).
    buffers: usize,
    sequence: SequenceTracker,
    /// Fresh frames still to discard after a setting change (sensors apply late).
    pub settle_pending: u32,
}

/// How many buffers the kernel granted: `VIDIOC_QUERYBUF` answers for each index below
/// the count (the v4l crate does not say).
fn granted_buffers(device: &v4l::Device, requested: u32) -> usize {
    let mut count = 0u32;
    while count < 64 {
        // SAFETY: v4l2_buffer is a plain C struct; zeroed is a valid value, and
        // QUERYBUF reads and writes only that struct.
        let mut buf: v4l::v4l_sys::v4l2_buffer = unsafe { std::mem::zeroed() };
        buf.index = count;
        buf.type_ = Type::VideoCapture as u32;
        buf.memory = v4l::Memory::Mmap as u32;
        let r = unsafe {
            v4l::v4l2::ioctl(
                device.handle().fd(),
                v4l::v4l2::vidioc::VIDIOC_QUERYBUF,
                &mut buf as *mut _ as *mut std::os::raw::c_void,
            )
        };
        if r.is_err() {
            break;
        }
        count += 1;
    }
    if count == 0 {
        requested as usize
    } else {
        count as usize
    }
}

impl Acquisition {
    /// Allocate and map the buffers; streaming itself begins at the first grab.
    pub fn start(device: &v4l::Device, name: &str, buffer_count: u32, settle_frames: u32) -> Result<Self, V4lError> {
        let stream = ioctl(name, "VIDIOC_REQBUFS / mmap", || Stream::with_buffers(device, Type::VideoCapture, buffer_count))?;
        Ok(Acquisition {
            stream: Some(stream),
            buffers: granted_buffers(device, buffer_count),
            sequence: SequenceTracker::default(),
            settle_pending: settle_frames,
        })
    }

    pub fn buffers(&self) -> usize {
        self.buffers
    }

    /// Whether the stream is still usable (a failed restart leaves it gone).
    pub fn is_alive(&self) -> bool {
        self.stream.is_some()
    }

    /// Stop streaming so the next grab starts afresh (after a failed dequeue).
    fn restart(&mut self, name: &str) -> Result<(), V4lError> {
        self.sequence.restart();
        let Some(stream) = self.stream.as_mut() else { return Ok(()) };
        match ioctl(name, "VIDIOC_STREAMOFF", || stream.stop()) {
            Ok(()) => Ok(()),
            Err(e) => {
                self.release(name);
                Err(e)
            }
        }
    }

    fn release(&mut self, name: &str) {
        if let Some(stream) = self.stream.take() {
            // Its Drop stops again and unmaps; it panics on errors other than ENODEV.
            let _ = shielded(name, "release buffers", move || drop(stream));
        }
    }

    /// Stop streaming and release the buffers.
    pub fn stop(mut self, name: &str) -> Result<(), V4lError> {
        let stopped = match self.stream.as_mut() {
            Some(stream) => ioctl(name, "VIDIOC_STREAMOFF", || stream.stop()),
            None => Ok(()),
        };
        self.release(name);
        stopped
    }

    /// The first frame exposed after this call, or why there is none.
    pub fn grab(&mut self, name: &str, request: &GrabRequest) -> Result<Grabbed, V4lError> {
        let request_mono_secs = timing::monotonic_secs();
        let deadline = request_mono_secs + request.timeout_secs.max(0.0);
        let timeout = || V4lError::FrameTimeout { device: name.into(), after_secs: request.timeout_secs };
        let mut index = 0usize;
        loop {
            let remaining = deadline - timing::monotonic_secs();
            if remaining.is_nan() || remaining <= 0.0 {
                self.restart(name)?;
                return Err(timeout());
            }
            let Some(stream) = self.stream.as_mut() else {
                return Err(V4lError::WrongState {
                    device: name.into(),
                    operation: "grab".into(),
                    state: "the stream failed and was released".into(),
                });
            };
            let millis = (remaining * 1e3).ceil().clamp(1.0, i32::MAX as f64) as u64;
            stream.set_timeout(Duration::from_millis(millis));
            let (bytes, meta) = match stream.next() {
                Ok((bytes, meta)) => (bytes, *meta),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    let timed_out = e.kind() == std::io::ErrorKind::TimedOut;
                    let error = if timed_out { timeout() } else { V4lError::from_io(name, "VIDIOC_DQBUF", &e) };
                    self.restart(name)?;
                    return Err(error);
                }
            };
            index += 1;
            let (sequence, missed) = self.sequence.observe(meta.sequence);
            if timing::gap_is_loss(missed, index, self.buffers) {
                return Err(V4lError::LostFrames { device: name.into(), sequence, missed });
            }
            if meta.flags.contains(Flags::ERROR) {
                return Err(V4lError::CorruptFrame { device: name.into(), sequence });
            }
            let stamp = Stamp::from_buffer(meta.flags, meta.timestamp.sec, meta.timestamp.usec);
            let (exposure, readout) = (request.exposure_secs, request.readout_bound_secs);
            if !timing::is_fresh(stamp, exposure, readout, request_mono_secs, index, self.buffers) {
                continue;
            }
            if self.settle_pending > 0 {
                self.settle_pending -= 1;
                continue;
            }
            let used = meta.bytesused as usize;
            let malformed = |source| V4lError::MalformedFrame { device: name.into(), sequence, source };
            if used > bytes.len() {
                return Err(malformed(convert::ConvertError::ShortBuffer { needed: used, got: bytes.len() }));
            }
            let l = request.layout;
            let raw = RawImage { bytes: &bytes[..used], fourcc: l.fourcc, width: l.width, height: l.height, bytes_per_line: l.bytes_per_line };
            let samples = convert::convert(&raw).map_err(malformed)?;
            return Ok(Grabbed {
                samples,
                sequence,
                stamp,
                request_mono_secs,
                earliest_start_mono_secs: stamp.earliest_start_secs(exposure, readout),
            });
        }
    }
}

impl Drop for Acquisition {
    fn drop(&mut self) {
        self.release("v4l2 stream");
    }
}
