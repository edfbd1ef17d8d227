//! Incremental weighted least squares per surface point (seed chapter 4, with §4.3.4
//! corrected: `c = (BᵀΦB)⁻¹ BᵀΦ f`).
//!
//! A surface point's radiance is a function of the view direction in its local frame,
//! mapped to the unit disk (`disk.rs`: an equal-area map, so centres spaced evenly on
//! the disk are spaced evenly in solid angle). Centres are laid out on the
//! disk (`layout.rs`: grid, concentric disk, and jittered versions of both); each holds
//! a local polynomial (`basis.rs`: linear or quadratic) fitted to the samples within its
//! support by Wendland weights (`wendland.rs`). A sample is a rank-one update of each
//! nearby centre's normal equations (`fit.rs`), so images stream in; the function is
//! evaluated as a partition of unity, normalised after the local fits are interpolated.
//! `quadtree.rs` builds centres hierarchically (coarse to fine) and adaptively (finer
//! only where the data ask for it).

mod basis;
mod disk;
mod error;
mod fit;
mod layout;
mod quadtree;
mod wendland;

#[cfg(test)]
mod tests;

pub use basis::Basis;
pub use disk::{direction_from_disk, disk_from_direction};
pub use error::WlsError;
pub use fit::{blend, blend_cells, PointFit, PointFitConfig};
pub use layout::{centres, Layout};
pub use quadtree::{AdaptiveConfig, QuadtreeCell, QuadtreeFit};
pub use wendland::wendland_c2;
