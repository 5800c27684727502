#!/usr/bin/env bash
# Physics mutation testing: apply each mutation of the list below to a copy of the tree and
# run the tests that should catch it; every mutation must make `cargo test --release` fail.
#
#   scripts/mutants.sh              # every mutation, its relevant test binaries
#   scripts/mutants.sh --full       # every mutation, the whole `cargo test --release`
#   scripts/mutants.sh NAME…        # only these mutations
#
# Prints one line per mutation (caught / SURVIVED, with the failing tests) and writes the
# table to target/mutants/report.md. Exit code 1 if a mutation survived or a pattern no longer
# matches the code (then the list must be updated with the code). The copy lives in
# target/mutants/tree with its own target directory, so repeated runs build incrementally.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work="$root/target/mutants"
tree="$work/tree"
mkdir -p "$work"
export CARGO_TARGET_DIR="$work/target"

full=0
only=()
for a in "$@"; do
    case "$a" in
        --full) full=1 ;;
        *) only+=("$a") ;;
    esac
done

# name | file | perl substitution (applied with -0pi) | test binaries that should catch it
mutations=(
"gp_x1.1|src/coupling/mod.rs|s/StressScale::Dumbbell => \(1\.0 - beta\) \/ wi,/StressScale::Dumbbell => 1.1 * (1.0 - beta) \/ wi,/|coupled_oldroyd coupled_steady coupled_bcf"
"gp_x0.9|src/coupling/mod.rs|s/StressScale::Dumbbell => \(1\.0 - beta\) \/ wi,/StressScale::Dumbbell => 0.9 * (1.0 - beta) \/ wi,/|coupled_oldroyd coupled_steady coupled_bcf"
"eta_s_mapping_x1.03|src/run/channel.rs|s/cfg\.eta_s = scene\.beta;/cfg.eta_s = 1.03 * scene.beta;/|coupled_newtonian coupled_steady coupled_oldroyd"
"morris_viscosity_x1.03|src/sph/equations.rs|s/let two_eta_over_rho_a = 2\.0 \* self\.params\.eta_s \* inv_rho_a;/let two_eta_over_rho_a = 2.06 * self.params.eta_s * inv_rho_a;/|sph_newtonian_channel coupled_newtonian coupled_steady"
"one_d_viscosity_x1.03|src/channel1d.rs|s/let visc = self\.beta \*/let visc = 1.03 * self.beta */|coupled_newtonian coupled_steady coupled_oldroyd"
"kappa_sign_flipped|src/coupling/mod.rs|s/pub fn kappa2\(xx: f64, xy: f64, yx: f64, yy: f64\) -> Mat3 \{\n    let mut k = ZERO3;\n    k\[0\]\[0\] = xx;\n    k\[0\]\[1\] = xy;\n    k\[1\]\[0\] = yx;\n    k\[1\]\[1\] = yy;/pub fn kappa2(xx: f64, xy: f64, yx: f64, yy: f64) -> Mat3 {\n    let mut k = ZERO3;\n    k[0][0] = -xx;\n    k[0][1] = -xy;\n    k[1][0] = -yx;\n    k[1][1] = -yy;/|coupled_oldroyd coupled_steady coupled_fene"
"noise_amplitude_x_sqrt2|src/polymer/noise.rs|s/let amp = \(0\.5 \* dt\)\.sqrt\(\);/let amp = dt.sqrt();/|polymer_equilibrium polymer_startup coupled_bcf"
"semi_implicit_is_euler|src/scene/validate.rs|s/\"semi_implicit\" => Scheme::SemiImplicit,/\"semi_implicit\" => Scheme::Euler,/|polymer_convergence polymer_extremes polymer_startup"
"fene_factor_wrong_above_0.9|src/polymer/spring.rs|s/Spring::Fene \{ b \} => 1\.0 \/ \(1\.0 - q2 \/ b\),/Spring::Fene { b } => if q2 \/ b > 0.9 { 1.2 \/ (1.0 - q2 \/ b) } else { 1.0 \/ (1.0 - q2 \/ b) },/|polymer_startup polymer_extremes polymer_equilibrium"
"wall_tau_zero|src/sph/walls.rs|s/        particles\.tau_xx\[w\] = value\(0\);\n        particles\.tau_xy\[w\] = value\(1\);\n        particles\.tau_yy\[w\] = value\(2\);/        particles.tau_xx[w] = 0.0 * value(0);\n        particles.tau_xy[w] = 0.0 * value(1);\n        particles.tau_yy[w] = 0.0 * value(2);/|sph_wall_stress coupled_steady coupled_oldroyd"
"wall_tau_mirror_rule|src/scene/validate.rs|s/sph\.wall_stress\.as_deref\(\)\.unwrap_or\(\"extrapolate\"\)/sph.wall_stress.as_deref().unwrap_or(\"mirror\")/|coupled_steady coupled_oldroyd"
"substeps_kappa_stale|src/coupling/mod.rs|s/let avg = scaled\(&self\.kappa_sum\[p\], wi \/ n as f64\);/let avg = scaled(&self.kappa_begin[p], wi);/|coupled_substeps"
"no_background_pressure|src/sph/channel.rs|s/BackgroundPressure::Tension \{\n            factor: TENSION_SAFETY,\n        \}/BackgroundPressure::Fixed(0.0)/|coupled_steady"
)

report="$work/report.md"
{
    echo "| mutation | file | tests run | result | failing tests |"
    echo "|---|---|---|---|---|"
} > "$report"
status=0
for m in "${mutations[@]}"; do
    IFS='|' read -r name file subst tests <<< "$m"
    if [ ${#only[@]} -gt 0 ] && [[ ! " ${only[*]} " == *" $name "* ]]; then
        continue
    fi
    rm -rf "$tree"
    mkdir -p "$tree"
    tar --exclude=./target --exclude=./.git --exclude=./runs -cf - . | (cd "$tree" && tar xf -)
    # Every crate source newer than the last build of the copy: the crate is rebuilt (its
    # dependencies are not), so no mutant can reuse the previous mutant's objects.
    find "$tree/src" "$tree/verification" "$tree/benches" -type f -exec touch {} +
    before=$(md5sum "$tree/$file" | cut -d' ' -f1)
    perl -0pi -e "$subst" "$tree/$file"
    after=$(md5sum "$tree/$file" | cut -d' ' -f1)
    if [ "$before" = "$after" ]; then
        echo "$name: PATTERN NOT FOUND in $file (update scripts/mutants.sh)"
        echo "| $name | $file | - | pattern not found | - |" >> "$report"
        status=1
        continue
    fi
    if [ $full -eq 1 ]; then
        args=()
        shown="all"
    else
        args=()
        for t in $tests; do args+=(--test "$t"); done
        shown="$tests"
    fi
    log="$work/$name.log"
    (cd "$tree" && cargo test --release "${args[@]}" --no-fail-fast > "$log" 2>&1)
    rc=$?
    failing=$(grep -E "^test .* FAILED$|^error: could not compile" "$log" | sed -E 's/^test (.*) \.\.\. FAILED$/\1/' | sort -u | tr '\n' ' ')
    if grep -q "^error: could not compile" "$log"; then
        echo "$name: mutant does not compile (see $log)"
        echo "| $name | $file | $shown | does not compile | - |" >> "$report"
        status=1
    elif [ $rc -ne 0 ]; then
        echo "$name: caught ($failing)"
        echo "| $name | $file | $shown | caught | $failing |" >> "$report"
    else
        echo "$name: SURVIVED"
        echo "| $name | $file | $shown | **survived** | - |" >> "$report"
        status=1
    fi
done
echo "report: $report"
exit $status
