//! Building the BVH: median split on the longest axis of the centroids' bounds, leaves
//! of at most `MAX_LEAF` triangles. Deterministic: ties in the sort key are broken by
//! triangle index, so the same mesh always gives the same tree (and the same hit among
//! equal-distance candidates).
//!
//! Median split rather than SAH: the objects are closed, evenly tessellated surfaces,
//! where the two give trees of similar quality, and the median split is balanced by
//! construction (depth ⌈log2(n / MAX_LEAF)⌉, so the recursion cannot run deep).

use super::aabb::triangle_bounds as bounds;

pub const MAX_LEAF: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    pub min_m: [f64; 3],
    pub max_m: [f64; 3],
    /// Leaf: first index into the triangle order; interior: index of the left child
    /// (the right one follows it).
    pub first: u32,
    /// Leaf: triangle count (≥ 1); interior: 0.
    pub count: u32,
}

pub struct Built {
    pub nodes: Vec<Node>,
    /// BVH order → mesh triangle index.
    pub order: Vec<u32>,
}


fn centroid(c: &[[f64; 3]; 3], axis: usize) -> f64 {
    (c[0][axis] + c[1][axis] + c[2][axis]) / 3.0
}

/// `corners[t]` are triangle t's corners (all finite, checked by the caller).
pub fn build(corners: &[[[f64; 3]; 3]]) -> Built {
    let mut order: Vec<u32> = (0..corners.len() as u32).collect();
    let mut nodes = Vec::with_capacity(2 * corners.len().div_ceil(MAX_LEAF).max(1));
    if corners.is_empty() {
        return Built { nodes, order };
    }
    let (min_m, max_m) = bounds(corners, &order);
    nodes.push(Node { min_m, max_m, first: 0, count: 0 });
    split(corners, &mut order, &mut nodes, 0, 0);
    Built { nodes, order }
}

/// Turns node `node` (covering `order[first..first + len]`, len from its bounds' ids)
/// into a leaf or an interior node with two children.
fn split(corners: &[[[f64; 3]; 3]], order: &mut [u32], nodes: &mut Vec<Node>, node: usize, first: usize) {
    let len = order.len();
    if len <= MAX_LEAF {
        nodes[node].first = first as u32;
        nodes[node].count = len as u32;
        return;
    }
    // Longest axis of the centroids' bounds (not the triangles': thin slivers across a
    // box would otherwise pick an axis the centroids do not spread along).
    let mut cmin = [f64::INFINITY; 3];
    let mut cmax = [f64::NEG_INFINITY; 3];
    for &t in order.iter() {
        for k in 0..3 {
            let c = centroid(&corners[t as usize], k);
            cmin[k] = cmin[k].min(c);
            cmax[k] = cmax[k].max(c);
        }
    }
    let axis = (0..3).fold(0, |best, k| if cmax[k] - cmin[k] > cmax[best] - cmin[best] { k } else { best });
    order.sort_by(|&a, &b| {
        centroid(&corners[a as usize], axis).total_cmp(&centroid(&corners[b as usize], axis)).then(a.cmp(&b))
    });
    let mid = len / 2;
    let left = nodes.len();
    let (lo, hi) = order.split_at_mut(mid);
    let (lmin, lmax) = bounds(corners, lo);
    let (rmin, rmax) = bounds(corners, hi);
    nodes.push(Node { min_m: lmin, max_m: lmax, first: 0, count: 0 });
    nodes.push(Node { min_m: rmin, max_m: rmax, first: 0, count: 0 });
    nodes[node].first = left as u32;
    nodes[node].count = 0;
    split(corners, lo, nodes, left, first);
    split(corners, hi, nodes, left + 1, first + mid);
}
