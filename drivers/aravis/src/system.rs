//! Aravis's process-wide state: the device list behind discovery and device opening.
//!
//! libaravis keeps one global interface and device list that is not safe to update
//! from two threads at once (the `aravis` crate hands out a single token for it).
//! Every discovery and every open goes through one lock here, so cameras opened from
//! parallel threads (tests, several cameras in a rig) never race on it.

use crate::error::AravisError;
use aravis::prelude::*;
use std::sync::{Mutex, MutexGuard, OnceLock};

static SYSTEM: OnceLock<Option<Mutex<aravis::Aravis>>> = OnceLock::new();

fn system(device: &str) -> Result<MutexGuard<'static, aravis::Aravis>, AravisError> {
    let slot = SYSTEM.get_or_init(|| aravis::Aravis::initialize().ok().map(Mutex::new));
    match slot {
        // A panic elsewhere while holding the lock leaves Aravis's list as it was.
        Some(m) => Ok(m.lock().unwrap_or_else(|p| p.into_inner())),
        None => Err(AravisError::Open {
            device: device.to_string(),
            target: "aravis".into(),
            message: "the Aravis library token was taken by other code in this process".into(),
        }),
    }
}

/// One camera as discovery lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiscoveredCamera {
    /// What `AravisConfig::device` takes to open this camera.
    pub id: String,
    pub physical_id: String,
    pub vendor: String,
    pub model: String,
    /// "GigEVision", "USB3Vision", "Fake".
    pub protocol: String,
    pub address: String,
}

/// Every camera the host can see now (GigE Vision discovery is a broadcast, so a
/// camera on loopback is not listed: open it by address).
pub fn discover() -> Result<Vec<DiscoveredCamera>, AravisError> {
    let sys = system("discovery")?;
    let text = |c: &std::ffi::CString| c.to_string_lossy().into_owned();
    Ok(sys
        .get_device_list()
        .iter()
        .map(|d| DiscoveredCamera {
            id: text(&d.id),
            physical_id: text(&d.physical_id),
            vendor: text(&d.vendor),
            model: text(&d.model),
            protocol: text(&d.protocol),
            address: text(&d.address),
        })
        .collect())
}

/// Open a camera by id, physical id or address (`None`: the first one found).
pub(crate) fn open(device: &str, target: Option<&str>) -> Result<aravis::Camera, AravisError> {
    let _sys = system(device)?;
    aravis::Camera::new(target).map_err(|e| AravisError::Open {
        device: device.to_string(),
        target: target.unwrap_or("<first camera found>").to_string(),
        message: e.message().to_string(),
    })
}

/// Who answers at a camera address: for checking that the camera reached is the one
/// meant (the fake camera's serial, a rig's recorded serial).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Identity {
    pub vendor: String,
    pub model: String,
    pub serial: String,
    pub device_id: String,
    pub firmware: String,
}

pub(crate) fn identity(camera: &aravis::Camera) -> Identity {
    let s = |r: Result<aravis::glib::GString, aravis::glib::Error>| r.map(|g| g.to_string()).unwrap_or_default();
    let device_id = s(camera.device_id());
    let serial = match camera.device_serial_number() {
        Ok(serial) if !serial.is_empty() => serial.to_string(),
        _ => device_id.clone(),
    };
    Identity {
        vendor: s(camera.vendor_name()),
        model: s(camera.model_name()),
        serial,
        device_id,
        firmware: s(camera.string("DeviceVersion")),
    }
}

/// Open, read who it is, close.
pub fn identify(target: &str) -> Result<Identity, AravisError> {
    let camera = open(target, Some(target))?;
    Ok(identity(&camera))
}
