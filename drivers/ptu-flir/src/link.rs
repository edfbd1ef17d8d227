//! One request, one reply, kept in step. Before each command the input is flushed, so
//! a banner or a reply that came too late cannot be read as this command's answer;
//! non-reply lines are skipped. After a timeout the link counts as out of step (the
//! late reply may still be on its way) and the next request first resynchronises: it
//! sends `V` and skips everything up to the version text it read at configuration,
//! which no other reply can be mistaken for.

use crate::protocol::{command_text, format_command, Delimiter};
use crate::reply::{parse_line, Line, LineReader, Reply};
use std::time::{Duration, Instant};
use vilcap_api::{DeviceError, DeviceResult, Transport};

pub struct Link {
    device: String,
    transport: Option<Box<dyn Transport>>,
    reader: LineReader,
    pub delimiter: Delimiter,
    /// Real-time bound on one reply (a safety bound, not part of the schedule).
    pub reply_timeout_secs: f64,
    /// Real-time bound on a resynchronisation (long enough for a late reply to land).
    pub resync_timeout_secs: f64,
    out_of_step: bool,
    /// The unit's answer to `V`, once read.
    sync_marker: Option<String>,
}

/// How a wait for a reply ended without one.
enum NoReply {
    /// Nothing that parsed; `noise` holds what came instead (maybe nothing).
    Waited { noise: String },
    Failed(DeviceError),
}

impl Link {
    pub fn new(device: &str, transport: Box<dyn Transport>, delimiter: Delimiter, reply_timeout_secs: f64, resync_timeout_secs: f64) -> Self {
        Link {
            device: device.to_string(),
            transport: Some(transport),
            reader: LineReader::default(),
            delimiter,
            reply_timeout_secs,
            resync_timeout_secs,
            out_of_step: false,
            sync_marker: None,
        }
    }

    pub fn set_sync_marker(&mut self, version_text: String) {
        self.sync_marker = Some(version_text);
    }

    /// Drop the transport (finalize); later requests fail as transport errors.
    pub fn release(&mut self) {
        self.transport = None;
    }

    fn transport(&mut self) -> DeviceResult<&mut Box<dyn Transport>> {
        let device = self.device.clone();
        self.transport.as_mut().ok_or(DeviceError::Transport { device, message: "the link was released (finalized)".into() })
    }

    fn send(&mut self, command: &str, value: Option<&str>) -> DeviceResult<()> {
        let bytes = format_command(command, value, self.delimiter);
        self.reader.clear();
        let t = self.transport()?;
        t.discard_input()?;
        t.write_all(&bytes)
    }

    /// Read lines until `accept` takes one or `timeout_secs` pass.
    fn read_until(&mut self, timeout_secs: f64, mut accept: impl FnMut(&str) -> Option<Reply>) -> Result<Reply, NoReply> {
        let deadline = Instant::now() + Duration::from_secs_f64(timeout_secs.max(0.0));
        let mut noise = String::new();
        let mut buf = [0u8; 256];
        loop {
            while let Some(line) = self.reader.next_line() {
                if let Some(reply) = accept(&line) {
                    return Ok(reply);
                }
                noise.push_str(&line);
                noise.push_str("\r\n");
            }
            let now = Instant::now();
            if now >= deadline {
                noise.push_str(&self.reader.unfinished());
                return Err(NoReply::Waited { noise });
            }
            let t = self.transport().map_err(NoReply::Failed)?;
            let n = t.read_available(&mut buf, deadline - now).map_err(NoReply::Failed)?;
            self.reader.push(&buf[..n]);
        }
    }

    /// Send one command and return its reply, `!` included (the caller types it).
    pub fn request(&mut self, command: &str, value: Option<&str>) -> DeviceResult<Reply> {
        let timeout = self.reply_timeout_secs;
        self.request_within(command, value, timeout)
    }

    /// As [`Link::request`], with a bound of its own (`R` takes tens of seconds).
    pub fn request_within(&mut self, command: &str, value: Option<&str>, timeout_secs: f64) -> DeviceResult<Reply> {
        if self.out_of_step {
            self.resync()?;
        }
        let sent = command_text(command, value);
        let outcome = self.send(command, value).map_err(NoReply::Failed).and_then(|()| {
            self.read_until(timeout_secs, |line| match parse_line(line, &sent) {
                Line::Reply(r) => Some(r),
                Line::Noise(_) => None,
            })
        });
        match outcome {
            Ok(reply) => Ok(reply),
            Err(no_reply) => {
                self.out_of_step = true;
                Err(self.no_reply_error(no_reply, &format!("reply to `{sent}`"), timeout_secs))
            }
        }
    }

    fn no_reply_error(&self, no_reply: NoReply, operation: &str, after_secs: f64) -> DeviceError {
        match no_reply {
            NoReply::Failed(e) => e,
            NoReply::Waited { noise } if noise.trim().is_empty() => {
                DeviceError::Timeout { device: self.device.clone(), operation: operation.to_string(), after_secs }
            }
            NoReply::Waited { noise } => DeviceError::MalformedReply {
                device: self.device.clone(),
                reply: noise,
                reason: format!("no `*` or `!` line came as the {operation} within {after_secs} s"),
            },
        }
    }

    /// Get back in step after a timeout: `V`, then skip up to the known version text.
    /// Before the version is known (during configuration), wait until the line is
    /// quiet for one reply timeout instead.
    fn resync(&mut self) -> DeviceResult<()> {
        let bound = self.resync_timeout_secs;
        match self.sync_marker.clone() {
            Some(marker) => {
                self.send("V", None)?;
                let outcome = self.read_until(bound, |line| match parse_line(line, "V") {
                    Line::Reply(Reply::Done(text)) if text == marker => Some(Reply::Done(text)),
                    _ => None,
                });
                if let Err(no_reply) = outcome {
                    return Err(match self.no_reply_error(no_reply, "resynchronisation (version reply)", bound) {
                        // Stale text without the marker means the unit is still out of step.
                        DeviceError::MalformedReply { .. } => DeviceError::Timeout {
                            device: self.device.clone(),
                            operation: "resynchronisation (version reply)".into(),
                            after_secs: bound,
                        },
                        e => e,
                    });
                }
            }
            None => {
                let deadline = Instant::now() + Duration::from_secs_f64(bound);
                let quiet = Duration::from_secs_f64(self.reply_timeout_secs);
                let mut buf = [0u8; 256];
                loop {
                    if Instant::now() >= deadline {
                        return Err(DeviceError::Timeout { device: self.device.clone(), operation: "a quiet line".into(), after_secs: bound });
                    }
                    if self.transport()?.read_available(&mut buf, quiet)? == 0 {
                        break;
                    }
                }
            }
        }
        self.reader.clear();
        self.out_of_step = false;
        Ok(())
    }
}
