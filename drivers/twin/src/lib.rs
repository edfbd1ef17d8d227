//! The digital twin: a simulated rig that follows `image-formation.md` exactly, so that
//! everything vilcap does can be judged against an answer that is known.
//!
//! - `sensor`: light on a photosite → electrons → counts (noise in electrons, full well,
//!   pedestal, quantisation, Bayer mosaic).
//! - `geometry`: rays, cameras, a BVH over the object's mesh.
//! - `ground_truth`: the object under a probe as a distant light (full, or restricted to a
//!   direction mask), with the reference figures it is judged by.
//! - `target`: a flat textured target (a fiducial board) seen through a lens with
//!   distortion and the sensor, with its pose known.

pub mod devices;
pub mod geometry;
pub mod ground_truth;
pub mod hash;
pub mod rig;
pub mod sensor;
pub mod target;
