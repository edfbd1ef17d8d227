//! One request, its replies: the exchange under the driver. Every request first
//! drops stale input (a late reply to an earlier request must not be taken for this
//! one's); replies are matched by ID and length, other packets skipped as stale; a
//! CRC failure is retried once; no reply within the real-time bound is a timeout.

use crate::decoder::Decoder;
use crate::packet::{Packet, StatusPacket};
use std::time::{Duration, Instant};
use vilcap_api::{DeviceError, DeviceResult, Transport};

pub(crate) struct Link {
    transport: Box<dyn Transport>,
    decoder: Decoder,
    device: String,
    reply_timeout: Duration,
}

enum Failure {
    /// A frame failed its CRC (worth one retry: line noise is usually brief).
    Crc(String),
    Other(DeviceError),
}

impl From<DeviceError> for Failure {
    fn from(e: DeviceError) -> Self {
        Failure::Other(e)
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02X}")).collect::<Vec<_>>().join(" ")
}

impl Link {
    pub fn new(transport: Box<dyn Transport>, device: &str, reply_timeout: Duration) -> Self {
        Link { transport, decoder: Decoder::new(), device: device.to_string(), reply_timeout }
    }

    fn send_fresh(&mut self, packet: &Packet) -> DeviceResult<()> {
        self.transport.discard_input()?;
        self.decoder.clear();
        self.transport.write_all(&packet.encode())
    }

    /// Send an instruction no servo answers (SYNC_WRITE).
    pub fn send(&mut self, packet: &Packet) -> DeviceResult<()> {
        self.send_fresh(packet)
    }

    /// Send `packet` and collect one status packet from each of `ids`, in order, each
    /// with `params_len` parameter bytes (an error status may carry none). A status
    /// with an error number becomes [`DeviceError::DeviceReported`]; the hardware
    /// alert bit alone does not fail the request, the caller reads it.
    pub fn transact(&mut self, packet: &Packet, ids: &[u8], params_len: usize, operation: &str) -> DeviceResult<Vec<StatusPacket>> {
        let mut last_crc = String::new();
        for _attempt in 0..2 {
            self.send_fresh(packet)?;
            match self.collect(ids, params_len, operation) {
                Ok(replies) => return self.check_errors(replies, operation),
                Err(Failure::Crc(detail)) => last_crc = detail,
                Err(Failure::Other(e)) => return Err(e),
            }
        }
        Err(DeviceError::MalformedReply {
            device: self.device.clone(),
            reply: last_crc,
            reason: format!("CRC failed twice in a row for {operation}"),
        })
    }

    fn check_errors(&self, replies: Vec<StatusPacket>, operation: &str) -> DeviceResult<Vec<StatusPacket>> {
        for r in &replies {
            if let Some(kind) = r.error.kind {
                return Err(DeviceError::DeviceReported {
                    device: self.device.clone(),
                    code: kind.code() as i64,
                    message: format!("servo ID {} refused {operation}: {}", r.id, kind.describe()),
                });
            }
        }
        Ok(replies)
    }

    fn collect(&mut self, ids: &[u8], params_len: usize, operation: &str) -> Result<Vec<StatusPacket>, Failure> {
        let deadline = Instant::now() + self.reply_timeout;
        let mut replies = Vec::with_capacity(ids.len());
        let mut buf = [0u8; 256];
        loop {
            while let Some(result) = self.decoder.next_packet() {
                let packet = match result {
                    Ok(packet) => packet,
                    Err(e) => return Err(Failure::Crc(format!("{e}; pending {}", hex(self.decoder.pending())))),
                };
                let Some(status) = StatusPacket::from_packet(&packet) else { continue };
                let fits = status.error.kind.is_some() || status.params.len() == params_len;
                // Anything else is stale (another request's late answer): skip it.
                if ids.get(replies.len()) == Some(&status.id) && fits {
                    replies.push(status);
                    if replies.len() == ids.len() {
                        return Ok(replies);
                    }
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(Failure::Other(DeviceError::Timeout {
                    device: self.device.clone(),
                    operation: format!("{operation} (replies from {} of {} servos)", replies.len(), ids.len()),
                    after_secs: self.reply_timeout.as_secs_f64(),
                }));
            }
            let n = self.transport.read_available(&mut buf, left)?;
            self.decoder.push(&buf[..n]);
        }
    }
}
