//! Simple mesh generators for tests, benchmarks and examples: a structured
//! rectangle of quads or triangles with its four sides tagged, and a random
//! (but reproducible) distortion of interior nodes.

use super::{CellKind, Mesh};
use crate::error::{FemError, Result};

/// The most cells [`structured_rectangle`] builds (about 4 GB of mesh data as quads).
pub const MAX_RECTANGLE_CELLS: usize = 20_000_000;

/// A structured `nx` x `ny` mesh of the rectangle `[x0, x0+lx] x [y0, y0+ly]`.
///
/// With `CellKind::Tri3` each quad is split along alternating diagonals. The sides are
/// tagged `left`, `right`, `bottom`, `top`; all cells are in region 0. Quadratic kinds
/// (`Tri6`, `Quad9`) give the linear mesh through [`Mesh::to_quadratic`].
pub fn structured_rectangle(
    nx: usize,
    ny: usize,
    origin: [f64; 2],
    size: [f64; 2],
    kind: CellKind,
) -> Result<Mesh> {
    if nx == 0 || ny == 0 {
        return Err(FemError::InvalidInput(format!(
            "structured rectangle needs at least one cell each way, got {nx} x {ny}"
        )));
    }
    // Refuse sizes whose arrays could not be allocated before allocating them (an
    // allocation failure aborts the process, it cannot be caught).
    let cells = nx.checked_mul(ny).filter(|&c| c <= MAX_RECTANGLE_CELLS);
    if cells.is_none() {
        return Err(FemError::InvalidInput(format!(
            "structured rectangle of {nx} x {ny} cells is too large; allowed: at most {MAX_RECTANGLE_CELLS} cells"
        )));
    }
    if !(size[0] > 0.0 && size[1] > 0.0) {
        return Err(FemError::InvalidInput(format!(
            "structured rectangle needs a positive size, got {} x {}",
            size[0], size[1]
        )));
    }
    if kind.is_quadratic() {
        return structured_rectangle(nx, ny, origin, size, kind.linear())?.to_quadratic();
    }
    let id = |i: usize, j: usize| j * (nx + 1) + i;
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            nodes.push([
                origin[0] + size[0] * i as f64 / nx as f64,
                origin[1] + size[1] * j as f64 / ny as f64,
            ]);
        }
    }
    let mut cells = Vec::new();
    for j in 0..ny {
        crate::interrupt::check()?;
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if !kind.is_triangle() {
                cells.push((CellKind::Quad4, vec![a, b, c, d]));
            } else if (i + j) % 2 == 0 {
                cells.push((CellKind::Tri3, vec![a, b, c]));
                cells.push((CellKind::Tri3, vec![a, c, d]));
            } else {
                cells.push((CellKind::Tri3, vec![a, b, d]));
                cells.push((CellKind::Tri3, vec![b, c, d]));
            }
        }
    }
    let n_cells = cells.len();
    let mut mesh = Mesh::new(nodes, &cells, vec![0; n_cells])?;
    let (lo, hi) = (
        [origin[0], origin[1]],
        [origin[0] + size[0], origin[1] + size[1]],
    );
    let tol = 1e-9 * size[0].max(size[1]);
    mesh.tag_boundary_where("left", |p| (p[0] - lo[0]).abs() < tol)?;
    mesh.tag_boundary_where("right", |p| (p[0] - hi[0]).abs() < tol)?;
    mesh.tag_boundary_where("bottom", |p| (p[1] - lo[1]).abs() < tol)?;
    mesh.tag_boundary_where("top", |p| (p[1] - hi[1]).abs() < tol)?;
    Ok(mesh)
}

/// Moves every node not on the boundary by a reproducible pseudo-random offset of at
/// most `fraction` times the local cell size `h` in each direction. On a quadratic
/// mesh the mid and centre nodes move independently (curved cells); to distort a
/// straight-sided quadratic mesh, distort the linear one, then [`Mesh::to_quadratic`].
pub fn distort_interior(mesh: &mut Mesh, fraction: f64, h: f64, seed: u64) -> Result<()> {
    let mut on_boundary = vec![false; mesh.n_nodes()];
    for n in mesh.exterior_nodes() {
        on_boundary[n] = true;
    }
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut nodes = mesh.nodes().to_vec();
    for (i, p) in nodes.iter_mut().enumerate() {
        let (dx, dy) = (next(), next());
        if !on_boundary[i] {
            p[0] += fraction * h * dx;
            p[1] += fraction * h * dy;
        }
    }
    mesh.set_nodes(nodes)
}
