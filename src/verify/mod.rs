//! The verification suite: one definition per case, used by `cargo test` (quick tier) and by
//! `chainsph verify` (which also writes the CSV tables and PNG figures of every case).
//!
//! A [`Case`] states its requirement in one sentence, its reference and the reference's
//! provenance, and why its tolerance is what it is. Running it gives a [`CaseOutcome`]:
//! the individual [`Check`]s (measured vs reference vs tolerance), the data [`Table`]s
//! behind the figures, and [`Figure`] specifications that `report` renders.

use std::time::Instant;

use serde::{Deserialize, Serialize};

pub mod coupled_cases;
pub mod cylinder_cases;
pub mod polymer_cases;
pub mod sph_2d_cases;
pub mod sph_cases;
pub mod tradeoff;

pub use crate::output::plot::{Figure, Series, Style, Table};

/// Which tier to run: `Quick` is what `cargo test --release` runs; `Full` uses higher
/// resolution, more fields and more step sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Tier {
    Quick,
    Full,
}

/// One comparison of a measured number with its reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// What is compared, e.g. `tau_xy(t=1.0)`.
    pub quantity: String,
    pub measured: f64,
    pub reference: f64,
    /// The allowed |measured − reference| (or the bound for one-sided checks; see `kind`).
    pub tolerance: f64,
    pub kind: CheckKind,
}

/// How a check passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CheckKind {
    /// |measured − reference| ≤ tolerance.
    Abs,
    /// measured ≥ reference − tolerance (e.g. an order "at least theory − 0.3").
    AtLeast,
    /// measured ≤ reference + tolerance.
    AtMost,
}

impl Check {
    /// |measured − reference| ≤ tolerance.
    pub fn abs(quantity: impl Into<String>, measured: f64, reference: f64, tolerance: f64) -> Self {
        Check {
            quantity: quantity.into(),
            measured,
            reference,
            tolerance,
            kind: CheckKind::Abs,
        }
    }
    /// measured ≥ reference − tolerance.
    pub fn at_least(
        quantity: impl Into<String>,
        measured: f64,
        reference: f64,
        tolerance: f64,
    ) -> Self {
        Check {
            quantity: quantity.into(),
            measured,
            reference,
            tolerance,
            kind: CheckKind::AtLeast,
        }
    }
    /// measured ≤ reference + tolerance.
    pub fn at_most(
        quantity: impl Into<String>,
        measured: f64,
        reference: f64,
        tolerance: f64,
    ) -> Self {
        Check {
            quantity: quantity.into(),
            measured,
            reference,
            tolerance,
            kind: CheckKind::AtMost,
        }
    }
    /// Signed error measured − reference.
    pub fn error(&self) -> f64 {
        self.measured - self.reference
    }
    /// Whether the check passes (NaN never passes).
    pub fn passed(&self) -> bool {
        let e = self.error();
        if !e.is_finite() || !self.tolerance.is_finite() {
            return false;
        }
        match self.kind {
            CheckKind::Abs => e.abs() <= self.tolerance,
            CheckKind::AtLeast => e >= -self.tolerance,
            CheckKind::AtMost => e <= self.tolerance,
        }
    }
}

/// Everything a case run produced.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseOutcome {
    pub checks: Vec<Check>,
    pub tables: Vec<Table>,
    pub figures: Vec<Figure>,
    /// One line with the headline measured value(s), e.g. "order 1.02 ± 0.05 (95% CI)".
    pub headline: String,
    pub wall_seconds: f64,
}

impl CaseOutcome {
    /// All checks pass (and there is at least one).
    pub fn passed(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(|c| c.passed())
    }

    /// The failing checks as a readable table.
    pub fn failures(&self) -> String {
        let mut s = String::new();
        for c in self.checks.iter().filter(|c| !c.passed()) {
            s.push_str(&format!(
                "  {}: measured {:.6e}, reference {:.6e}, error {:+.3e}, tolerance {:.3e} ({:?})\n",
                c.quantity,
                c.measured,
                c.reference,
                c.error(),
                c.tolerance,
                c.kind
            ));
        }
        s
    }
}

/// A verification case.
#[derive(Clone)]
pub struct Case {
    /// Unique name (used by `--case` and as the report file stem).
    pub name: &'static str,
    /// The requirement, one sentence ("the … shall …").
    pub requirement: &'static str,
    /// The reference and its provenance.
    pub reference: &'static str,
    /// Why the tolerance is what it is.
    pub tolerance: &'static str,
    /// Run the case at a tier.
    pub run: fn(Tier) -> CaseOutcome,
}

impl Case {
    /// Run and time the case.
    pub fn execute(&self, tier: Tier) -> CaseOutcome {
        let t = Instant::now();
        let mut out = (self.run)(tier);
        out.wall_seconds = t.elapsed().as_secs_f64();
        out
    }
}

/// Every case, in report order.
pub fn registry() -> Vec<Case> {
    let mut v = Vec::new();
    v.extend(polymer_cases::cases());
    v.extend(sph_cases::cases());
    v.extend(sph_2d_cases::cases());
    v.extend(coupled_cases::cases());
    v.extend(cylinder_cases::cases());
    v.extend(tradeoff::cases());
    v
}

/// Look a case up by name.
pub fn case(name: &str) -> Option<Case> {
    registry().into_iter().find(|c| c.name == name)
}

/// Run a case at the quick tier and panic with a readable message if it fails
/// (what the `verification/` test targets call).
pub fn assert_case(name: &str) {
    let c = case(name).unwrap_or_else(|| panic!("no verification case named {name}"));
    let out = c.execute(Tier::Quick);
    eprintln!("{}: {} ({:.1} s)", c.name, out.headline, out.wall_seconds);
    for ch in &out.checks {
        eprintln!(
            "  {:<40} measured {:>13.6e} reference {:>13.6e} tol {:>10.3e} {}",
            ch.quantity,
            ch.measured,
            ch.reference,
            ch.tolerance,
            if ch.passed() { "ok" } else { "FAIL" }
        );
    }
    assert!(
        out.passed(),
        "case {} failed: {}\n{}",
        c.name,
        c.requirement,
        out.failures()
    );
}
