mod intrinsics;
mod intrinsics_yaml;
mod photon;
mod undistort_image;
mod colour;
mod flat;
mod kinematics;
mod screen;
