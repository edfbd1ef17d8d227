mod intrinsics;
mod photon;
