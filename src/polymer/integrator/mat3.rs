//! 3×3 algebra on row-major `[[f64; 3]; 3]` (the flow operators of one step).

/// A 3×3 matrix, row-major: `m[α][β]`.
pub type Mat3 = [[f64; 3]; 3];

/// The zero matrix.
pub const ZERO3: Mat3 = [[0.0; 3]; 3];

#[inline(always)]
pub(crate) fn mv(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

#[inline(always)]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn mm(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = ZERO3;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

/// Inverse by the adjugate, m⁻¹ = adj(m)/det(m) (no pivoting; the callers' matrices are
/// diagonally dominant, (1 + c)I − ½Δtκ and its Schur complements).
pub(crate) fn inv(m: &Mat3) -> Mat3 {
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    let id = 1.0 / det;
    [
        [
            c00 * id,
            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * id,
            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * id,
        ],
        [
            c01 * id,
            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * id,
            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * id,
        ],
        [
            c02 * id,
            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * id,
            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * id,
        ],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// inv(m)·m = I to round-off for a non-symmetric, well-conditioned matrix.
    #[test]
    fn inverse_times_matrix_is_identity() {
        let m = [[1.3, 0.4, -0.2], [0.1, 0.9, 0.5], [-0.3, 0.2, 1.7]];
        let p = mm(&inv(&m), &m);
        for (i, row) in p.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((v - e).abs() < 1e-14, "({i},{j}) {v}");
            }
        }
    }
}
