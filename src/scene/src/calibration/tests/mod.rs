mod errors;
mod fixture;
mod kinematics;
mod legacy;
mod projector;
mod roundtrip;
mod sidecars;
mod camera;
