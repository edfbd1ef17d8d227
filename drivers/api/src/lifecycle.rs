//! One lifecycle for every device, as in ros2_control:
//! unconfigured → inactive (link up, read only) → active (may move or emit light) →
//! finalized. The state is a type: command methods take `&mut self` and only
//! [`Active`] hands out `&mut D`; [`Inactive`] hands out `&D`, so read-only methods
//! (which take `&self`) are all it allows. A failed transition is a value that gives
//! the device back in the state it was in.

use crate::error::DeviceError;
use serde::{Deserialize, Serialize};
use std::ops::{Deref, DerefMut};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LifecycleState {
    Unconfigured,
    Inactive,
    Active,
    Finalized,
}

impl std::fmt::Display for LifecycleState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LifecycleState::Unconfigured => "unconfigured",
            LifecycleState::Inactive => "inactive",
            LifecycleState::Active => "active",
            LifecycleState::Finalized => "finalized",
        })
    }
}

/// Identity of a device, for provenance.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeviceInfo {
    pub name: String,
    pub driver: String,
    pub model: String,
    pub serial: String,
    pub firmware: String,
}

/// The hooks a driver implements; callers go through the typed wrappers.
pub trait Lifecycle: Send {
    fn info(&self) -> DeviceInfo;
    /// Bring the link up and read what the device is (no motion, no light).
    fn on_configure(&mut self) -> Result<(), DeviceError>;
    /// Allow motion or light. A pan/tilt must set its command to the current readback
    /// here, so activation never makes a joint jump.
    fn on_activate(&mut self) -> Result<(), DeviceError>;
    /// Stop allowing motion or light; leave the link up.
    fn on_deactivate(&mut self) -> Result<(), DeviceError>;
    /// Release the link.
    fn on_finalize(&mut self) -> Result<(), DeviceError>;
}

impl<T: Lifecycle + ?Sized> Lifecycle for Box<T> {
    fn info(&self) -> DeviceInfo {
        (**self).info()
    }
    fn on_configure(&mut self) -> Result<(), DeviceError> {
        (**self).on_configure()
    }
    fn on_activate(&mut self) -> Result<(), DeviceError> {
        (**self).on_activate()
    }
    fn on_deactivate(&mut self) -> Result<(), DeviceError> {
        (**self).on_deactivate()
    }
    fn on_finalize(&mut self) -> Result<(), DeviceError> {
        (**self).on_finalize()
    }
}

/// A transition that did not happen: the device, still in its previous state, and why.
#[derive(Debug)]
pub struct TransitionFailed<S> {
    pub device: S,
    pub error: DeviceError,
}

impl<S> std::fmt::Display for TransitionFailed<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "transition failed: {}", self.error)
    }
}

#[derive(Debug)]
pub struct Unconfigured<D>(D);
#[derive(Debug)]
pub struct Inactive<D>(D);
#[derive(Debug)]
pub struct Active<D>(D);

impl<D: Lifecycle> Unconfigured<D> {
    pub fn new(device: D) -> Self {
        Unconfigured(device)
    }
    pub fn configure(mut self) -> Result<Inactive<D>, TransitionFailed<Self>> {
        match self.0.on_configure() {
            Ok(()) => Ok(Inactive(self.0)),
            Err(error) => Err(TransitionFailed { device: self, error }),
        }
    }
    pub fn info(&self) -> DeviceInfo {
        self.0.info()
    }
}

impl<D: Lifecycle> Inactive<D> {
    pub fn activate(mut self) -> Result<Active<D>, TransitionFailed<Self>> {
        match self.0.on_activate() {
            Ok(()) => Ok(Active(self.0)),
            Err(error) => Err(TransitionFailed { device: self, error }),
        }
    }
    /// Release the link; the device is gone from the caller afterwards.
    pub fn finalize(mut self) -> Result<DeviceInfo, TransitionFailed<Self>> {
        match self.0.on_finalize() {
            Ok(()) => Ok(self.0.info()),
            Err(error) => Err(TransitionFailed { device: self, error }),
        }
    }
    pub const STATE: LifecycleState = LifecycleState::Inactive;
}

impl<D: Lifecycle> Active<D> {
    pub fn deactivate(mut self) -> Result<Inactive<D>, TransitionFailed<Self>> {
        match self.0.on_deactivate() {
            Ok(()) => Ok(Inactive(self.0)),
            Err(error) => Err(TransitionFailed { device: self, error }),
        }
    }
    pub const STATE: LifecycleState = LifecycleState::Active;
}

impl<D> Deref for Inactive<D> {
    type Target = D;
    fn deref(&self) -> &D {
        &self.0
    }
}

impl<D> Deref for Active<D> {
    type Target = D;
    fn deref(&self) -> &D {
        &self.0
    }
}

impl<D> DerefMut for Active<D> {
    fn deref_mut(&mut self) -> &mut D {
        &mut self.0
    }
}
