//! Polymer core: weak convergence in Δt (coupled noise) and the equilibrium Δt bias.
//! Each test runs one `chainsph::verify` case at the quick tier (see `src/verify/polymer_cases`).

/// Requirement: observed weak orders 1 (Euler–Maruyama, Somasi semi-implicit) and 2
/// (trapezoidal) for ⟨QQ⟩ and τ_p at t = 1 in start-up shear, Hookean and FENE b = 10, M = 2, 5.
/// Reference: theory; Hookean errors against the exact Rouse solution (and the exact discrete
/// recursion, itself checked against METHOD.md §7.7); FENE successive coupled differences.
/// Tolerance: ⟨QxQx⟩ order within ±0.3 of theory (its leading constant is non-zero here), other
/// components ≥ theory − 0.3; 0.3 covers the O(Δt) curvature over Δt ≤ 0.2 and the fit's CI.
#[test]
fn polymer_weak_order() {
    chainsph::verify::assert_case("polymer_weak_order");
}

/// Requirement: the semi-implicit equilibrium bias of ⟨Q²⟩ (FENE M = 4, b = 10) is negative
/// and matches METHOD.md §3.3 (1.919/1.956/1.974 at Δt = 0.2/0.1/0.05); trapezoidal ≈ 2.000.
/// Reference: that independent table. Tolerance: its ±0.005 scatter plus 3 batch-means SE.
#[test]
fn polymer_fene_equilibrium_bias() {
    chainsph::verify::assert_case("polymer_fene_equilibrium_bias");
}

/// Exact fact: the converged semi-implicit and trapezoidal steps satisfy their fixed-point
/// equations (METHOD.md §3.1) Q¹ = Q⁰ + ½Δt κ(Q⁰ + Q¹) − a[(1−θ)(AF⁰) + θ(AF¹)] + ΔB
/// to 1e-8, for FENE b = 10 dumbbells and M = 5 chains in shear at Wi = 1 and 10, Δt = 0.1.
/// (Before the fix in `fene_flow_solve` — the bracket test `hi − lo ≤ 4ε·hi` was true while
/// hi = ∞, stopping Newton after one iteration — dumbbell residuals reached 1.4e-2 and M = 5
/// chains did not converge in 5000 sweeps.)
#[test]
fn implicit_steps_satisfy_their_fixed_point() {
    use chainsph::polymer::*;
    let b = 10.0;
    let fo = |q: [f64; 3]| {
        let f = 1.0 / (1.0 - (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) / b);
        [f * q[0], f * q[1], f * q[2]]
    };
    for scheme in [Scheme::SemiImplicit, Scheme::Trapezoidal] {
        let theta = if scheme == Scheme::Trapezoidal {
            0.5
        } else {
            1.0
        };
        for beads in [2usize, 5] {
            for wi in [1.0, 10.0] {
                let integ = ChainIntegrator::new(Spring::Fene { b }, beads, scheme);
                let ns = beads - 1;
                let mut k = ZERO3;
                k[0][1] = wi;
                let dt = 0.1;
                let a = dt / 4.0;
                let ctx = integ.context(&k, &k, dt, 0, 0).unwrap();
                let nf = 200;
                let f = ConfigFields::equilibrium(1, nf, &integ.chain, &integ.spring, 7);
                let mut noise = NoiseTable::new(nf, &integ.chain);
                noise.fill(3, 0, dt, &integ.chain);
                let mut sc = Scratch::default();
                for fld in 0..nf {
                    let r = fld * ns..(fld + 1) * ns;
                    let (mut qx, mut qy, mut qz) = (
                        f.qx[r.clone()].to_vec(),
                        f.qy[r.clone()].to_vec(),
                        f.qz[r.clone()].to_vec(),
                    );
                    let q0: Vec<[f64; 3]> = (0..ns).map(|i| [qx[i], qy[i], qz[i]]).collect();
                    let db = noise.field(fld).to_vec();
                    integ
                        .step_chains(&ctx, &mut qx, &mut qy, &mut qz, &db, fld, 0, 0, &mut sc)
                        .unwrap_or_else(|e| {
                            panic!("{scheme:?} M={beads} Wi={wi} field {fld}: {e}")
                        });
                    let q1: Vec<[f64; 3]> = (0..ns).map(|i| [qx[i], qy[i], qz[i]]).collect();
                    let af = |q: &[[f64; 3]], i: usize, c: usize| {
                        let mut v = 2.0 * fo(q[i])[c];
                        if i > 0 {
                            v -= fo(q[i - 1])[c];
                        }
                        if i + 1 < ns {
                            v -= fo(q[i + 1])[c];
                        }
                        v
                    };
                    for i in 0..ns {
                        assert!(q1[i].iter().map(|v| v * v).sum::<f64>() < b);
                        for c in 0..3 {
                            let kq0: f64 = (0..3).map(|j| k[c][j] * q0[i][j]).sum();
                            let kq1: f64 = (0..3).map(|j| k[c][j] * q1[i][j]).sum();
                            let res = q1[i][c] - q0[i][c] - 0.5 * dt * (kq0 + kq1)
                                + a * ((1.0 - theta) * af(&q0, i, c) + theta * af(&q1, i, c))
                                - db[3 * i + c];
                            assert!(res.abs() < 1e-8, "{scheme:?} M={beads} Wi={wi} field {fld} spring {i}: residual {res:e}");
                        }
                    }
                }
            }
        }
    }
}

/// Exact fact: the FENE own-spring root lies in [0, √b) and solves the cubic
/// q³ − |Γ|q² − b(1+c)q + b|Γ| = 0 of METHOD.md §3.1, for |Γ| from 1e-6 to 1e8: q agrees
/// with an independent bisection root to 1e-11·√b and the cubic residual is ≤ 1e-10 of its
/// largest term.
#[test]
fn fene_root_lies_below_sqrt_b_and_solves_the_cubic() {
    use chainsph::polymer::spring::fene_root;
    for &b in &[2.0, 10.0, 50.0, 1000.0] {
        for &c in &[1e-5, 1e-2, 0.05, 0.25, 5.0] {
            for e in -12..=16 {
                let g = 10f64.powf(e as f64 * 0.5);
                let q = fene_root(g, c, b, 0.0);
                assert!((0.0..b.sqrt()).contains(&q), "b={b} c={c} |G|={g}: q={q}");
                // Independent root by 200 bisections of h(q) = q(1 + c/(1 − q²/b)) − |Γ| on
                // [0, min(|Γ|, √b)) (h is increasing there).
                let h = |q: f64| q * (1.0 + c / (1.0 - q * q / b)) - g;
                let (mut lo, mut hi) = (0.0f64, g.min(b.sqrt()));
                for _ in 0..200 {
                    let m = 0.5 * (lo + hi);
                    if h(m) > 0.0 {
                        hi = m
                    } else {
                        lo = m
                    }
                }
                assert!(
                    (q - 0.5 * (lo + hi)).abs() <= 1e-11 * b.sqrt(),
                    "b={b} c={c} |G|={g}: q={q} vs bisection {}",
                    0.5 * (lo + hi)
                );
                // The cubic, relative to the size of its largest term.
                let terms = [q * q * q, g * q * q, b * (1.0 + c) * q, b * g];
                let cubic = terms[0] - terms[1] - terms[2] + terms[3];
                let scale = terms.iter().fold(0.0f64, |m, t| m.max(t.abs()));
                assert!(
                    cubic.abs() <= 1e-10 * scale,
                    "b={b} c={c} |G|={g}: cubic residual {cubic:e} (scale {scale:e})"
                );
            }
        }
    }
}

/// Exact fact: for M = 2 the semi-implicit step with κ = 0 is Hulsen's backward-Euler dumbbell
/// (METHOD.md §3.1): Q¹ = (Q⁰ + √Δt ξ)/(1 + Δt/2), with ΔB = √(Δt/2)·√2·ξ.
#[test]
fn dumbbell_semi_implicit_is_hulsen_backward_euler() {
    use chainsph::polymer::*;
    let integ = ChainIntegrator::new(Spring::Hookean, 2, Scheme::SemiImplicit);
    let dt = 0.3;
    let ctx = integ.context(&ZERO3, &ZERO3, dt, 0, 0).unwrap();
    let mut f = ConfigFields::equilibrium(1, 50, &integ.chain, &integ.spring, 1);
    let q0 = f.clone();
    let mut noise = NoiseTable::new(50, &integ.chain);
    noise.fill(9, 0, dt, &integ.chain);
    integ
        .advance(&mut f, std::slice::from_ref(&ctx), &noise, 0)
        .unwrap();
    for k in 0..50 {
        let db = noise.field(k);
        let want = [
            (q0.qx[k] + db[0]) / (1.0 + dt / 2.0),
            (q0.qy[k] + db[1]) / (1.0 + dt / 2.0),
            (q0.qz[k] + db[2]) / (1.0 + dt / 2.0),
        ];
        let got = f.get(0, k, 0);
        for c in 0..3 {
            assert!(
                (got[c] - want[c]).abs() < 1e-14,
                "field {k}: {got:?} vs {want:?}"
            );
        }
    }
    // The dumbbell noise matrix is B = [√2], so ΔB = √Δt ξ with unit-variance ξ.
    assert!((integ.chain.noise_diag[0] - 2f64.sqrt()).abs() < 1e-15);
}
