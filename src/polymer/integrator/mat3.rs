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
