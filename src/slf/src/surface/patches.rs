//! Surface patches for the SVD representation: disjoint groups of neighbouring vertices,
//! each grown as a triangle ring (a vertex and its one-ring neighbours not yet taken),
//! so that a patch is a compact piece of surface whose samples are strongly correlated
//! across views — what makes a low rank fit (seed §3.2). Leftover vertices whose
//! whole ring was taken join the patch of a neighbour, so no patch is a single vertex
//! unless the mesh has isolated vertices.

/// Each vertex's neighbours over the triangles' edges, sorted, without repeats.
pub fn vertex_neighbours(vertex_count: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut out: Vec<Vec<u32>> = vec![Vec::new(); vertex_count];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if a < vertex_count && b < vertex_count && a != b {
                out[a].push(b as u32);
                out[b].push(a as u32);
            }
        }
    }
    for n in out.iter_mut() {
        n.sort_unstable();
        n.dedup();
    }
    out
}

/// Disjoint patches covering every vertex: rings grown from seeds in vertex order.
pub fn ring_patches(neighbours: &[Vec<u32>]) -> Vec<Vec<u32>> {
    const UNASSIGNED: usize = usize::MAX;
    let n = neighbours.len();
    let mut patch_of = vec![UNASSIGNED; n];
    let mut patches: Vec<Vec<u32>> = Vec::new();
    for seed in 0..n {
        if patch_of[seed] != UNASSIGNED {
            continue;
        }
        let free: Vec<u32> = neighbours[seed].iter().copied().filter(|v| patch_of[*v as usize] == UNASSIGNED).collect();
        if free.is_empty() {
            // Its ring is taken: join the smallest neighbouring patch.
            if let Some(p) = neighbours[seed].iter().map(|v| patch_of[*v as usize]).min_by_key(|p| patches[*p].len()) {
                patch_of[seed] = p;
                patches[p].push(seed as u32);
                continue;
            }
        }
        let id = patches.len();
        patch_of[seed] = id;
        let mut members = vec![seed as u32];
        for v in free {
            patch_of[v as usize] = id;
            members.push(v);
        }
        patches.push(members);
    }
    patches
}
