mod intrinsics;
mod intrinsics_yaml;
mod photon;
mod colour;
mod kinematics;
mod screen;
