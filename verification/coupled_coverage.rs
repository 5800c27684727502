//! Coverage of the per-run SE of a channel quantity (issue 10, item 5): the 1-D solver's
//! Poiseuille centreline velocity over 100 seeds against Waters–King. The case is defined in
//! `src/verify/coupled_cases/coverage.rs`.

/// Requirement: |u_c − WK| ≤ 2 SE (the run's own closed-loop SE) in 90–99 % of 100 seeds at
/// t = 0.5 and 1, the spread over seeds equal to the RMS SE (within 4 SD of a sample SD), and
/// the seed mean within 4 SE of Waters–King. Reference: `analytic::waters_king`.
#[test]
fn coupled_poiseuille_se_coverage() {
    chainsph::verify::assert_case("coupled_poiseuille_se_coverage");
}
