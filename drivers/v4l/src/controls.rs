//! Exposure and gain through V4L2 controls.
//!
//! Exposure is `V4L2_CID_EXPOSURE_ABSOLUTE`, whose unit V4L2 fixes at 100 µs, with
//! `V4L2_CID_EXPOSURE_AUTO` set to manual so that the device does not overrule it.
//! Gain is `V4L2_CID_GAIN`, in units each driver chooses: only the rig's
//! configuration can say how many dB one unit is ([`GainScale`]); without that the
//! gain is left as it is and any change is refused. The ranges are read once
//! (`VIDIOC_QUERY_EXT_CTRL`) and requests are checked against them before they reach
//! the device, so a refusal is a typed `OutOfRange` naming the control and its range.

use crate::config::GainScale;
use crate::error::{ioctl, V4lError};

pub const CID_EXPOSURE_AUTO: u32 = 0x009a_0901;
pub const CID_EXPOSURE_ABSOLUTE: u32 = 0x009a_0902;
pub const CID_GAIN: u32 = 0x0098_0913;
/// `V4L2_EXPOSURE_MANUAL`, the menu entry of `V4L2_CID_EXPOSURE_AUTO`.
pub const EXPOSURE_MANUAL: i64 = 1;

/// The unit of `V4L2_CID_EXPOSURE_ABSOLUTE`: 100 µs.
pub const EXPOSURE_UNIT_SECS: f64 = 100e-6;

/// Seconds as the nearest whole 100 µs exposure unit. The one place seconds become
/// device units.
pub fn secs_to_exposure_units(exposure_secs: f64) -> i64 {
    // × 1e4 rather than ÷ 1e-4: 1e-4 is not exact in binary, 1e4 is.
    (exposure_secs * 1e4).round() as i64
}

/// 100 µs exposure units as seconds. The one place device units become seconds.
pub fn exposure_units_to_secs(units: i64) -> f64 {
    units as f64 / 1e4
}

/// A control's declared range.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ControlRange {
    pub id: u32,
    pub name: String,
    pub min: i64,
    pub max: i64,
    pub step: u64,
    pub default: i64,
}

impl ControlRange {
    /// The nearest value on the control's step grid (within its range).
    pub fn snap(&self, value: i64) -> i64 {
        let step = self.step.max(1) as i64;
        let k = ((value - self.min) as f64 / step as f64).round() as i64;
        (self.min + k * step).clamp(self.min, self.max)
    }
}

/// The controls this driver uses, as the device declares them.
#[derive(Debug, Clone, PartialEq)]
pub struct Controls {
    pub exposure: ControlRange,
    pub exposure_auto: Option<ControlRange>,
    pub gain: Option<ControlRange>,
}

impl Controls {
    /// Pick this driver's controls from everything the device declares; exposure is
    /// required (a frame of unknown exposure is no measurement).
    pub fn from_ranges(device: &str, ranges: &[ControlRange]) -> Result<Self, V4lError> {
        let find = |id: u32| ranges.iter().find(|r| r.id == id).cloned();
        let exposure = find(CID_EXPOSURE_ABSOLUTE).ok_or_else(|| V4lError::MissingControl {
            device: device.into(),
            control: "V4L2_CID_EXPOSURE_ABSOLUTE (exposure in 100 µs units)".into(),
        })?;
        Ok(Controls { exposure, exposure_auto: find(CID_EXPOSURE_AUTO), gain: find(CID_GAIN) })
    }

    /// The exposure range in seconds. A minimum of 0 units (no exposure) is reported
    /// as one unit: no frame is exposed for no time.
    pub fn exposure_range_secs(&self) -> (f64, f64) {
        let lo = self.exposure.min.max(1);
        (exposure_units_to_secs(lo), exposure_units_to_secs(self.exposure.max.max(lo)))
    }

    /// The device value for `exposure_secs`, or why it is refused.
    pub fn exposure_units_for(&self, device: &str, exposure_secs: f64) -> Result<i64, V4lError> {
        let (min, max) = self.exposure_range_secs();
        if !(exposure_secs.is_finite() && exposure_secs >= min && exposure_secs <= max) {
            return Err(V4lError::OutOfRange {
                device: device.into(),
                quantity: "exposure_secs (V4L2_CID_EXPOSURE_ABSOLUTE, 100 µs units)".into(),
                requested: exposure_secs,
                min,
                max,
            });
        }
        Ok(self.exposure.snap(secs_to_exposure_units(exposure_secs)).max(1))
    }

    /// The gain range in dB: the control's range through the scale, or [0, 0] (the
    /// gain as the device has it) without a scale or a gain control.
    pub fn gain_range_db(&self, scale: Option<GainScale>) -> (f64, f64) {
        match (&self.gain, scale) {
            (Some(g), Some(s)) => (s.units_to_db(g.min), s.units_to_db(g.max)),
            _ => (0.0, 0.0),
        }
    }

    /// The device value for `gain_db`; `None` when there is nothing to set (0 dB
    /// asked of an uncalibrated or gainless device), or why it is refused.
    pub fn gain_units_for(&self, device: &str, gain_db: f64, scale: Option<GainScale>) -> Result<Option<i64>, V4lError> {
        let (min, max) = self.gain_range_db(scale);
        let quantity = match (&self.gain, scale) {
            (None, _) => "gain_db (the device has no V4L2_CID_GAIN: only 0 dB, the gain it has)",
            (Some(_), None) => {
                "gain_db (no dB-per-unit scale for V4L2_CID_GAIN in the config: only 0 dB, the gain as the device has it)"
            }
            (Some(_), Some(_)) => "gain_db (V4L2_CID_GAIN through the configured dB-per-unit scale)",
        };
        if !(gain_db.is_finite() && gain_db >= min && gain_db <= max) {
            return Err(V4lError::OutOfRange { device: device.into(), quantity: quantity.into(), requested: gain_db, min, max });
        }
        Ok(match (&self.gain, scale) {
            (Some(g), Some(s)) => Some(g.snap(s.db_to_units(gain_db))),
            _ => None,
        })
    }
}

/// Every control the device declares, as ranges.
pub fn query(device: &v4l::Device, name: &str) -> Result<Vec<ControlRange>, V4lError> {
    match ioctl(name, "VIDIOC_QUERY_EXT_CTRL", || device.query_controls()) {
        Ok(list) => Ok(list
            .into_iter()
            .map(|d| ControlRange { id: d.id, name: d.name, min: d.minimum, max: d.maximum, step: d.step, default: d.default })
            .collect()),
        // The v4l crate reports a device without any control as EINVAL.
        Err(V4lError::Refused { errno, .. }) if errno == libc::EINVAL => Ok(Vec::new()),
        Err(e) => Err(e),
    }
}

/// A control's present value.
pub fn read(device: &v4l::Device, name: &str, id: u32, what: &str) -> Result<i64, V4lError> {
    let control = ioctl(name, &format!("read {what}"), || device.control(id))?;
    match control.value {
        v4l::control::Value::Integer(v) => Ok(v),
        v4l::control::Value::Boolean(b) => Ok(b as i64),
        _ => Err(V4lError::Undecodable {
            device: name.into(),
            operation: format!("read {what}"),
            message: "not an integer control".into(),
        }),
    }
}

/// Write a control and read it back.
pub fn write(device: &v4l::Device, name: &str, id: u32, what: &str, value: i64) -> Result<i64, V4lError> {
    let control = v4l::Control { id, value: v4l::control::Value::Integer(value) };
    ioctl(name, &format!("set {what} = {value}"), || device.set_control(control))?;
    read(device, name, id, what)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(id: u32, min: i64, max: i64, step: u64) -> ControlRange {
        ControlRange { id, name: format!("0x{id:08x}"), min, max, step, default: min }
    }

    #[test]
    fn the_control_ids_are_v4l2s() {
        assert_eq!(CID_EXPOSURE_AUTO, v4l::v4l_sys::V4L2_CID_EXPOSURE_AUTO);
        assert_eq!(CID_EXPOSURE_ABSOLUTE, v4l::v4l_sys::V4L2_CID_EXPOSURE_ABSOLUTE);
        assert_eq!(CID_GAIN, v4l::v4l_sys::V4L2_CID_GAIN);
    }

    #[test]
    fn exposure_seconds_and_100_us_units_convert_both_ways_without_float_noise() {
        assert_eq!(secs_to_exposure_units(1e-4), 1);
        assert_eq!(secs_to_exposure_units(0.0004), 4);
        assert_eq!(secs_to_exposure_units(0.0333), 333);
        assert_eq!(secs_to_exposure_units(1.0), 10_000);
        assert_eq!(secs_to_exposure_units(0.00016), 2, "rounded to the nearest unit");
        assert_eq!(exposure_units_to_secs(4), 0.0004);
        assert_eq!(exposure_units_to_secs(333), 0.0333);
        for units in [1, 3, 7, 156, 5000, 20_000] {
            assert_eq!(secs_to_exposure_units(exposure_units_to_secs(units)), units);
        }
        assert_eq!(EXPOSURE_UNIT_SECS, exposure_units_to_secs(1));
    }

    #[test]
    fn exposure_is_required_and_gain_is_optional() {
        let e = Controls::from_ranges("cam", &[range(CID_GAIN, 0, 100, 1)]).unwrap_err();
        assert!(matches!(e, V4lError::MissingControl { ref control, .. } if control.contains("EXPOSURE_ABSOLUTE")), "{e}");
        let c = Controls::from_ranges("cam", &[range(CID_EXPOSURE_ABSOLUTE, 3, 2047, 1)]).unwrap();
        assert!(c.gain.is_none() && c.exposure_auto.is_none());
        assert_eq!(c.exposure_range_secs(), (0.0003, 0.2047));
    }

    #[test]
    fn out_of_range_exposures_are_refused_naming_the_control_and_range() {
        let c = Controls::from_ranges("cam", &[range(CID_EXPOSURE_ABSOLUTE, 0, 5000, 1)]).unwrap();
        assert_eq!(c.exposure_range_secs(), (0.0001, 0.5), "a zero minimum is reported as one unit");
        assert_eq!(c.exposure_units_for("cam", 0.01).unwrap(), 100);
        for bad in [0.6, 0.0, 5e-5, f64::NAN, f64::INFINITY, -1.0] {
            match c.exposure_units_for("cam", bad) {
                Err(V4lError::OutOfRange { quantity, min, max, .. }) => {
                    assert!(quantity.contains("V4L2_CID_EXPOSURE_ABSOLUTE"));
                    assert_eq!((min, max), (0.0001, 0.5));
                }
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn values_snap_to_the_controls_step() {
        let r = range(CID_EXPOSURE_ABSOLUTE, 2, 102, 10);
        assert_eq!((r.snap(2), r.snap(8), r.snap(6), r.snap(102), r.snap(500)), (2, 12, 2, 102, 102));
        assert_eq!(range(CID_GAIN, 0, 10, 0).snap(7), 7, "a zero step is any value");
    }

    #[test]
    fn gain_needs_a_scale_and_is_checked_in_db() {
        let ranges = [range(CID_EXPOSURE_ABSOLUTE, 1, 100, 1), range(CID_GAIN, 0, 240, 1)];
        let c = Controls::from_ranges("cam", &ranges).unwrap();
        assert_eq!(c.gain_range_db(None), (0.0, 0.0));
        assert_eq!(c.gain_units_for("cam", 0.0, None).unwrap(), None, "0 dB uncalibrated leaves the gain alone");
        match c.gain_units_for("cam", 3.0, None) {
            Err(V4lError::OutOfRange { quantity, .. }) => assert!(quantity.contains("no dB-per-unit scale"), "{quantity}"),
            other => panic!("{other:?}"),
        }
        let scale = Some(GainScale { db_per_unit: 0.1, units_at_0_db: 0 });
        assert_eq!(c.gain_range_db(scale), (0.0, 24.0));
        assert_eq!(c.gain_units_for("cam", 6.0, scale).unwrap(), Some(60));
        assert!(matches!(c.gain_units_for("cam", 24.5, scale), Err(V4lError::OutOfRange { .. })));
        let gainless = Controls::from_ranges("cam", &ranges[..1]).unwrap();
        match gainless.gain_units_for("cam", 1.0, scale) {
            Err(V4lError::OutOfRange { quantity, .. }) => assert!(quantity.contains("no V4L2_CID_GAIN"), "{quantity}"),
            other => panic!("{other:?}"),
        }
    }
}
