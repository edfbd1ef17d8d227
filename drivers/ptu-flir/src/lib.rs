//! FLIR / Directed Perception PTU ASCII protocol: driver and pseudo-terminal simulator
