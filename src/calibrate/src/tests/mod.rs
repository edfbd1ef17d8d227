mod intrinsics;
mod intrinsics_yaml;
mod photon;
