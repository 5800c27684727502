//! Neighbour search: a cell list periodic in `x` (minimum image), open in `y`, and
//! per-particle pair lists built from it (METHOD.md §4.6, "minimum-image neighbour search").
//!
//! * [`CellList`] bins particles into cells at least one interaction radius `r_c` wide
//!   (counting sort, `O(N)`); a particle's neighbours are then among the 3 × 3 cells around
//!   its own, with the `x` columns wrapped periodically (and de-duplicated when there are
//!   fewer than three columns). The minimum-image convention needs `lx ≥ 2 r_c`; then at
//!   most one periodic image of any particle lies within `r_c` (pairs are `r < r_c`).
//! * [`NeighborList`] stores, for every particle `a`, the pairs `(b, x_ab, y_ab, F(r_ab))`
//!   with `x_ab = x_a − x_b` under the minimum image and `F = (dW/dr)/r` the kernel gradient
//!   factor, so that `∇_a W_ab = F x_ab`. It is built once per step (at the new positions)
//!   and reused by the velocity gradient and the next step's rates. Each particle owns a
//!   fixed-stride slot (the stride grows when needed), so the build is a parallel *gather*:
//!   every particle writes only its own slot and the order of its pairs is the cell order,
//!   independent of the number of threads.

use super::SphError;
use rayon::prelude::*;

/// Particles handled per rayon task; keeps scheduling overhead small for cheap loops.
pub(crate) const PAR_MIN_LEN: usize = 64;

/// Largest number of cell rows accepted; a larger `y` extent means particles have escaped.
const MAX_CELL_ROWS: usize = 1 << 22;

/// A cell list on the strip `[0, lx) × ℝ`, periodic in `x`.
#[derive(Clone, Debug)]
pub struct CellList {
    lx: f64,
    radius: f64,
    ncx: usize,
    ncy: usize,
    inv_wx: f64,
    inv_wy: f64,
    y0: f64,
    /// `start[c]..start[c+1]` indexes `items` for cell `c = cy * ncx + cx`.
    start: Vec<u32>,
    /// Particle indices sorted by cell (stable: increasing index within a cell).
    items: Vec<u32>,
    /// Cell of every particle.
    cell: Vec<u32>,
    /// For every column, the distinct neighbouring columns (up to three).
    columns: Vec<[u32; 3]>,
    column_count: Vec<u8>,
    /// Scratch fill cursor per cell (kept to avoid an allocation per build).
    cursor: Vec<u32>,
}

impl CellList {
    /// A cell list for interaction radius `radius` in a strip of width `lx`.
    ///
    /// Fails with [`SphError::BoxTooNarrow`] if `lx < 2 radius` and with
    /// [`SphError::InvalidParameter`] for non-positive or non-finite inputs.
    pub fn new(lx: f64, radius: f64) -> Result<Self, SphError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(super::invalid("radius", radius, "must be positive and finite"));
        }
        if !(lx.is_finite() && lx > 0.0) {
            return Err(super::invalid("lx", lx, "must be positive and finite"));
        }
        if lx < 2.0 * radius {
            return Err(SphError::BoxTooNarrow { lx, radius });
        }
        let ncx = ((lx / radius).floor() as usize).max(1);
        let mut columns = Vec::with_capacity(ncx);
        let mut column_count = Vec::with_capacity(ncx);
        for cx in 0..ncx {
            let mut cols = [0u32; 3];
            let mut n = 0usize;
            for d in [ncx - 1, 0, 1] {
                let c = ((cx + d) % ncx) as u32;
                if !cols[..n].contains(&c) {
                    cols[n] = c;
                    n += 1;
                }
            }
            columns.push(cols);
            column_count.push(n as u8);
        }
        Ok(CellList {
            lx,
            radius,
            ncx,
            ncy: 0,
            inv_wx: ncx as f64 / lx,
            inv_wy: 1.0 / radius,
            y0: 0.0,
            start: Vec::new(),
            items: Vec::new(),
            cell: Vec::new(),
            columns,
            column_count,
            cursor: Vec::new(),
        })
    }

    /// Strip width.
    pub fn lx(&self) -> f64 {
        self.lx
    }

    /// Interaction radius the cells are sized for.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Minimum-image `x` separation: maps `dx ∈ (−lx, lx)` into `[−lx/2, lx/2]`.
    #[inline(always)]
    pub fn min_image(&self, dx: f64) -> f64 {
        let half = 0.5 * self.lx;
        if dx > half {
            dx - self.lx
        } else if dx < -half {
            dx + self.lx
        } else {
            dx
        }
    }

    /// Bin the particles. Every `x` must lie in `[0, lx)` and every coordinate be finite.
    pub fn build(&mut self, x: &[f64], y: &[f64]) -> Result<(), SphError> {
        if x.len() != y.len() {
            return Err(SphError::InconsistentParticles(format!(
                "x has {} entries, y has {}",
                x.len(),
                y.len()
            )));
        }
        let n = x.len();
        let mut ymin = f64::INFINITY;
        let mut ymax = f64::NEG_INFINITY;
        for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
            if !(xi >= 0.0 && xi < self.lx && yi.is_finite()) {
                return Err(SphError::OutOfDomain {
                    index: i,
                    x: xi,
                    y: yi,
                    lx: self.lx,
                });
            }
            ymin = ymin.min(yi);
            ymax = ymax.max(yi);
        }
        if n == 0 {
            ymin = 0.0;
            ymax = 0.0;
        }
        let rows = ((ymax - ymin) * self.inv_wy).floor() + 1.0;
        if !(rows <= MAX_CELL_ROWS as f64) {
            return Err(SphError::InconsistentParticles(format!(
                "particles span y in [{ymin}, {ymax}], more than {MAX_CELL_ROWS} cell rows: \
                 particles have escaped the domain"
            )));
        }
        self.ncy = rows as usize;
        self.y0 = ymin;
        let ncells = self.ncx * self.ncy;
        self.start.clear();
        self.start.resize(ncells + 1, 0);
        self.cell.resize(n, 0);
        for i in 0..n {
            let c = self.cell_of(x[i], y[i]);
            self.cell[i] = c as u32;
            self.start[c + 1] += 1;
        }
        for c in 0..ncells {
            self.start[c + 1] += self.start[c];
        }
        self.items.resize(n, 0);
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.start[..ncells]);
        for i in 0..n {
            let c = self.cell[i] as usize;
            self.items[self.cursor[c] as usize] = i as u32;
            self.cursor[c] += 1;
        }
        Ok(())
    }

    /// Cell index of a point (clamped into the grid in `y`).
    #[inline(always)]
    fn cell_of(&self, x: f64, y: f64) -> usize {
        let cx = ((x * self.inv_wx) as usize).min(self.ncx - 1);
        let fy = (y - self.y0) * self.inv_wy;
        let cy = if fy <= 0.0 {
            0
        } else {
            (fy as usize).min(self.ncy - 1)
        };
        cy * self.ncx + cx
    }

    /// Call `f(b)` for every particle in the 3 × 3 cells around the point `(x, y)` (the point
    /// is binned like a particle; `x` is wrapped into `[0, lx)` first). Every particle within
    /// `radius` of the point is visited exactly once; others may be visited too.
    pub fn for_each_candidate(&self, x: f64, y: f64, mut f: impl FnMut(usize)) {
        if self.ncy == 0 || self.items.is_empty() {
            return;
        }
        let xw = x.rem_euclid(self.lx);
        let xw = if xw >= self.lx { 0.0 } else { xw };
        let c = self.cell_of(xw, y);
        self.visit_stencil(c, &mut f);
    }

    #[inline(always)]
    fn visit_stencil(&self, c: usize, f: &mut impl FnMut(usize)) {
        let cx = c % self.ncx;
        let cy = c / self.ncx;
        let cols = &self.columns[cx][..self.column_count[cx] as usize];
        let lo = cy.saturating_sub(1);
        let hi = (cy + 1).min(self.ncy - 1);
        for row in lo..=hi {
            for &col in cols {
                let cell = row * self.ncx + col as usize;
                let (s, e) = (self.start[cell] as usize, self.start[cell + 1] as usize);
                for &b in &self.items[s..e] {
                    f(b as usize);
                }
            }
        }
    }
}

/// One neighbour `b` of a particle `a`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pair {
    /// Index of the neighbour `b`.
    pub j: u32,
    /// `x_a − x_b` under the minimum image.
    pub dx: f64,
    /// `y_a − y_b`.
    pub dy: f64,
    /// Kernel gradient factor `F(r_ab) = (dW/dr)/r`, so `∇_a W_ab = F (dx, dy)`.
    pub f: f64,
}

/// Per-particle neighbour lists (fixed stride per particle; see the module documentation).
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    stride: usize,
    counts: Vec<u32>,
    pairs: Vec<Pair>,
}

impl NeighborList {
    /// An empty list.
    pub fn new() -> Self {
        NeighborList {
            stride: 32,
            counts: Vec::new(),
            pairs: Vec::new(),
        }
    }

    /// Build the lists for all particles from a cell list built on the same positions.
    ///
    /// For each particle `a`, the pairs are all `b ≠ a` with `r_ab < cells.radius()` for
    /// which `keep(a, b)` holds; `grad(r²)` gives the stored gradient factor. Parallel over
    /// `a` (gather); the result does not depend on the number of threads.
    ///
    /// Fails with [`SphError::InconsistentParticles`] if `cells` was built for a different
    /// number of particles or `x` and `y` differ in length.
    pub fn build<K, G>(
        &mut self,
        cells: &CellList,
        x: &[f64],
        y: &[f64],
        keep: K,
        grad: G,
    ) -> Result<(), SphError>
    where
        K: Fn(usize, usize) -> bool + Sync,
        G: Fn(f64) -> f64 + Sync,
    {
        let n = x.len();
        if y.len() != n || cells.cell.len() != n {
            return Err(SphError::InconsistentParticles(format!(
                "neighbour build for {} x, {} y, but the cell list holds {} particles",
                n,
                y.len(),
                cells.cell.len()
            )));
        }
        let r2max = cells.radius * cells.radius;
        self.counts.resize(n, 0);
        loop {
            let stride = self.stride;
            self.pairs.resize(n * stride, Pair::default());
            self.pairs
                .par_chunks_mut(stride)
                .zip(self.counts.par_iter_mut())
                .enumerate()
                .with_min_len(PAR_MIN_LEN)
                .for_each(|(a, (slot, count))| {
                    let (xa, ya) = (x[a], y[a]);
                    let mut k = 0usize;
                    cells.visit_stencil(cells.cell[a] as usize, &mut |b| {
                        if b == a {
                            return;
                        }
                        let dx = cells.min_image(xa - x[b]);
                        let dy = ya - y[b];
                        let r2 = dx * dx + dy * dy;
                        if r2 < r2max && keep(a, b) {
                            if k < stride {
                                slot[k] = Pair {
                                    j: b as u32,
                                    dx,
                                    dy,
                                    f: grad(r2),
                                };
                            }
                            k += 1;
                        }
                    });
                    *count = k as u32;
                });
            let max = self.counts.iter().copied().max().unwrap_or(0) as usize;
            if max <= stride {
                break;
            }
            // Rare: grow the stride with some headroom and rebuild.
            self.stride = max + max / 4 + 4;
        }
        Ok(())
    }

    /// Number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// True if built for no particles.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// The neighbours of particle `a`.
    #[inline(always)]
    pub fn of(&self, a: usize) -> &[Pair] {
        let s = a * self.stride;
        &self.pairs[s..s + self.counts[a] as usize]
    }

    /// Total number of stored (directed) pairs.
    pub fn total_pairs(&self) -> usize {
        self.counts.iter().map(|&c| c as usize).sum()
    }
}
