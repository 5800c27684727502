//! Coupled method: start-up channel flows of Hookean models against the exact Oldroyd-B
//! solutions. Each test runs one `chainsph::verify` case at the quick tier (see
//! `src/verify/coupled_cases`).

/// Requirement: start-up Couette of Hookean dumbbells reproduces the Oldroyd-B series (u at
/// y = 0.25, 0.5, 0.75; τ_p,xy at 0.5; 0 < t ≤ 5) at (Re, Wi, β) = (0.1, 1, 0.1), (0.1, 1, 0.5),
/// including a positive velocity overshoot of the series' size, for the 1-D solver and SPH.
/// Reference: `OldroydCouette::single_mode` (METHOD.md §7.4). Tolerance: 2 × the solver's
/// measured Newtonian start-up error at the same resolution and Re + 4 SE over replicas —
/// small enough that a doubled G_p, a flipped ∇·τ_p or a halved noise amplitude fails.
#[test]
fn coupled_hookean_couette() {
    chainsph::verify::assert_case("coupled_hookean_couette");
}

/// Requirement: start-up Poiseuille of Hookean dumbbells reproduces the Waters–King
/// centreline velocity (and τ_p,xy at y = 0.25), overshoot included. Reference:
/// `analytic::waters_king` (METHOD.md §7.5). Tolerance: 2 × the Newtonian Poiseuille
/// error + 4 SE over 24 replicas (u_c is very noisy per run: random polymer viscosity).
#[test]
fn coupled_hookean_poiseuille() {
    chainsph::verify::assert_case("coupled_hookean_poiseuille");
}

/// Requirement: start-up Couette of Hookean M = 3 Rouse chains reproduces the multi-mode
/// series of the matching convention, for stress_scale "dumbbell" and "zero_shear".
/// Reference: `OldroydCouette::rouse_chain` (METHOD.md §1.3, §7.4). Tolerance: as above,
/// τ bound × C_true/C_used; the conventions differ by 8/3 in G_p, far outside it.
#[test]
fn coupled_rouse_couette() {
    chainsph::verify::assert_case("coupled_rouse_couette");
}

/// Requirement: the conformation model (`polymer.model = "conformation"`, the noise-free
/// Oldroyd-B fluid of exact Hookean second moments) reproduces the start-up Couette and
/// Poiseuille series of Hookean dumbbells and the M = 3 Rouse-chain series (both stress
/// scales), for the 1-D solver and SPH, with zero SE columns, and agrees with Hookean BCF
/// fields in the same coupled 1-D Couette flow. Reference: `OldroydCouette::single_mode`,
/// `WatersKing`, `OldroydCouette::rouse_chain` (METHOD.md §1.3, §7.4, §7.5) and the seed mean
/// of 16 BCF runs (N_f = 250). Tolerance: 2 × the committed Newtonian discretisation bounds
/// (`committed_1d_bound`, `committed_sph_bound`), no statistical term (deterministic model);
/// BCF comparison within k SE (Student-t at 15 dof, 4σ tail).
#[test]
fn coupled_conformation() {
    chainsph::verify::assert_case("coupled_conformation");
}

/// Requirement: a checkpoint state of one `polymer.model` is refused by a coupling of the
/// other, with an error naming `polymer.model` and both values, and a state of the same model
/// restores to identical stresses. Against: `PolymerCoupling::state` / `restore`. Exact.
#[test]
fn conformation_checkpoint_refused_by_fields() {
    use chainsph::coupling::{kappa2, PolymerCoupling};
    use chainsph::scene::{parse_scene, Scene};
    let text = |model: &str| {
        format!(
            "[scene]\nkind = \"couette\"\nsolver = \"channel_1d\"\nt_end = 1.0\noutput_interval = 1.0\n\n[flow]\nre = 0.1\nwi = 1.0\nbeta = 0.1\n\n[sph]\nparticles_across = 4\n\n[polymer]\nspring = \"hookean\"\nbeads = 3\n{model}"
        )
    };
    let params = |t: String| match parse_scene(&t) {
        Ok(Scene::Channel(c)) => c.polymer.expect("polymer"),
        other => panic!("{other:?}"),
    };
    let pf = params(text("fields = 8\n"));
    let pm = params(text("model = \"conformation\"\n"));
    let k0 = vec![kappa2(0.0, 0.0, 0.0, 0.0); 4];
    let k1 = vec![kappa2(0.0, 1.0, 0.0, 0.0); 4];
    let mut f = PolymerCoupling::new(&pf, 4, 1.0, 0.1, &k0);
    let mut m = PolymerCoupling::new(&pm, 4, 1.0, 0.1, &k0);
    for _ in 0..3 {
        f.after_flow_step(&k1, 0.01).expect("fields step");
        m.after_flow_step(&k1, 0.01).expect("moments step");
    }
    let e = m
        .restore(f.state())
        .expect_err("fields state into the conformation model");
    let msg = e.to_string();
    assert!(
        msg.contains("polymer.model")
            && msg.contains("\"fields\"")
            && msg.contains("\"conformation\""),
        "{msg}"
    );
    let e = f
        .restore(m.state())
        .expect_err("moments state into the fields model");
    assert!(e.to_string().contains("polymer.model"), "{e}");
    let mut m2 = PolymerCoupling::new(&pm, 4, 1.0, 0.1, &k0);
    m2.restore(m.state()).expect("same model");
    assert_eq!(m2.stress_components(), m.stress_components());
    assert!(
        m.stress_components()[0][2] > 0.0,
        "sheared moments carry τ_xy > 0"
    );
}
