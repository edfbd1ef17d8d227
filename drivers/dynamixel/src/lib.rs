//! ROBOTIS Dynamixel Protocol 2.0 pan/tilt: codec, driver and pseudo-terminal simulator
