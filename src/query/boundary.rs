//! The stick-slip boundary `M = 0` (or any level of the margin) in the plane
//! of two parameters, traced on the velocity margin itself (never read off a
//! grid's colours): the margin is evaluated at the nodes of a grid, every
//! grid edge whose ends lie on different sides of the level is refined by
//! Brent's method, and within each cell the crossings are joined as marching
//! squares does (a saddle cell is resolved by the margin at its centre).
//! Chaining the joins through the cells gives each connected curve of
//! `M = level` as its own branch, so roots of different curves are never
//! joined into one polyline and every segment stays inside a cell whose
//! corners change side.

use crate::engine::method::Engine;
use crate::problem::fields::Field;
use crate::problem::scenario::Scenario;
use crate::query::margin::{margin, parameter_root};

/// The boundary as branches: each a connected polyline of `M = level`
/// (closed curves repeat their first point at the end).
pub type Branches = Vec<Vec<(f64, f64)>>;

/// Whether a scenario's designs are integrated (a millisecond each) rather
/// than solved in closed form: maps and traces use coarser grids then. Read
/// from the file's model and engine alone, since a sweep's base design may
/// lack the swept values.
pub fn costly(scenario: &Scenario) -> bool {
    scenario.simulation.engine == Some(Engine::Numerical) || !scenario.design.is_ideal_stiction()
}

/// The margin minus the level at every node, and the curves where it is zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Traced {
    /// `excess[i][j]`: `M − level` at `xs[i]`, `ys[j]`; `None` where the point is not a valid design.
    pub excess: Vec<Vec<Option<f64>>>,
    /// Each connected curve of `M = level`, as `(x, y)` points in the two parameters' units.
    pub branches: Branches,
}

/// Which grid edge a crossing lies on: `(i, j)` to `(i + 1, j)` or to `(i, j + 1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Edge {
    AlongX(usize, usize),
    AlongY(usize, usize),
}

/// Trace `M = level` (0: the stick-slip boundary) over the grid `xs × ys`
/// (each increasing) with every other field as in `scenario`.
pub fn trace(scenario: &Scenario, (x, xs): (Field, &[f64]), (y, ys): (Field, &[f64]), level: f64) -> Traced {
    let at = |xv: f64, yv: f64| {
        let mut point = *scenario;
        x.set(&mut point, xv);
        y.set(&mut point, yv);
        point
    };
    // The nodes are independent: columns on rayon's workers, each under the caller's token.
    use rayon::prelude::*;
    let column = |xv: &f64| -> Vec<Option<f64>> {
        ys.iter()
            .map(|&yv| margin(&at(*xv, yv)).ok().map(|m| m - level))
            .collect()
    };
    let excess: Vec<Vec<Option<f64>>> = xs.par_iter().map(crate::numerics::cancel::carried(column)).collect();
    // The safe side is `M > level`, as the maps colour it.
    let side = |i: usize, j: usize| excess[i][j].map(|g| g > 0.0);
    let changes = |a: (usize, usize), b: (usize, usize)| match (side(a.0, a.1), side(b.0, b.1)) {
        (Some(p), Some(q)) => p != q,
        _ => false,
    };
    // A root on an edge; where root finding fails (e.g. an invalid design
    // inside the edge), the linear interpolation of the ends' margins.
    let interpolate = |lo: f64, hi: f64, g0: f64, g1: f64| lo + (hi - lo) * g0 / (g0 - g1);
    let crossing = |edge: Edge| -> (f64, f64) {
        match edge {
            Edge::AlongX(i, j) => {
                let (g0, g1) = (excess[i][j].unwrap_or(0.0), excess[i + 1][j].unwrap_or(0.0));
                let root = parameter_root(&at(xs[i], ys[j]), x, xs[i], xs[i + 1], level)
                    .unwrap_or_else(|_| interpolate(xs[i], xs[i + 1], g0, g1));
                (root, ys[j])
            }
            Edge::AlongY(i, j) => {
                let (g0, g1) = (excess[i][j].unwrap_or(0.0), excess[i][j + 1].unwrap_or(0.0));
                let root = parameter_root(&at(xs[i], ys[j]), y, ys[j], ys[j + 1], level)
                    .unwrap_or_else(|_| interpolate(ys[j], ys[j + 1], g0, g1));
                (xs[i], root)
            }
        }
    };
    let (nx, ny) = (xs.len(), ys.len());
    // Index of each crossing point, per edge.
    let mut edges: Vec<Edge> = Vec::new();
    let mut along_x = vec![vec![None; ny]; nx];
    let mut along_y = vec![vec![None; ny]; nx];
    for i in 0..nx {
        for j in 0..ny {
            if i + 1 < nx && changes((i, j), (i + 1, j)) {
                along_x[i][j] = Some(edges.len());
                edges.push(Edge::AlongX(i, j));
            }
            if j + 1 < ny && changes((i, j), (i, j + 1)) {
                along_y[i][j] = Some(edges.len());
                edges.push(Edge::AlongY(i, j));
            }
        }
    }
    // Each crossing is a root search of its own: on rayon's workers too.
    let points: Vec<(f64, f64)> = edges
        .par_iter()
        .map(crate::numerics::cancel::carried(|e: &Edge| crossing(*e)))
        .collect();
    // Join the crossings within each cell (at most two segments a cell).
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); points.len()];
    let mut join = |a: usize, b: usize| {
        neighbours[a].push(b);
        neighbours[b].push(a);
    };
    for i in 0..nx.saturating_sub(1) {
        for j in 0..ny.saturating_sub(1) {
            let corners = [side(i, j), side(i + 1, j), side(i + 1, j + 1), side(i, j + 1)];
            if corners.iter().any(Option::is_none) {
                continue;
            }
            // Bottom, right, top, left.
            let edges = [along_x[i][j], along_y[i + 1][j], along_x[i][j + 1], along_y[i][j]];
            match edges {
                [Some(b), Some(r), Some(t), Some(l)] => {
                    // A saddle: the centre tells whether the bottom-left and
                    // top-right corners are connected through the cell.
                    let centre = margin(&at(0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1])))
                        .ok()
                        .map(|m| m - level > 0.0);
                    if centre == corners[0] {
                        join(b, r);
                        join(t, l);
                    } else {
                        join(b, l);
                        join(r, t);
                    }
                }
                _ => {
                    let found: Vec<usize> = edges.iter().flatten().copied().collect();
                    if let [a, b] = found[..] {
                        join(a, b);
                    }
                }
            }
        }
    }
    Traced {
        branches: chain(&points, &neighbours),
        excess,
    }
}

/// Walk the joins into polylines: open curves from their lower-numbered end
/// first, then the closed ones.
fn chain(points: &[(f64, f64)], neighbours: &[Vec<usize>]) -> Branches {
    let mut visited = vec![false; points.len()];
    let mut branches = Branches::new();
    let walk = |start: usize, visited: &mut [bool]| {
        let mut line = vec![points[start]];
        visited[start] = true;
        let mut current = start;
        while let Some(&next) = neighbours[current].iter().find(|&&n| !visited[n]) {
            visited[next] = true;
            line.push(points[next]);
            current = next;
        }
        if line.len() > 2 && neighbours[current].contains(&start) {
            line.push(points[start]);
        }
        line
    };
    for start in 0..points.len() {
        if !visited[start] && neighbours[start].len() == 1 {
            branches.push(walk(start, &mut visited));
        }
    }
    for start in 0..points.len() {
        if !visited[start] && neighbours[start].len() == 2 {
            branches.push(walk(start, &mut visited));
        }
    }
    branches
}
