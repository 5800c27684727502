//! Neighbour search: a cell list periodic in `x` (minimum image), open in `y`, and
//! per-particle Verlet/pair lists built from it (METHOD.md §4.6, "minimum-image neighbour
//! search").
//!
//! * [`CellList`] bins particles into cells at least one search radius wide (counting sort,
//!   `O(N)`); a particle's neighbours are then among the 3 × 3 cells around its own, with the
//!   `x` columns wrapped periodically (and de-duplicated when there are fewer than three
//!   columns). The minimum-image convention needs `lx ≥ 2 r` for the search radius `r`; then
//!   at most one periodic image of any particle lies within `r` (pairs are `r_ab < r`).
//! * [`NeighborList`] keeps Verlet candidate lists (radius `r_c + skin`, rebuilt only when some
//!   particle has moved more than `skin/2`) and, refreshed at every update, the pairs
//!   `(b, x_ab, y_ab, F(r_ab))` with `r_ab < r_c`, `x_ab = x_a − x_b` under the minimum image
//!   and `F = (dW/dr)/r` the kernel gradient factor, so that `∇_a W_ab = F x_ab`. One update
//!   per step (at the new positions) serves the velocity gradient and the next step's rates.
//!   Each particle owns a fixed-stride slot, so both passes are parallel *gathers*: every
//!   particle writes only its own slot, and its pairs are in ascending neighbour index, which
//!   depends neither on the number of threads nor on the rebuild history. The cost is linear
//!   in the particle count.
//! * [`NeighborList::update_with`] runs a per-particle pass right after each particle's pairs
//!   are refreshed (the integrator computes `κ` there). At scale the pair storage does not
//!   fit in any cache (32 B a pair, ~28 pairs a particle: 20 MB at 22 500 fluid particles,
//!   73 MB at 81 000), so every sweep over it streams from memory; fused, the end of a step
//!   sweeps it once instead of twice: at 81 000 fluid particles (callgrind, 8 MB last-level
//!   cache) the step's last-level read misses fell from 36 to 23 cache lines per fluid
//!   particle-step, at the same instruction count.
//!
//! **Particle order.** The lists are built for the particles in storage order. The channel
//! lattice is stored row by row, and a row stays a row in a channel flow, so a particle's
//! neighbours lie in a band of seven rows around its own and the gathers hit the caches
//! (at 150 × 150 the band is 67 kB of packed neighbour data); sorting the particles along a
//! space-filling curve would not remove misses here (measured, `docs/performance.md`).

use super::SphError;
use rayon::prelude::*;

/// Particles handled per rayon task; keeps scheduling overhead small.
pub(crate) const PAR_MIN_LEN: usize = 32;

/// Items per rayon task of the `O(N)` loops with a few operations per particle (packing,
/// kick–drift, guards), so that a task is a few µs of work.
pub(crate) const PAR_MIN_CHUNK: usize = 1024;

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
    /// Positions in `items` order, for contiguous reads during the search.
    sorted_pos: Vec<[f64; 2]>,
}

impl CellList {
    /// A cell list for interaction radius `radius` in a strip of width `lx`.
    ///
    /// Fails with [`SphError::BoxTooNarrow`] if `lx < 2 radius` and with
    /// [`SphError::InvalidParameter`] for non-positive or non-finite inputs.
    pub fn new(lx: f64, radius: f64) -> Result<Self, SphError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(super::invalid(
                "radius",
                radius,
                "must be positive and finite",
            ));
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
            sorted_pos: Vec::new(),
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
        if rows.is_nan() || rows > MAX_CELL_ROWS as f64 {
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
        self.sorted_pos.clear();
        self.sorted_pos
            .extend(self.items.iter().map(|&i| [x[i as usize], y[i as usize]]));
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

    /// Call `f(s, e)` for the ranges `items[s..e]` of the 3 × 3 cells around cell `c`.
    #[inline(always)]
    fn stencil_ranges(&self, c: usize, mut f: impl FnMut(usize, usize)) {
        let cx = c % self.ncx;
        let cy = c / self.ncx;
        let cols = &self.columns[cx][..self.column_count[cx] as usize];
        let lo = cy.saturating_sub(1);
        let hi = (cy + 1).min(self.ncy - 1);
        for row in lo..=hi {
            for &col in cols {
                let cell = row * self.ncx + col as usize;
                f(self.start[cell] as usize, self.start[cell + 1] as usize);
            }
        }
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

/// True if a per-particle loop over `n` particles should run on the rayon pool: with one
/// thread, or few particles, the pool's dispatch latency (a futex wake per call) costs more
/// than the loop. Every per-particle result is computed by the same sequential code either
/// way, so the choice never changes a result.
#[inline]
pub(crate) fn use_parallel(n: usize) -> bool {
    n >= PAR_MIN_PARTICLES && rayon::current_num_threads() > 1
}

/// [`use_parallel`] for a loop run in tasks of at least `min_len` items: also needs four
/// tasks' worth of items, so that the cheap `O(N)` loops ([`PAR_MIN_CHUNK`]) stay serial in
/// small scenes, where a dispatch to the pool costs more than they do.
#[inline]
pub(crate) fn use_parallel_min(n: usize, min_len: usize) -> bool {
    n >= 4 * min_len && use_parallel(n)
}

/// Smallest particle count for which the per-particle gather loops go parallel. First set
/// to 1024 on 2026-12-15, when every parallel call from the main thread cost two thread
/// wake-ups (an SPH step at 460 particles took 337 µs parallel against 175–187 µs serial).
/// Since the run loop steps on a pool worker (`crate::parallel::on_pool`), measured
/// 2026-12-21 on 2 cores (`benches/coupled_step.rs` `sph_only`, 40 across = 460 particles,
/// alternating builds): while the host was slow, 156–219 µs (median of 4: 166) with these
/// loops parallel against 272–287 µs serial; while it was fast, 85–132 µs against 104–114,
/// and the coupled Hookean step 785–913 µs against 748–852, a wash. The default scene (260
/// particles, `farm-bench --vs`, two sets of 3 pairs) gave wall ratios 0.969 and 1.058.
/// Results are identical either way; 128 keeps the tiniest test scenes serial.
pub(crate) const PAR_MIN_PARTICLES: usize = 128;

/// Run `body` over the items of a rayon indexed iterator `$par` or of its serial twin `$ser`
/// (same item type), choosing with [`use_parallel`].
/// `gather_loop!(min_len = L, …)` sets the items per rayon task (default [`PAR_MIN_LEN`]).
macro_rules! gather_loop {
    ($n:expr, $par:expr, $ser:expr, $body:expr) => {
        $crate::sph::neighbors::gather_loop!(
            $n,
            min_len = $crate::sph::neighbors::PAR_MIN_LEN,
            $par,
            $ser,
            $body
        )
    };
    ($n:expr, min_len = $len:expr, $par:expr, $ser:expr, $body:expr) => {{
        let body = $body;
        let len = $len;
        if $crate::sph::neighbors::use_parallel_min($n, len) {
            $par.with_min_len(len).for_each(&body)
        } else {
            $ser.for_each(&body)
        }
    }};
}
pub(crate) use gather_loop;

/// Pairs per particle handled by the vectorised kernel evaluation of the refresh (more fall
/// back to a scalar loop; a lattice at `h = Δx` has about 24).
const REFRESH_BUF: usize = 64;

/// Minimum image of `dx ∈ (−lx, lx)` with the constants hoisted by the caller.
#[inline(always)]
fn min_image(dx: f64, lx: f64, half: f64) -> f64 {
    if dx > half {
        dx - lx
    } else if dx < -half {
        dx + lx
    } else {
        dx
    }
}

/// Sort a short, nearly sorted slice (candidate lists: a few dozen entries in a few ascending
/// runs), cheaper here than the general-purpose sort.
fn insertion_sort(v: &mut [u32]) {
    for i in 1..v.len() {
        let x = v[i];
        let mut j = i;
        while j > 0 && v[j - 1] > x {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = x;
    }
}

/// What the pair refresh of one particle reads.
struct RefreshCtx<'a, G> {
    pos: &'a [[f64; 2]],
    cand: &'a [u32],
    cand_counts: &'a [u32],
    stride: usize,
    lx: f64,
    half: f64,
    r2max: f64,
    grad: &'a G,
}

impl<G: Fn(f64) -> f64> RefreshCtx<'_, G> {
    /// Write the pairs of particle `a` (candidates with `r_ab < r_c`, in candidate order)
    /// into the front of `slot`; returns their number. Not inlined, so that the kernel
    /// loop stays vectorised whatever pass is fused after it (inlined together with the `κ`
    /// pass it ran scalar: 2.2× the instructions of this loop, callgrind).
    #[inline(never)]
    fn refresh(&self, a: usize, slot: &mut [Pair]) -> usize {
        let (lx, half, r2max) = (self.lx, self.half, self.r2max);
        let pos = self.pos;
        let [xa, ya] = pos[a];
        let s = a * self.stride;
        let c = &self.cand[s..s + self.cand_counts[a] as usize];
        let slot = &mut slot[..c.len()];
        // Contiguous copy of the pairs' r², so that the kernel evaluation below (square
        // root and division bound) runs as a vectorisable loop.
        let mut buf = [0.0f64; REFRESH_BUF];
        let mut k = 0usize;
        for &b in c {
            let [xb, yb] = pos[b as usize];
            let dx = min_image(xa - xb, lx, half);
            let dy = ya - yb;
            let r2 = dx * dx + dy * dy;
            // Branch-free compaction (k ≤ index of b < slot length).
            slot[k] = Pair {
                j: b,
                dx,
                dy,
                f: r2,
            };
            buf[k.min(REFRESH_BUF - 1)] = r2;
            k += (r2 < r2max) as usize;
        }
        let grad = self.grad;
        if k <= REFRESH_BUF {
            for v in &mut buf[..k] {
                *v = grad(*v);
            }
            for (p, &f) in slot[..k].iter_mut().zip(&buf[..k]) {
                p.f = f;
            }
        } else {
            for p in &mut slot[..k] {
                p.f = grad(p.f);
            }
        }
        k
    }
}

/// Per-particle neighbour lists: Verlet candidate lists plus the per-step pair lists.
///
/// * **Candidates** (rebuilt rarely): for every `a`, all `b ≠ a` with
///   `r_ab < r_c + skin` and `keep(a, b)`, found with the cell list. They stay valid while no
///   particle has moved more than `skin/2` since the rebuild (then no pair can have come
///   closer than `r_c` without being a candidate); [`NeighborList::update`] tracks the largest
///   displacement (minimum image) and rebuilds when it is exceeded.
/// * **Pairs** (every update): the candidates with `r_ab < r_c` at the current positions,
///   with `x_ab` and the gradient factor, in ascending neighbour index. The order does not
///   depend on the cell layout or on when the candidates were last rebuilt, so a run restarted
///   from a checkpoint (fresh rebuild) continues bit for bit.
///
/// Storage is one fixed-stride slot per particle (the stride grows when a particle has more
/// candidates), so both passes are gathers.
#[derive(Clone, Debug)]
pub struct NeighborList {
    radius: f64,
    skin: f64,
    stride: usize,
    cand_counts: Vec<u32>,
    cand: Vec<u32>,
    counts: Vec<u32>,
    pairs: Vec<Pair>,
    x_ref: Vec<f64>,
    y_ref: Vec<f64>,
    /// Scratch: packed positions for the refresh.
    pos: Vec<[f64; 2]>,
    valid: bool,
    rebuilds: u64,
}

impl NeighborList {
    /// Lists for interaction radius `radius` with Verlet skin `skin ≥ 0` (`skin = 0` rebuilds
    /// the candidates at every update).
    pub fn new(radius: f64, skin: f64) -> Result<Self, SphError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(super::invalid(
                "radius",
                radius,
                "must be positive and finite",
            ));
        }
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(super::invalid(
                "skin",
                skin,
                "must be finite and non-negative",
            ));
        }
        Ok(NeighborList {
            radius,
            skin,
            stride: 40,
            cand_counts: Vec::new(),
            cand: Vec::new(),
            counts: Vec::new(),
            pairs: Vec::new(),
            x_ref: Vec::new(),
            y_ref: Vec::new(),
            pos: Vec::new(),
            valid: false,
            rebuilds: 0,
        })
    }

    /// Interaction radius `r_c`.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Candidate search radius `r_c + skin`; the cell list passed to
    /// [`NeighborList::update`] must be sized for at least this radius.
    pub fn search_radius(&self) -> f64 {
        self.radius + self.skin
    }

    /// Force a candidate rebuild at the next update (e.g. after particles were moved
    /// externally).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Number of candidate rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Bring the lists up to date with the positions `(x, y)` (every `x` in `[0, lx)`).
    ///
    /// Rebuilds the cell list and the candidates if needed (first call, changed particle
    /// count, [`NeighborList::invalidate`], or a displacement above `skin/2`), then recomputes
    /// the pairs with `r_ab < r_c`; `grad(r²)` (called only for `r² < r_c²`) gives the stored
    /// gradient factor. `keep(a, b)` selects which pairs are stored at all. Returns whether the
    /// candidates were rebuilt.
    ///
    /// Fails with [`SphError::InconsistentParticles`] if `x` and `y` differ in length or the
    /// cell list is sized for less than [`NeighborList::search_radius`], and with the cell
    /// list's errors for positions outside the strip.
    pub fn update<K, G>(
        &mut self,
        cells: &mut CellList,
        x: &[f64],
        y: &[f64],
        keep: K,
        grad: G,
    ) -> Result<bool, SphError>
    where
        K: Fn(usize, usize) -> bool + Sync,
        G: Fn(f64) -> f64 + Sync,
    {
        self.update_with(cells, x, y, keep, grad, &mut [], |_, _| ())
    }

    /// [`NeighborList::update`] with a per-particle pass fused into the pair refresh: for
    /// every `a < rows.len()`, `rows[a] = post(a, pairs of a)` runs right after `a`'s pairs
    /// are written, while they are still in the L1 cache (the velocity gradient at the end of
    /// a step: one sweep over the pair storage instead of two). `post` sees exactly what
    /// [`NeighborList::of`] returns afterwards. Fails as `update` does, and with
    /// [`SphError::InconsistentParticles`] if `rows` is longer than `x`.
    #[allow(clippy::too_many_arguments)]
    pub fn update_with<K, G, R, P>(
        &mut self,
        cells: &mut CellList,
        x: &[f64],
        y: &[f64],
        keep: K,
        grad: G,
        rows: &mut [R],
        post: P,
    ) -> Result<bool, SphError>
    where
        K: Fn(usize, usize) -> bool + Sync,
        G: Fn(f64) -> f64 + Sync,
        R: Send,
        P: Fn(usize, &[Pair]) -> R + Sync,
    {
        let n = x.len();
        if rows.len() > n {
            return Err(SphError::InconsistentParticles(format!(
                "{} rows for a fused pass over {n} particles",
                rows.len()
            )));
        }
        if y.len() != n {
            return Err(SphError::InconsistentParticles(format!(
                "neighbour update for {} x but {} y",
                n,
                y.len()
            )));
        }
        if cells.radius() < self.search_radius() * (1.0 - 1e-12) {
            return Err(SphError::InconsistentParticles(format!(
                "cell list radius {} is below the neighbour search radius {}",
                cells.radius(),
                self.search_radius()
            )));
        }
        let rebuild = !self.valid || self.x_ref.len() != n || {
            let half_skin2 = 0.25 * self.skin * self.skin;
            let (x_ref, y_ref, cl) = (&self.x_ref, &self.y_ref, &*cells);
            let moved = |i: usize| {
                let dx = cl.min_image(x[i] - x_ref[i]);
                let dy = y[i] - y_ref[i];
                let d2 = dx * dx + dy * dy;
                d2.is_nan() || d2 > half_skin2
            };
            if use_parallel_min(n, PAR_MIN_CHUNK) {
                (0..n)
                    .into_par_iter()
                    .with_min_len(PAR_MIN_CHUNK)
                    .any(moved)
            } else {
                (0..n).any(moved)
            }
        };
        if rebuild {
            cells.build(x, y)?;
            self.build_candidates(cells, x, y, &keep);
            self.x_ref.clear();
            self.x_ref.extend_from_slice(x);
            self.y_ref.clear();
            self.y_ref.extend_from_slice(y);
            self.valid = true;
            self.rebuilds += 1;
        }
        self.refresh_pairs(cells, x, y, &grad, rows, &post);
        Ok(rebuild)
    }

    fn build_candidates<K>(&mut self, cells: &CellList, x: &[f64], y: &[f64], keep: &K)
    where
        K: Fn(usize, usize) -> bool + Sync,
    {
        let n = x.len();
        let r2max = self.search_radius() * self.search_radius();
        self.cand_counts.resize(n, 0);
        self.counts.resize(n, 0);
        loop {
            let stride = self.stride;
            self.cand.resize(n * stride, 0);
            gather_loop!(
                n,
                self.cand
                    .par_chunks_mut(stride)
                    .zip(self.cand_counts.par_iter_mut())
                    .enumerate(),
                self.cand
                    .chunks_mut(stride)
                    .zip(self.cand_counts.iter_mut())
                    .enumerate(),
                move |(a, (slot, count)): (usize, (&mut [u32], &mut u32))| {
                    let (xa, ya) = (x[a], y[a]);
                    let last = stride - 1;
                    let (lx, half) = (cells.lx, 0.5 * cells.lx);
                    let mut k = 0usize;
                    cells.stencil_ranges(cells.cell[a] as usize, |s, e| {
                        for (&b, &[xb, yb]) in cells.items[s..e].iter().zip(&cells.sorted_pos[s..e])
                        {
                            let dx = min_image(xa - xb, lx, half);
                            let dy = ya - yb;
                            let hit = dx * dx + dy * dy < r2max;
                            let bi = b as usize;
                            // Branch-free append: always write, advance only on a hit.
                            slot[k.min(last)] = b;
                            k += (hit & (bi != a) & keep(a, bi)) as usize;
                        }
                    });
                    // Ascending index order makes the pair order (and so every floating-point
                    // sum) independent of when the candidates were last rebuilt.
                    if k < stride {
                        insertion_sort(&mut slot[..k]);
                    }
                    *count = k as u32;
                }
            );
            let max = self.cand_counts.iter().copied().max().unwrap_or(0) as usize;
            if max < stride {
                break;
            }
            // Rare: grow the stride with headroom and rebuild (one spare slot is needed by the
            // branch-free append).
            self.stride = max + max / 4 + 4;
        }
        self.pairs.resize(n * self.stride, Pair::default());
    }

    fn refresh_pairs<G, R, P>(
        &mut self,
        cells: &CellList,
        x: &[f64],
        y: &[f64],
        grad: &G,
        rows: &mut [R],
        post: &P,
    ) where
        G: Fn(f64) -> f64 + Sync,
        R: Send,
        P: Fn(usize, &[Pair]) -> R + Sync,
    {
        let n = x.len();
        let m = rows.len();
        let stride = self.stride;
        self.pos.resize(n, [0.0; 2]);
        gather_loop!(
            n,
            min_len = PAR_MIN_CHUNK,
            self.pos.par_iter_mut().enumerate(),
            self.pos.iter_mut().enumerate(),
            |(i, q): (usize, &mut [f64; 2])| *q = [x[i], y[i]]
        );
        let ctx = RefreshCtx {
            pos: &self.pos,
            cand: &self.cand,
            cand_counts: &self.cand_counts,
            stride,
            lx: cells.lx,
            half: 0.5 * cells.lx,
            r2max: self.radius * self.radius,
            grad,
        };
        // Particles `0..m` with the fused pass, the rest without.
        let (pairs_lo, pairs_hi) = self.pairs.split_at_mut(m * stride);
        let (counts_lo, counts_hi) = self.counts.split_at_mut(m);
        gather_loop!(
            m,
            pairs_lo
                .par_chunks_mut(stride)
                .zip(counts_lo.par_iter_mut())
                .zip(rows.par_iter_mut())
                .enumerate(),
            pairs_lo
                .chunks_mut(stride)
                .zip(counts_lo.iter_mut())
                .zip(rows.iter_mut())
                .enumerate(),
            |(a, ((slot, count), row)): (usize, ((&mut [Pair], &mut u32), &mut R))| {
                let k = ctx.refresh(a, slot);
                *count = k as u32;
                *row = post(a, &slot[..k]);
            }
        );
        gather_loop!(
            n - m,
            pairs_hi
                .par_chunks_mut(stride)
                .zip(counts_hi.par_iter_mut())
                .enumerate(),
            pairs_hi
                .chunks_mut(stride)
                .zip(counts_hi.iter_mut())
                .enumerate(),
            |(i, (slot, count)): (usize, (&mut [Pair], &mut u32))| {
                *count = ctx.refresh(m + i, slot) as u32;
            }
        );
    }

    /// Number of particles the lists were built for.
    pub fn len(&self) -> usize {
        self.counts.len()
    }

    /// True if built for no particles.
    pub fn is_empty(&self) -> bool {
        self.counts.is_empty()
    }

    /// The neighbours of particle `a` (`r_ab < r_c`) at the last update.
    #[inline(always)]
    pub fn of(&self, a: usize) -> &[Pair] {
        let s = a * self.stride;
        &self.pairs[s..s + self.counts[a] as usize]
    }

    /// The Verlet candidates of particle `a`.
    pub fn candidates_of(&self, a: usize) -> &[u32] {
        let s = a * self.stride;
        &self.cand[s..s + self.cand_counts[a] as usize]
    }

    /// Total number of stored (directed) pairs.
    pub fn total_pairs(&self) -> usize {
        self.counts.iter().map(|&c| c as usize).sum()
    }
}
