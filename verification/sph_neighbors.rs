//! Neighbour-search verification (METHOD.md §4.6: minimum-image search, periodic in `x`).
//!
//! Reference: the brute-force `O(N²)` pair set under the minimum-image convention,
//! `{(a, b) : a ≠ b, (min_image(x_a − x_b))² + (y_a − y_b)² < r²}`, computed independently in
//! this file. Positions come from a local splitmix64 generator with fixed seeds. The sets must
//! match exactly (no tolerance: pair membership is a discrete property; the separations are
//! computed by the same two subtractions in both, so they agree bit for bit).

use chainsph::sph::neighbors::{CellList, NeighborList};
use chainsph::sph::SphError;
use std::collections::BTreeSet;

/// splitmix64 (Steele, Lea & Flood 2014): a tiny, well-mixed generator for test positions.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn min_image(dx: f64, lx: f64) -> f64 {
    if dx > 0.5 * lx {
        dx - lx
    } else if dx < -0.5 * lx {
        dx + lx
    } else {
        dx
    }
}

fn brute_force(
    x: &[f64],
    y: &[f64],
    lx: f64,
    r: f64,
    keep: impl Fn(usize, usize) -> bool,
) -> BTreeSet<(usize, usize)> {
    let mut s = BTreeSet::new();
    for a in 0..x.len() {
        for b in 0..x.len() {
            if a == b || !keep(a, b) {
                continue;
            }
            let dx = min_image(x[a] - x[b], lx);
            let dy = y[a] - y[b];
            if dx * dx + dy * dy < r * r {
                s.insert((a, b));
            }
        }
    }
    s
}

fn listed(nl: &NeighborList, n: usize) -> BTreeSet<(usize, usize)> {
    let mut s = BTreeSet::new();
    for a in 0..n {
        for p in nl.of(a) {
            assert!(s.insert((a, p.j as usize)), "duplicate pair ({a}, {})", p.j);
        }
    }
    s
}

fn random_set(seed: u64, n: usize, lx: f64, y0: f64, y1: f64) -> (Vec<f64>, Vec<f64>) {
    let mut g = SplitMix(seed);
    let x = (0..n).map(|_| g.unit() * lx).collect();
    let y = (0..n).map(|_| y0 + (y1 - y0) * g.unit()).collect();
    (x, y)
}

/// Check the stored geometry of every pair: `dx, dy` are the minimum-image separations and the
/// stored factor is `grad(r²)` (here the identity, so it must equal `r²`).
fn check_geometry(nl: &NeighborList, x: &[f64], y: &[f64], lx: f64) {
    for a in 0..x.len() {
        for p in nl.of(a) {
            let b = p.j as usize;
            assert_eq!(p.dx, min_image(x[a] - x[b], lx));
            assert_eq!(p.dy, y[a] - y[b]);
            assert_eq!(p.f, p.dx * p.dx + p.dy * p.dy);
        }
    }
}

/// The solver shall find exactly the brute-force minimum-image pair set, for random particle
/// sets over several strip widths, radii (down to `lx = 2r`, where only two cell columns exist
/// and the periodic stencil must not visit a column twice) and densities, with fixed seeds.
/// The test also requires that pairs across the periodic boundary occur, so images are tested.
#[test]
fn cell_list_matches_brute_force() {
    let cases: [(f64, f64, usize, f64, f64); 7] = [
        // (lx, r, n, y0, y1)
        (1.0, 0.05, 2000, 0.0, 1.0),
        (1.0, 0.12, 800, -0.3, 1.3),
        (0.37, 0.1, 600, 0.0, 2.0),
        (0.25, 0.125, 400, -0.1, 1.1), // lx = 2r: two columns
        (0.31, 0.125, 400, 0.0, 1.0),  // lx = 2.48r: two columns
        (0.45, 0.125, 500, 0.0, 1.0),  // three columns
        (2.5, 0.3, 300, -5.0, 5.0),    // sparse, tall
    ];
    let mut seed = 17;
    for (lx, r, n, y0, y1) in cases {
        for _rep in 0..3 {
            seed += 1;
            let (x, y) = random_set(seed, n, lx, y0, y1);
            let mut cells = CellList::new(lx, r).expect("valid cell list");
            let mut nl = NeighborList::new(r, 0.0).expect("valid list");
            let rebuilt = nl
                .update(&mut cells, &x, &y, |_, _| true, |r2| r2)
                .expect("update");
            assert!(rebuilt);
            let want = brute_force(&x, &y, lx, r, |_, _| true);
            let got = listed(&nl, n);
            assert_eq!(got, want, "lx={lx} r={r} n={n} seed={seed}");
            check_geometry(&nl, &x, &y, lx);
            let across = want
                .iter()
                .filter(|&&(a, b)| (x[a] - x[b]).abs() > 0.5 * lx)
                .count();
            assert!(
                across > 0,
                "lx={lx} r={r}: no periodic pairs, the test is too weak"
            );
            println!(
                "lx={lx} r={r} n={n}: {} pairs, {across} across the periodic boundary",
                want.len()
            );
            // Pairs are listed in ascending neighbour index.
            for a in 0..n {
                assert!(nl.of(a).windows(2).all(|w| w[0].j < w[1].j));
            }
        }
    }
}

/// The solver's Verlet lists shall stay exact while reused: after random displacements below
/// `skin/2` the update must not rebuild and must still return the brute-force set at the new
/// positions; a displacement above `skin/2` must trigger a rebuild. A `keep` filter must remove
/// exactly the filtered pairs.
#[test]
fn verlet_reuse_and_filter() {
    let (lx, r, skin, n) = (0.6, 0.1, 0.02, 700);
    let (mut x, mut y) = random_set(99, n, lx, 0.0, 1.0);
    let keep = |a: usize, b: usize| !a.is_multiple_of(3) || b.is_multiple_of(2);
    let mut cells = CellList::new(lx, r + skin).expect("cells");
    let mut nl = NeighborList::new(r, skin).expect("list");
    assert!(nl
        .update(&mut cells, &x, &y, keep, |r2| r2)
        .expect("update"));
    let mut g = SplitMix(5);
    for step in 0..6 {
        // Steps of at most skin/16 per component: after 5 steps every particle has moved at
        // most 5√2/16 skin ≈ 0.44 skin < skin/2 since the first build.
        let big = step == 5;
        let amp = if big { 0.8 * skin } else { skin / 16.0 };
        for i in 0..n {
            x[i] = (x[i] + amp * (2.0 * g.unit() - 1.0)).rem_euclid(lx);
            if x[i] >= lx {
                x[i] = 0.0;
            }
            y[i] += amp * (2.0 * g.unit() - 1.0);
        }
        let rebuilt = nl
            .update(&mut cells, &x, &y, keep, |r2| r2)
            .expect("update");
        if !big {
            assert!(
                !rebuilt,
                "step {step}: rebuilt although every move was below skin/2"
            );
        }
        if big {
            assert!(rebuilt, "a move of 0.8 skin must force a rebuild");
        }
        let want = brute_force(&x, &y, lx, r, keep);
        assert_eq!(listed(&nl, n), want, "step {step}");
        check_geometry(&nl, &x, &y, lx);
    }
}

/// The solver shall give identical lists (same pairs in the same order, same bits) for any
/// number of threads.
#[test]
fn lists_do_not_depend_on_thread_count() {
    let (lx, r) = (1.0, 0.06);
    let (x, y) = random_set(3, 3000, lx, 0.0, 1.0);
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut cells = CellList::new(lx, r).expect("cells");
            let mut nl = NeighborList::new(r, 0.0).expect("list");
            nl.update(&mut cells, &x, &y, |_, _| true, |r2| 1.0 / (1.0 + r2))
                .expect("update");
            (0..x.len()).map(|a| nl.of(a).to_vec()).collect::<Vec<_>>()
        })
    };
    assert_eq!(build(1), build(2));
    assert_eq!(build(1), build(3));
}

/// Point queries (used by the wall mirror rule) shall visit every particle within the radius
/// of the query point exactly once, also across the periodic boundary.
#[test]
fn point_queries_cover_the_radius() {
    let (lx, r) = (0.5, 0.11);
    let (x, y) = random_set(11, 900, lx, 0.0, 1.0);
    let mut cells = CellList::new(lx, r).expect("cells");
    cells.build(&x, &y).expect("build");
    let mut g = SplitMix(8);
    for _ in 0..200 {
        let (px, py) = (g.unit() * lx, g.unit());
        let mut seen = vec![0u32; x.len()];
        cells.for_each_candidate(px, py, |b| seen[b] += 1);
        for b in 0..x.len() {
            let dx = min_image(x[b] - px, lx);
            let dy = y[b] - py;
            if dx * dx + dy * dy < r * r {
                assert_eq!(
                    seen[b], 1,
                    "particle {b} near ({px}, {py}) visited {} times",
                    seen[b]
                );
            }
            assert!(seen[b] <= 1);
        }
    }
}

/// The solver shall refuse a strip narrower than twice the search radius (the minimum image
/// would then miss pairs) and positions outside the strip.
#[test]
fn invalid_geometry_is_an_error() {
    assert!(matches!(
        CellList::new(0.19, 0.1),
        Err(SphError::BoxTooNarrow { .. })
    ));
    assert!(CellList::new(0.2, 0.1).is_ok());
    let mut cells = CellList::new(1.0, 0.1).expect("cells");
    assert!(matches!(
        cells.build(&[0.5, 1.0], &[0.0, 0.0]),
        Err(SphError::OutOfDomain { index: 1, .. })
    ));
    assert!(matches!(
        cells.build(&[0.5, 0.2], &[0.0, f64::NAN]),
        Err(SphError::OutOfDomain { index: 1, .. })
    ));
}
