//! Bringing the link up: wait out the power-on banner and start-up homing, switch to
//! terse feedback and echo off (the replies to those two still come in the old
//! settings; the reply parser takes both), immediate execution and position control,
//! then read what the unit is.

use crate::link::Link;
use crate::reply::{first_integer, first_number, refusal_error, Reply};
use crate::unit::{AxisFacts, UnitFacts};
use crate::units::Resolution;
use crate::Axis;
use std::time::{Duration, Instant};
use vilcap_api::{DeviceError, DeviceResult};

/// Ask for the pan position until the unit answers with a number. While it homes it
/// is silent (or answers `!`), and its banner is neither `*` nor `!`: both are waited
/// out, within `startup_timeout_secs` of real time.
pub fn wait_until_ready(device: &str, link: &mut Link, startup_timeout_secs: f64) -> DeviceResult<()> {
    let deadline = Instant::now() + Duration::from_secs_f64(startup_timeout_secs);
    loop {
        let last = match link.request("PP", None) {
            Ok(Reply::Done(text)) if first_integer(&text).is_some() => return Ok(()),
            Ok(other) => format!("{other:?}"),
            Err(e @ DeviceError::Transport { .. }) => return Err(e),
            Err(e) => e.to_string(),
        };
        if Instant::now() >= deadline {
            return Err(DeviceError::Timeout {
                device: device.to_string(),
                operation: format!("the unit to answer after power-on and start-up homing (last: {last})"),
                after_secs: startup_timeout_secs,
            });
        }
    }
}

/// A command that must be acknowledged with `*`.
pub fn expect_done(device: &str, link: &mut Link, command: &str, value: Option<&str>) -> DeviceResult<String> {
    match link.request(command, value)? {
        Reply::Done(text) => Ok(text),
        Reply::Refused(text) => Err(refusal_error(device, &text, None, None)),
    }
}

fn malformed(device: &str, command: &str, text: &str, wanted: &str) -> DeviceError {
    DeviceError::MalformedReply { device: device.to_string(), reply: text.to_string(), reason: format!("the reply to `{command}` holds no {wanted}") }
}

pub fn query_integer(device: &str, link: &mut Link, command: &str) -> DeviceResult<i64> {
    let text = expect_done(device, link, command, None)?;
    first_integer(&text).ok_or_else(|| malformed(device, command, &text, "whole number"))
}

fn query_number(device: &str, link: &mut Link, command: &str) -> DeviceResult<f64> {
    let text = expect_done(device, link, command, None)?;
    first_number(&text).filter(|v| *v > 0.0).ok_or_else(|| malformed(device, command, &text, "positive number"))
}

/// A query some firmware lacks: a refusal is "not available", other errors count.
fn query_optional(device: &str, link: &mut Link, command: &str) -> DeviceResult<Option<i64>> {
    match query_integer(device, link, command) {
        Ok(v) => Ok(Some(v)),
        Err(DeviceError::DeviceReported { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

fn read_axis(device: &str, link: &mut Link, axis: Axis) -> DeviceResult<AxisFacts> {
    let resolution = Resolution { arcsec_per_position: query_number(device, link, &axis.command("R"))? };
    let min_pos = query_integer(device, link, &axis.command("N"))?;
    let max_pos = query_integer(device, link, &axis.command("X"))?;
    if min_pos >= max_pos {
        return Err(malformed(device, &axis.command("N"), &format!("{min_pos}..{max_pos}"), "non-empty range"));
    }
    Ok(AxisFacts {
        resolution,
        min_pos,
        max_pos,
        max_speed_pos_per_sec: query_integer(device, link, &axis.command("U"))?,
        base_speed_pos_per_sec: query_optional(device, link, &axis.command("B"))?,
        lower_speed_pos_per_sec: query_optional(device, link, &axis.command("L"))?,
    })
}

/// The whole sequence; the version text becomes the link's resynchronisation marker.
pub fn configure(device: &str, link: &mut Link, startup_timeout_secs: f64) -> DeviceResult<UnitFacts> {
    wait_until_ready(device, link, startup_timeout_secs)?;
    expect_done(device, link, "FT", None)?;
    expect_done(device, link, "ED", None)?;
    // Immediate execution: a position command moves at once (not on the next `A`).
    expect_done(device, link, "I", None)?;
    expect_done(device, link, "CI", None)?;
    let pan = read_axis(device, link, Axis::Pan)?;
    let tilt = read_axis(device, link, Axis::Tilt)?;
    let version = expect_done(device, link, "V", None)?;
    link.set_sync_marker(version.clone());
    Ok(UnitFacts { pan, tilt, version })
}
