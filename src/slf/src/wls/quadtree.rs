//! Centres from a quadtree over the disk's square: hierarchical (every cell refined to a
//! depth) or adaptive (a cell splits only when it holds enough samples and its own fit
//! misses them by more than a tolerance). Each cell is one centre with a support that
//! overlaps its neighbours'. Evaluation uses a cut through the tree: a cell's children
//! replace it only where every child is well determined, so sparse regions keep the
//! coarse fit rather than extrapolating.
//!
//! The samples are kept (one surface point sees at most a few hundred images), so a
//! split cell's children are fitted from everything seen so far, and construction is
//! still one sample at a time.

use super::basis::Basis;
use super::disk::disk_from_direction;
use super::error::WlsError;
use super::fit::{PointFit, PointFitConfig};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveConfig {
    pub basis: Basis,
    pub max_depth: u32,
    /// Support radius as a multiple of the cell's half-diagonal (> 1 so supports overlap).
    pub support_over_half_diagonal: f64,
    /// `None`: hierarchical (refine every cell to `max_depth`); `Some(tol)`: adaptive,
    /// split where the cell's weighted RMS residual exceeds `tol` (relative to the
    /// cell's RMS value).
    pub split_tolerance_rel: Option<f64>,
    /// Samples a cell needs before it may split, or be used instead of its parent.
    pub min_samples: u32,
}

/// One cell of a quadtree's cut as a file stores it: its centre on the disk, its
/// support and its polynomial's coefficients (per channel, `Basis` terms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadtreeCell {
    pub centre: [f64; 2],
    pub support: f64,
    pub coefficients: [[f64; 6]; 3],
}

#[derive(Debug, Clone)]
struct Cell {
    centre: [f64; 2],
    half_size: f64,
    depth: u32,
    fit: PointFit,
    samples: u32,
    children: Option<[usize; 4]>,
}

#[derive(Debug, Clone)]
pub struct QuadtreeFit {
    config: AdaptiveConfig,
    cells: Vec<Cell>,
    samples: Vec<([f64; 2], [f64; 3], f64)>,
}

impl QuadtreeFit {
    pub fn new(config: AdaptiveConfig) -> Result<Self, WlsError> {
        let mut q = QuadtreeFit { config, cells: Vec::new(), samples: Vec::new() };
        q.push_cell([0.0, 0.0], 1.0, 0)?;
        if config.split_tolerance_rel.is_none() {
            let mut i = 0;
            while i < q.cells.len() {
                if q.cells[i].depth < config.max_depth {
                    q.split(i)?;
                }
                i += 1;
            }
        }
        Ok(q)
    }

    fn push_cell(&mut self, centre: [f64; 2], half_size: f64, depth: u32) -> Result<usize, WlsError> {
        let support = self.config.support_over_half_diagonal * half_size * std::f64::consts::SQRT_2;
        let mut fit = PointFit::new(PointFitConfig { basis: self.config.basis, support, centres: vec![centre] })?;
        let mut samples = 0;
        for (x, v, w) in &self.samples {
            if dist(*x, centre) < support {
                fit.add_disk(*x, *v, *w);
                samples += 1;
            }
        }
        self.cells.push(Cell { centre, half_size, depth, fit, samples, children: None });
        Ok(self.cells.len() - 1)
    }

    fn split(&mut self, i: usize) -> Result<(), WlsError> {
        let (c, h, d) = (self.cells[i].centre, self.cells[i].half_size / 2.0, self.cells[i].depth + 1);
        let mut kids = [0; 4];
        for (k, (sx, sy)) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)].into_iter().enumerate() {
            kids[k] = self.push_cell([c[0] + sx * h, c[1] + sy * h], h, d)?;
        }
        self.cells[i].children = Some(kids);
        Ok(())
    }

    fn support(&self, cell: &Cell) -> f64 {
        self.config.support_over_half_diagonal * cell.half_size * std::f64::consts::SQRT_2
    }

    pub fn add(&mut self, local_dir: [f64; 3], value: [f64; 3], weight: f64) -> Result<(), WlsError> {
        let x = disk_from_direction(local_dir).ok_or(WlsError::Direction(local_dir))?;
        if !value.iter().all(|v| v.is_finite()) {
            return Err(WlsError::Value(value));
        }
        self.samples.push((x, value, weight));
        for i in 0..self.cells.len() {
            if dist(x, self.cells[i].centre) < self.support(&self.cells[i]) {
                self.cells[i].fit.add_disk(x, value, weight);
                self.cells[i].samples += 1;
            }
        }
        if let Some(tol) = self.config.split_tolerance_rel {
            let mut i = 0;
            while i < self.cells.len() {
                if self.wants_split(i, tol) {
                    self.split(i)?;
                }
                i += 1;
            }
        }
        Ok(())
    }

    fn wants_split(&mut self, i: usize, tol: f64) -> bool {
        let cell = &self.cells[i];
        if cell.children.is_some() || cell.depth >= self.config.max_depth || cell.samples < self.config.min_samples {
            return false;
        }
        let (centre, support) = (cell.centre, self.support(cell));
        let mut err2 = 0.0;
        let mut val2 = 0.0;
        let samples: Vec<_> = self.samples.iter().filter(|(x, _, _)| dist(*x, centre) < support).cloned().collect();
        let fit = &mut self.cells[i].fit;
        for (x, v, _) in samples {
            if let Some(p) = fit.eval_disk(x) {
                for c in 0..3 {
                    err2 += (p[c] - v[c]).powi(2);
                    val2 += v[c] * v[c];
                }
            }
        }
        val2 > 0.0 && (err2 / val2).sqrt() > tol
    }

    /// Cells in use: a cell gives way to its children only where all are well determined.
    fn cut(&self, i: usize, out: &mut Vec<usize>) {
        let cell = &self.cells[i];
        match cell.children {
            Some(kids) if kids.iter().all(|k| self.cells[*k].samples >= self.config.min_samples) => {
                for k in kids {
                    self.cut(k, out);
                }
            }
            _ => out.push(i),
        }
    }

    pub fn eval(&mut self, local_dir: [f64; 3]) -> Option<[f64; 3]> {
        let x = disk_from_direction(local_dir)?;
        let mut cut = Vec::new();
        self.cut(0, &mut cut);
        let mut sum = [0.0; 3];
        let mut wsum = 0.0;
        for i in cut {
            let support = self.support(&self.cells[i]);
            let phi = super::wendland::wendland_c2(dist(x, self.cells[i].centre), support);
            if phi <= 0.0 || self.cells[i].samples == 0 {
                continue;
            }
            if let Some(p) = self.cells[i].fit.eval_disk(x) {
                for c in 0..3 {
                    sum[c] += phi * p[c];
                }
                wsum += phi;
            }
        }
        (wsum > 0.0).then(|| sum.map(|s| s / wsum))
    }

    /// The cells [`Self::eval`] blends, solved: what an SLF file stores of this point
    /// (its `wls-cells` part). Evaluating them with `blend_cells` gives `eval`'s value.
    pub fn cut_cells(&mut self) -> Vec<QuadtreeCell> {
        let mut cut = Vec::new();
        self.cut(0, &mut cut);
        let mut out = Vec::with_capacity(cut.len());
        for i in cut {
            let support = self.support(&self.cells[i]);
            let cell = &mut self.cells[i];
            if cell.samples == 0 {
                continue;
            }
            let (coefficients, weight) = cell.fit.solved_centres()[0];
            if weight > 0.0 {
                out.push(QuadtreeCell { centre: cell.centre, support, coefficients });
            }
        }
        out
    }

    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}
