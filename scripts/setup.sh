#!/usr/bin/env bash
# Installs everything chainsph needs on a fresh machine of this kind (Rust toolchain present).
# The crates come from crates.io; the figures use a font embedded in the binary, so no system
# font or C library is needed.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fetch
