mod intrinsics;
mod intrinsics_yaml;
mod photon;
mod colour;
mod flat;
mod kinematics;
mod screen;
