#!/bin/sh
# Regenerates reference_data/fene_couette_b50_re0.1_wi1_beta0.1.csv (the reference of the
# verification case tradeoff_couette_fene): start-up Couette of FENE dumbbells b = 50 at
# (Re, Wi, beta) = (0.1, 1, 0.1) to t = 1 with the 1-D solver at 40 across, N_f = 10 000 with
# the Hookean control variate, substeps 50 (Delta t_Q = 6.25e-4 L/U), seeds 80001-80004;
# columns: the mean over the 4 seeds of u(0.25), u(0.5), u(0.75) and tau_p,xy(0.5) and the
# SE of each mean over the seeds (sample SD / 2). About 3 min per seed on 2 cores.
# Usage: scripts/fene_couette_reference.sh [OUTFILE]   (run from the repository root)
set -eu
out=${1:-reference_data/fene_couette_b50_re0.1_wi1_beta0.1.csv}
cargo build --release --quiet
work=$(mktemp -d)
for s in 1 2 3 4; do
  cat > "$work/ref_$s.toml" <<EOT
[scene]
kind = "couette"
solver = "channel_1d"
t_end = 1.0
output_interval = 0.05

[flow]
re = 0.1
wi = 1.0
beta = 0.1

[sph]
particles_across = 40
kernel = "quintic"

[polymer]
spring = "fene"
b = 50.0
beads = 2
fields = 10000
integrator = "semi_implicit"
seed = $((80000 + s))
stress_scale = "dumbbell"
substeps = 50
variance_reduction = "hookean"

[output]
figures = false
EOT
  ./target/release/chainsph run "$work/ref_$s.toml" --out "$work/out_$s" >/dev/null
done
awk -F, '
  FNR == 1 { f++; for (i = 1; i <= NF; i++) col[$i] = i; next }
  {
    r = FNR - 1; n[r]++; t[r] += $col["t"]
    split("u_y0.25 u_y0.5 u_y0.75 tau_p_xy_y0.5", names, " ")
    for (k = 1; k <= 4; k++) { v = $col[names[k]]; s1[r, k] += v; s2[r, k] += v * v }
    if (r > rows) rows = r
  }
  END {
    printf "t,u_y0.25,u_y0.25_se,u_y0.5,u_y0.5_se,u_y0.75,u_y0.75_se,tau_p_xy_y0.5,tau_p_xy_y0.5_se\n"
    for (r = 1; r <= rows; r++) {
      if (n[r] != f) { print "row " r ": " n[r] " of " f " runs" > "/dev/stderr"; exit 1 }
      printf "%.9e", t[r] / n[r]
      for (k = 1; k <= 4; k++) {
        m = s1[r, k] / n[r]; var = (s2[r, k] - n[r] * m * m) / (n[r] - 1); if (var < 0) var = 0
        printf ",%.9e,%.9e", m, sqrt(var / n[r])
      }
      printf "\n"
    }
  }' "$work"/out_1/history.csv "$work"/out_2/history.csv "$work"/out_3/history.csv "$work"/out_4/history.csv > "$out"
rm -rf "$work"
echo "wrote $out"
