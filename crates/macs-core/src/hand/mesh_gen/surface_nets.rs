//! Surface nets over a sampled signed distance function, with cells split where the surface
//! pinches.
//!
//! Plain surface nets put one vertex in every cell that the surface crosses and one quad
//! across every grid edge with a sign change. Where two sheets of surface pass through the
//! same cell (two fingers nearly touching, a saddle), that single vertex is shared by both
//! sheets and the mesh stops being a manifold. Here each cell instead gets one vertex per
//! *sheet*: the crossing edges of a cell are linked through the cell's faces (on each face
//! the surface's contour joins two crossing edges), and every resulting loop is its own
//! vertex. This is the dual of marching cubes, so the result is as closed and manifold as
//! marching cubes is — provided the two cells sharing a face agree on how the face's
//! contour runs, which they do because the one ambiguous face pattern (inside corners
//! diagonally opposite) is decided from the face's own four samples.

use glam::DVec3;

/// A regular grid of samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Grid {
    /// Position of sample `(0, 0, 0)`.
    pub origin: DVec3,
    /// Distance between neighbouring samples along x, y and z, in metres.
    pub spacing_m: DVec3,
    /// Number of samples along x, y and z.
    pub dims: [usize; 3],
}

impl Grid {
    /// Position of sample `(i, j, k)`.
    pub fn point(&self, [i, j, k]: [usize; 3]) -> DVec3 {
        self.origin + DVec3::new(i as f64, j as f64, k as f64) * self.spacing_m
    }

    /// Index of sample `(i, j, k)` in x-fastest order.
    pub fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Samples `f` at every grid point, x fastest, then y, then z.
    pub fn sample(&self, f: impl Fn(DVec3) -> f64) -> Vec<f64> {
        let [nx, ny, nz] = self.dims;
        let mut values = Vec::with_capacity(nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    values.push(f(self.point([i, j, k])));
                }
            }
        }
        values
    }
}

/// The quad mesh that surface nets produce, before relaxation and triangulation.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct QuadMesh {
    /// One vertex per sheet per crossed cell, in cell order (see [`extract`]).
    pub positions: Vec<DVec3>,
    /// Quads wound counter-clockwise seen from outside (from the positive side).
    pub quads: Vec<[u32; 4]>,
}

/// Corner `c` of a cell is at offset `(c & 1, (c >> 1) & 1, (c >> 2) & 1)`.
fn corner_offset(c: usize) -> [usize; 3] {
    [c & 1, (c >> 1) & 1, (c >> 2) & 1]
}

/// The twelve edges of a cell as corner pairs; edge `4 * axis + n` runs along `axis` from
/// the `n`-th corner (in corner order) whose offset along `axis` is zero.
const EDGES: [[usize; 2]; 12] = [
    [0, 1],
    [2, 3],
    [4, 5],
    [6, 7],
    [0, 2],
    [1, 3],
    [4, 6],
    [5, 7],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// The six faces of a cell as corners in cyclic order. The order is fixed by the face's
/// position in the global grid, so two cells sharing a face list its samples identically.
const FACES: [[usize; 4]; 6] = [
    [0, 2, 6, 4],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [0, 1, 3, 2],
    [4, 5, 7, 6],
];

fn edge_between(a: usize, b: usize) -> usize {
    EDGES
        .iter()
        .position(|&[p, q]| (p == a && q == b) || (p == b && q == a))
        .unwrap_or(0)
}

/// The local edge index along `axis` starting at the corner with offset `start`.
fn edge_along(axis: usize, start: [usize; 3]) -> usize {
    let corner = start[0] | (start[1] << 1) | (start[2] << 2);
    let mut end = start;
    end[axis] = 1;
    edge_between(corner, end[0] | (end[1] << 1) | (end[2] << 2))
}

/// Links the crossing edges of one cell into loops, one per sheet of surface, and returns
/// for every edge its loop number (`u8::MAX` where the edge is not crossed) and the count.
fn cell_loops(values: &[f64; 8]) -> ([u8; 12], usize) {
    let inside = values.map(|v| v < 0.0);
    let mut parent: [usize; 12] = std::array::from_fn(|e| e);
    fn root(parent: &mut [usize; 12], mut e: usize) -> usize {
        while parent[e] != e {
            parent[e] = parent[parent[e]];
            e = parent[e];
        }
        e
    }
    let mut join = |a: usize, b: usize| {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    };
    for face in FACES {
        let sides: [usize; 4] = std::array::from_fn(|n| edge_between(face[n], face[(n + 1) % 4]));
        let crossed: Vec<usize> = (0..4)
            .filter(|&n| inside[face[n]] != inside[face[(n + 1) % 4]])
            .collect();
        match crossed.len() {
            2 => join(sides[crossed[0]], sides[crossed[1]]),
            4 => {
                // Diagonal pattern. If the face's centre is inside, the inside corners are
                // connected across it and the contour cuts off each outside corner;
                // otherwise it cuts off each inside corner.
                let centre = face.iter().map(|&c| values[c]).sum::<f64>();
                let centre_inside = centre < 0.0;
                for n in 0..4 {
                    if inside[face[n]] != centre_inside {
                        // Corner `n` is cut off: join its two sides.
                        join(sides[(n + 3) % 4], sides[n]);
                    }
                }
            }
            _ => {}
        }
    }
    let mut loop_of = [u8::MAX; 12];
    let mut loops = 0usize;
    let mut root_loop = [u8::MAX; 12];
    for (e, [a, b]) in EDGES.iter().enumerate() {
        if inside[*a] == inside[*b] {
            continue;
        }
        let r = root(&mut parent, e);
        if root_loop[r] == u8::MAX {
            root_loop[r] = loops as u8;
            loops += 1;
        }
        loop_of[e] = root_loop[r];
    }
    (loop_of, loops)
}

/// Runs surface nets on `values` sampled on `grid` (negative inside).
///
/// Vertices come in cell order — cells x fastest, then y, then z, a cell's loops in the order
/// of their lowest-numbered edge — each at the mean of its loop's edge crossings (linear
/// interpolation of the samples). Quads come per grid edge, axis by axis (x, y, z), edges in
/// sample order. Samples on the grid's boundary must be outside (non-negative); crossings
/// next to the boundary are skipped, which would leave holes.
pub(crate) fn extract(grid: &Grid, values: &[f64]) -> QuadMesh {
    let [nx, ny, nz] = grid.dims;
    let cells = [
        nx.saturating_sub(1),
        ny.saturating_sub(1),
        nz.saturating_sub(1),
    ];
    let cell_index = |[i, j, k]: [usize; 3]| i + cells[0] * (j + cells[1] * k);
    // Per cell and local edge, the vertex of the loop through that edge.
    let mut edge_vertex = vec![[u32::MAX; 12]; cells[0] * cells[1] * cells[2]];
    let mut positions = Vec::new();

    for k in 0..cells[2] {
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                let corner_sample = |c: usize| {
                    let [dx, dy, dz] = corner_offset(c);
                    [i + dx, j + dy, k + dz]
                };
                let corner_values: [f64; 8] =
                    std::array::from_fn(|c| values[grid.index(corner_sample(c))]);
                let (loop_of, loops) = cell_loops(&corner_values);
                if loops == 0 {
                    continue;
                }
                let first = positions.len() as u32;
                let mut sums = vec![(DVec3::ZERO, 0usize); loops];
                for (e, &[a, b]) in EDGES.iter().enumerate() {
                    if loop_of[e] == u8::MAX {
                        continue;
                    }
                    let (va, vb) = (corner_values[a], corner_values[b]);
                    let t = (va / (va - vb)).clamp(0.0, 1.0);
                    let pa = grid.point(corner_sample(a));
                    let pb = grid.point(corner_sample(b));
                    let sum = &mut sums[loop_of[e] as usize];
                    sum.0 += pa + (pb - pa) * t;
                    sum.1 += 1;
                }
                positions.extend(sums.iter().map(|&(sum, n)| sum / n as f64));
                let slot = &mut edge_vertex[cell_index([i, j, k])];
                for e in 0..12 {
                    if loop_of[e] != u8::MAX {
                        slot[e] = first + u32::from(loop_of[e]);
                    }
                }
            }
        }
    }

    let mut quads = Vec::new();
    for axis in 0..3 {
        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let s = [i, j, k];
                    if s[axis] + 1 >= grid.dims[axis] || s[b] == 0 || s[c] == 0 {
                        continue;
                    }
                    if s[b] + 1 >= grid.dims[b] || s[c] + 1 >= grid.dims[c] {
                        continue;
                    }
                    let mut t = s;
                    t[axis] += 1;
                    let (v0, v1) = (values[grid.index(s)], values[grid.index(t)]);
                    let (in0, in1) = (v0 < 0.0, v1 < 0.0);
                    if in0 == in1 {
                        continue;
                    }
                    // The four cells around the edge, counter-clockwise seen from +axis.
                    let mut quad = [0u32; 4];
                    for (n, (ob, oc)) in [(0, 0), (1, 0), (1, 1), (0, 1)].into_iter().enumerate() {
                        let mut cell = s;
                        cell[b] -= ob;
                        cell[c] -= oc;
                        let mut start = [0; 3];
                        start[b] = ob;
                        start[c] = oc;
                        quad[n] = edge_vertex[cell_index(cell)][edge_along(axis, start)];
                    }
                    if in1 {
                        // The outside is towards -axis.
                        quad.reverse();
                    }
                    quads.push(quad);
                }
            }
        }
    }
    QuadMesh { positions, quads }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn a_single_corner_makes_one_loop_and_opposite_corners_two() {
        let mut values = [1.0; 8];
        values[0] = -1.0;
        assert_eq!(cell_loops(&values).1, 1);
        values[7] = -1.0;
        assert_eq!(cell_loops(&values).1, 2);
        // Diagonal on one face: separate unless the face centre is inside.
        let mut values = [1.0; 8];
        values[0] = -1.0;
        values[3] = -1.0;
        assert_eq!(cell_loops(&values).1, 2);
        values[0] = -3.0;
        values[3] = -3.0;
        assert_eq!(cell_loops(&values).1, 1);
    }

    #[test]
    fn a_sphere_becomes_a_closed_outward_quad_mesh() {
        let grid = Grid {
            origin: DVec3::splat(-1.0),
            spacing_m: DVec3::splat(0.2),
            dims: [11, 11, 11],
        };
        let values = grid.sample(|p| p.length() - 0.7);
        let mesh = extract(&grid, &values);
        assert!(!mesh.quads.is_empty());
        // Every directed edge appears once and its reverse once: closed and consistent.
        let mut edges = std::collections::HashMap::new();
        for q in &mesh.quads {
            for n in 0..4 {
                *edges.entry((q[n], q[(n + 1) % 4])).or_insert(0) += 1;
            }
            // Outward: the quad's normal points away from the centre.
            let [a, b, c, d] = q.map(|v| mesh.positions[v as usize]);
            let normal = (c - a).cross(d - b);
            assert!(normal.dot(a + b + c + d) > 0.0);
        }
        for (&(u, v), &n) in &edges {
            assert_eq!(n, 1);
            assert_eq!(edges.get(&(v, u)), Some(&1));
        }
    }
}
