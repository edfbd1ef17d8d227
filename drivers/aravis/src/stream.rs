//! One acquisition: the camera in software-trigger mode, a stream with its pool of
//! buffers, and a grab that triggers one exposure and waits for exactly its frame.
//!
//! Why a trigger and not free running: the engine sets the exposure, shows a pattern
//! and then grabs; a free-running stream would hand back a frame exposed before the
//! pattern (or with the previous exposure) from its queue. With a software trigger,
//! the frame a grab returns was exposed after the grab began, with the settings then.
//!
//! Every buffer a grab takes goes back to the pool, whatever its fate. A buffer whose
//! frame started before this grab's trigger answers an earlier grab that already
//! failed with a timeout: it is counted (`stale_discarded`) and skipped, so a late
//! frame is never passed off as a new one.

use crate::config::AravisConfig;
use crate::error::AravisError;
use crate::frame_id::FrameIdUnwrapper;
use crate::pixel::{self, FormatEntry};
use aravis::glib::prelude::*;
use aravis::prelude::*;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// What a stream has seen, for diagnosis and for tests that account for every grab.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStatistics {
    /// Grabs that returned a frame.
    pub frames: u64,
    /// Grabs that ended with `IncompleteFrame`.
    pub incomplete: u64,
    /// Grabs that ended with `FrameTimeout`.
    pub timeouts: u64,
    /// Grabs that ended with `MalformedFrame`.
    pub malformed: u64,
    /// Late frames of earlier, failed grabs, skipped.
    pub stale_discarded: u64,
    /// Frames triggered by `start_stream` itself to open the stream (GigE Vision).
    pub priming: u64,
    /// Aravis's own counts since the stream was primed: buffers completed, failed
    /// (incomplete), and frames lost because no buffer was free.
    pub aravis_completed: u64,
    pub aravis_failures: u64,
    pub aravis_underruns: u64,
}

/// A complete frame, read out of its buffer.
pub(crate) struct RawFrame {
    pub frame_id: u64,
    pub device_timestamp_ns: u64,
    pub width: u32,
    pub height: u32,
    pub entry: FormatEntry,
    pub samples: Vec<u16>,
}

pub(crate) struct Acquisition {
    stream: aravis::Stream,
    ids: FrameIdUnwrapper,
    stats: StreamStatistics,
    /// Aravis's counts when priming ended, so the statistics cover grabs only.
    baseline: (u64, u64, u64),
}

/// Twice the payload (packet headers and the kernel's own accounting), at least 1 MiB.
fn socket_buffer_bytes(payload: usize) -> i32 {
    payload.saturating_mul(2).max(1 << 20).min(i32::MAX as usize) as i32
}

fn wall_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

impl Acquisition {
    /// Put the camera in software-trigger mode, open the stream with its pool, start
    /// acquiring, and (GigE Vision) prime the stream with one frame no grab sees.
    /// `prime_bound_secs` bounds the wait for that frame.
    ///
    /// Why prime: Aravis 0.8 sizes the stream socket's receive buffer only when a
    /// frame's first packet arrives, so the first frame of a stream lands in the
    /// system's default buffer (rmem_default, ~208 KiB): a larger frame overflows it
    /// whenever the receiving thread falls behind (seen on a loaded host with a 1 MiB
    /// frame). The priming frame takes that risk instead of the first grab.
    pub fn start(camera: &aravis::Camera, config: &AravisConfig, prime_bound_secs: f64) -> Result<Self, AravisError> {
        let mut acquisition = Self::open(camera, config)?;
        if camera.is_gv_device() {
            if let Err(e) = acquisition.prime(camera, &config.name, prime_bound_secs) {
                let _ = acquisition.stop(camera, &config.name);
                return Err(e);
            }
        }
        Ok(acquisition)
    }

    fn prime(&mut self, camera: &aravis::Camera, name: &str, bound_secs: f64) -> Result<(), AravisError> {
        camera.software_trigger().map_err(|e| AravisError::from_glib(name, "TriggerSoftware (priming)", &e))?;
        let bound = Duration::from_secs_f64(bound_secs.clamp(0.0, 86_400.0));
        // Whole or not, the frame has done its work; one that never comes is the first
        // grab's stale frame to skip.
        if let Some(buffer) = self.stream.timeout_pop_buffer(bound.as_micros() as u64) {
            self.recycle(buffer);
        }
        self.stats.priming += 1;
        self.baseline = self.stream.statistics();
        Ok(())
    }

    fn open(camera: &aravis::Camera, config: &AravisConfig) -> Result<Self, AravisError> {
        let name = config.name.as_str();
        let glib = |op: &'static str| move |e: aravis::glib::Error| AravisError::from_glib(name, op, &e);
        camera.set_trigger("Software").map_err(glib("set software trigger"))?;
        camera.set_acquisition_mode(aravis::AcquisitionMode::Continuous).map_err(glib("set AcquisitionMode"))?;
        if camera.is_gv_device() {
            let options = if config.packet_socket {
                aravis::GvStreamOption::NONE
            } else {
                aravis::GvStreamOption::PACKET_SOCKET_DISABLED
            };
            camera.gv_set_stream_options(options);
        }
        let payload = camera.payload().map_err(glib("read PayloadSize"))? as usize;
        let stream = camera.create_stream().map_err(glib("create stream"))?;
        if let Some(gv) = stream.downcast_ref::<aravis::GvStream>() {
            // A receive buffer that holds a whole frame even when the host is slow to
            // read it. Not `Auto`: in Aravis 0.8.26 that sets the buffer to the payload
            // alone, and a small ROI's few hundred bytes then drop the frame's last
            // packets on loopback. The kernel caps the request at net.core.rmem_max.
            gv.set_socket_buffer(aravis::GvStreamSocketBuffer::Fixed);
            gv.set_socket_buffer_size(socket_buffer_bytes(payload));
            gv.set_packet_resend(if config.packet_resend {
                aravis::GvStreamPacketResend::Always
            } else {
                aravis::GvStreamPacketResend::Never
            });
        }
        for _ in 0..config.buffer_count.max(2) {
            stream.push_buffer(aravis::Buffer::new_allocate(payload));
        }
        camera.start_acquisition().map_err(glib("AcquisitionStart"))?;
        Ok(Acquisition {
            stream,
            ids: FrameIdUnwrapper::new(),
            stats: StreamStatistics::default(),
            baseline: (0, 0, 0),
        })
    }

    pub fn stop(self, camera: &aravis::Camera, name: &str) -> Result<(), AravisError> {
        let result = camera.stop_acquisition().map_err(|e| AravisError::from_glib(name, "AcquisitionStop", &e));
        // Dropping the stream stops its receiving thread and frees the pool.
        drop(self.stream);
        result
    }

    pub fn statistics(&self) -> StreamStatistics {
        let (completed, failures, underruns) = self.stream.statistics();
        let (c0, f0, u0) = self.baseline;
        StreamStatistics {
            aravis_completed: completed.saturating_sub(c0),
            aravis_failures: failures.saturating_sub(f0),
            aravis_underruns: underruns.saturating_sub(u0),
            ..self.stats
        }
    }

    /// Give a buffer back to the pool with its arrival time and id cleared: Aravis
    /// sets them from the leader packet, so a buffer whose leader is lost next time
    /// says 0 ("unknown"), not this frame's values.
    fn recycle(&self, buffer: aravis::Buffer) {
        buffer.set_system_timestamp(0);
        buffer.set_frame_id(0);
        self.stream.push_buffer(buffer);
    }

    /// Trigger one exposure and wait for its frame. `on_trigger` runs just before the
    /// trigger is sent (the caller reads its clock there).
    pub fn grab(
        &mut self,
        camera: &aravis::Camera,
        name: &str,
        timeout_secs: f64,
        on_trigger: impl FnOnce(),
    ) -> Result<RawFrame, AravisError> {
        // Frames already waiting answer earlier grabs that gave up on them.
        while let Some(buffer) = self.stream.try_pop_buffer() {
            self.stats.stale_discarded += 1;
            self.recycle(buffer);
        }
        if timeout_secs.is_nan() || timeout_secs < 0.0 {
            return Err(AravisError::OutOfRange {
                device: name.to_string(),
                quantity: "timeout_secs".into(),
                requested: timeout_secs,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        // Beyond a day is "wait for ever" in practice; Duration cannot hold infinity.
        let timeout = Duration::from_secs_f64(timeout_secs.min(86_400.0));
        let triggered_at_ns = wall_ns();
        on_trigger();
        let deadline = Instant::now() + timeout;
        camera.software_trigger().map_err(|e| AravisError::from_glib(name, "TriggerSoftware", &e))?;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let buffer = if left.is_zero() { None } else { self.stream.timeout_pop_buffer(left.as_micros() as u64) };
            let Some(buffer) = buffer else {
                self.stats.timeouts += 1;
                return Err(AravisError::FrameTimeout { device: name.to_string(), after_secs: timeout_secs });
            };
            let arrived_ns = buffer.system_timestamp();
            if arrived_ns != 0 && arrived_ns < triggered_at_ns {
                self.stats.stale_discarded += 1;
                self.recycle(buffer);
                continue;
            }
            let result = self.read(&buffer, name);
            self.recycle(buffer);
            match &result {
                Ok(_) => self.stats.frames += 1,
                Err(AravisError::IncompleteFrame { .. }) => self.stats.incomplete += 1,
                Err(_) => self.stats.malformed += 1,
            }
            return result;
        }
    }

    /// The buffer's frame, or why it is not one.
    fn read(&mut self, buffer: &aravis::Buffer, name: &str) -> Result<RawFrame, AravisError> {
        let raw_id = buffer.frame_id();
        let status = buffer.status();
        if status != aravis::BufferStatus::Success {
            return Err(AravisError::IncompleteFrame {
                device: name.to_string(),
                frame_id: raw_id,
                status: format!("{status:?}"),
            });
        }
        let malformed =
            |reason: String| AravisError::MalformedFrame { device: name.to_string(), frame_id: raw_id, reason };
        let payload = buffer.payload_type();
        if !matches!(payload, aravis::BufferPayloadType::Image | aravis::BufferPayloadType::ExtendedChunkData) {
            return Err(malformed(format!("payload type {payload:?} is not an image")));
        }
        let pfnc = buffer.image_pixel_format().raw();
        let entry = pixel::entry_for_pfnc(pfnc)
            .ok_or_else(|| malformed(format!("pixel format {} cannot be read", pixel::pfnc_name(pfnc))))?;
        let (width, height) = (buffer.image_width(), buffer.image_height());
        if width <= 0 || height <= 0 {
            return Err(malformed(format!("image size {width}x{height}")));
        }
        let (width, height) = (width as u32, height as u32);
        if buffer.n_parts() == 0 {
            return Err(malformed("no image part".into()));
        }
        // Part 0 is the image of a single-part payload (`image_data` needs Aravis 0.8.25
        // bindings; this crate stays at the 0.8.23 API, build-notes.md).
        let bytes = buffer.part_data(0);
        let samples = pixel::samples(&entry, width, height, &bytes).ok_or_else(|| {
            malformed(format!("{} bytes for a {width}x{height} {} image", bytes.len(), entry.genicam_name))
        })?;
        Ok(RawFrame {
            frame_id: self.ids.unwrap(raw_id),
            device_timestamp_ns: buffer.timestamp(),
            width,
            height,
            entry,
            samples,
        })
    }
}
