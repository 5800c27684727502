//! What a channel run hands its observers at an output time: the bin-averaged profile
//! ([`Frame`]), the CSV schema of `profile.csv` and `history.csv`, and the quadratic
//! interpolation to the probe heights.

/// Profile data at one output time (bin centres).
#[derive(Debug, Clone, Default)]
pub struct Frame {
    pub t: f64,
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    /// Per bin: τxx, τyy, τxy, SE τxy, N1, SE N1 (η₀U/L). Empty for Newtonian runs.
    pub tau: Vec<[f64; 6]>,
    /// Per bin: stretch, orientation angle (deg), thickness. Empty unless molecular.
    pub mol: Vec<[f64; 3]>,
    /// Total shear stress at the bottom and top walls.
    pub wall: (f64, f64),
}

/// Quadratic (3-point Lagrange) interpolation weights `[(index, weight)]` at `at` on the
/// increasing abscissae `y` (the three points nearest to `at`; linear or constant for fewer
/// points). Exact for quadratic profiles such as steady Poiseuille flow, where linear
/// interpolation between bin centres would be off by u''Δ²/8 (0.4 % of U at the centreline
/// with 16 bins).
pub fn interp_weights(y: &[f64], at: f64) -> Vec<(usize, f64)> {
    let n = y.len();
    if n == 1 {
        return vec![(0, 1.0)];
    }
    if n == 2 {
        let w = (at - y[0]) / (y[1] - y[0]);
        return vec![(0, 1.0 - w), (1, w)];
    }
    let mut j = 0;
    for k in 0..n {
        if (y[k] - at).abs() < (y[j] - at).abs() {
            j = k;
        }
    }
    let j0 = j.clamp(1, n - 2) - 1;
    let (a, b, c) = (y[j0], y[j0 + 1], y[j0 + 2]);
    vec![
        (j0, (at - b) * (at - c) / ((a - b) * (a - c))),
        (j0 + 1, (at - a) * (at - c) / ((b - a) * (b - c))),
        (j0 + 2, (at - a) * (at - b) / ((c - a) * (c - b))),
    ]
}

/// Quadratic interpolation of `v(y)` at `at` (see [`interp_weights`]).
pub fn qinterp(y: &[f64], v: &[f64], at: f64) -> f64 {
    interp_weights(y, at).iter().map(|&(j, w)| w * v[j]).sum()
}

/// Polymer columns of a frame (per bin: [`Frame::tau`]), η₀U/L.
pub(super) const TAU_COLS: [&str; 6] = [
    "tau_p_xx",
    "tau_p_yy",
    "tau_p_xy",
    "tau_p_xy_se",
    "n1",
    "n1_se",
];
/// Molecular columns of a frame (per bin: [`Frame::mol`]).
pub(super) const MOL_COLS: [&str; 3] = ["stretch", "orientation_angle", "thickness"];

fn polymer_cols(molecular: bool) -> Vec<&'static str> {
    let mut c = TAU_COLS.to_vec();
    if molecular {
        c.extend(MOL_COLS);
    }
    c
}

/// Column names of `profile.csv`.
pub fn profile_header(polymer: bool, molecular: bool) -> Vec<String> {
    let mut h: Vec<String> = ["t", "y", "u", "v", "rho", "p"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    if polymer {
        h.extend(polymer_cols(molecular).iter().map(|s| s.to_string()));
    }
    h
}

/// Column names of `history.csv`.
pub fn history_header(polymer: bool, molecular: bool, probes: &[f64]) -> Vec<String> {
    let mut h: Vec<String> = ["t", "wall_shear_stress_bottom", "wall_shear_stress_top"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for y in probes {
        h.push(format!("u_y{y}"));
        if polymer {
            for c in polymer_cols(molecular) {
                h.push(format!("{c}_y{y}"));
            }
        }
    }
    h
}

impl Frame {
    /// The `profile.csv` rows of this frame (one per bin).
    pub fn profile_rows(&self) -> Vec<Vec<f64>> {
        (0..self.y.len())
            .map(|i| {
                let mut r = vec![
                    self.t,
                    self.y[i],
                    self.u[i],
                    self.v[i],
                    self.rho[i],
                    self.p[i],
                ];
                if !self.tau.is_empty() {
                    r.extend_from_slice(&self.tau[i]);
                }
                if !self.mol.is_empty() {
                    r.extend_from_slice(&self.mol[i]);
                }
                r
            })
            .collect()
    }

    /// The `history.csv` row of this frame (probes interpolated with [`qinterp`]).
    pub fn history_row(&self, probes: &[f64]) -> Vec<f64> {
        let mut r = vec![self.t, self.wall.0, self.wall.1];
        let col = |k: usize, src: &Vec<[f64; 6]>| src.iter().map(|a| a[k]).collect::<Vec<_>>();
        let colm = |k: usize| self.mol.iter().map(|a| a[k]).collect::<Vec<_>>();
        for &yp in probes {
            r.push(qinterp(&self.y, &self.u, yp));
            if !self.tau.is_empty() {
                for k in 0..6 {
                    r.push(qinterp(&self.y, &col(k, &self.tau), yp));
                }
            }
            if !self.mol.is_empty() {
                for k in 0..3 {
                    r.push(qinterp(&self.y, &colm(k), yp));
                }
            }
        }
        r
    }
}
