#!/usr/bin/env bash
# Physics mutation testing: apply each mutation of scripts/mutants.toml to a copy of the tree
# and run the tests; every mutation must make `cargo test --release` fail.
#
#   scripts/mutants.sh              # every mutation, the test targets it lists (quick mode)
#   scripts/mutants.sh --full       # every mutation, the whole `cargo test --release`
#   scripts/mutants.sh NAME…        # only these mutations (with or without --full)
#
# First the unmutated copy runs the same tests (the baseline): if it fails, the script stops
# (exit 2), since a test that already fails would read as "caught". Then one line per mutation
# (caught / SURVIVED, with the failing tests), and the table, with the date, commit and mode,
# in target/mutants/report.md. Exit code 1 if a mutation survived, does not compile, or no
# longer matches the code (`cargo test --test mutation_list` checks the last on every test
# run). The copy lives in target/mutants/tree with its own target directory, so repeated runs
# build incrementally. Needs python3 (≥ 3.11, for tomllib) to read the list.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work="$root/target/mutants"
tree="$work/tree"
list="$root/scripts/mutants.toml"
mkdir -p "$work"
export CARGO_TARGET_DIR="$work/target"
# The mutants change one function each: incremental builds of the crate reuse the rest (the
# physics is the same IEEE arithmetic either way). The first run starts from a copy of the
# main tree's release build, so the dependencies are not compiled again.
export CARGO_INCREMENTAL=1
if [ ! -d "$CARGO_TARGET_DIR/release" ] && [ -d "$root/target/release" ]; then
    mkdir -p "$CARGO_TARGET_DIR"
    cp -a "$root/target/release" "$CARGO_TARGET_DIR/"
fi

full=0
only=()
for a in "$@"; do
    case "$a" in
        --full) full=1 ;;
        *) only+=("$a") ;;
    esac
done

# name<TAB>tests (space separated), one line per selected mutation
selected=$(python3 - "$list" "${only[@]}" <<'EOF'
import sys, tomllib
muts = tomllib.load(open(sys.argv[1], "rb"))["mutation"]
want = sys.argv[2:]
names = [m["name"] for m in muts]
for w in want:
    if w not in names:
        sys.exit(f"no mutation named {w} in scripts/mutants.toml")
for m in muts:
    if not want or m["name"] in want:
        print(m["name"] + "\t" + " ".join(m["tests"]))
EOF
) || exit 2

# The working tree as it is now (uncommitted changes included), taken once, so that edits
# made while the mutants run do not reach them.
snap="$work/snapshot.tar"
tar --exclude=./target --exclude=./.git --exclude=./runs -cf "$snap" .

# A fresh copy of that snapshot in $tree.
copy_tree() {
    rm -rf "$tree"
    mkdir -p "$tree"
    (cd "$tree" && tar xf "$snap")
    # Every crate source newer than the last build of the copy: the crate is rebuilt (its
    # dependencies are not), so no mutant can reuse the previous mutant's objects.
    find "$tree/src" "$tree/verification" "$tree/benches" -type f -exec touch {} +
}

# Apply mutation $1's edits to $tree (exit 1 and a message if a pattern does not match).
apply() {
    python3 - "$list" "$1" "$tree" <<'EOF'
import sys, tomllib, pathlib
muts = {m["name"]: m for m in tomllib.load(open(sys.argv[1], "rb"))["mutation"]}
m, tree = muts[sys.argv[2]], pathlib.Path(sys.argv[3])
for e in m["edit"]:
    p = tree / e["file"]
    src = p.read_text()
    n = src.count(e["find"])
    if n != e["count"]:
        sys.exit(f"{e['file']}: pattern found {n} times, the list says {e['count']}")
    p.write_text(src.replace(e["find"], e["replace"]))
EOF
}

# Run the tests of this mode in $tree into log $1; the test targets are $2 (quick mode).
run_tests() {
    local log=$1 tests=$2 args=()
    if [ $full -eq 0 ]; then
        for t in $tests; do args+=(--test "$t"); done
    fi
    (cd "$tree" && cargo test --release "${args[@]}" --no-fail-fast > "$log" 2>&1)
}

failing_tests() {
    grep -E "^test .* FAILED$|^error: could not compile" "$1" |
        sed -E 's/^test (.*) \.\.\. FAILED$/\1/' | sort -u | tr '\n' ' '
}

commit=$(git rev-parse --short HEAD)
dirty=""
git diff --quiet HEAD -- src verification benches scripts Cargo.toml || dirty=" + uncommitted changes"
if [ $full -eq 1 ]; then mode="full (the whole cargo test --release)"; else mode="quick (listed targets)"; fi
start=$(date +%s)

# Baseline: the unmutated copy, same tests.
all_tests=$(cut -f2 <<< "$selected" | tr ' ' '\n' | sort -u | tr '\n' ' ')
copy_tree
echo "baseline (unmutated, $mode) ..."
if ! run_tests "$work/baseline.log" "$all_tests"; then
    echo "BASELINE FAILS: $(failing_tests "$work/baseline.log")(see $work/baseline.log); fix it first"
    exit 2
fi
echo "baseline: green"

report="$work/report.md"
{
    echo "Measured $(date -u +%Y-%m-%d) at commit $commit$dirty, $mode, $(nproc) cores; baseline green."
    echo
    echo "| mutation | result | failing tests |"
    echo "|---|---|---|"
} > "$report"
status=0
while IFS=$'\t' read -r name tests; do
    copy_tree
    if ! msg=$(apply "$name" 2>&1); then
        echo "$name: PATTERN NOT FOUND ($msg; update scripts/mutants.toml)"
        echo "| $name | pattern not found | - |" >> "$report"
        status=1
        continue
    fi
    log="$work/$name.log"
    run_tests "$log" "$tests"
    rc=$?
    failing=$(failing_tests "$log")
    if grep -q "^error: could not compile" "$log"; then
        echo "$name: mutant does not compile (see $log)"
        echo "| $name | does not compile | - |" >> "$report"
        status=1
    elif [ $rc -ne 0 ]; then
        echo "$name: caught ($failing)"
        echo "| $name | caught | $failing |" >> "$report"
    else
        echo "$name: SURVIVED"
        echo "| $name | **survived** | - |" >> "$report"
        status=1
    fi
done <<< "$selected"
echo >> "$report"
echo "Wall time $(( ($(date +%s) - start) / 60 )) min." >> "$report"
echo "report: $report"
exit $status
