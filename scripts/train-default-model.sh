#!/usr/bin/env bash
# Regenerates the default model the server embeds (service/models/default-sim6.model): the six
# simulated objects, 36 views a revolution each, deterministic for the seed. Prints the
# cross-validated and held-out confusion matrices. Rebuild afterwards to embed the new file.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
build_dir=${POINTCULL_BUILD_DIR:-build}
"$build_dir/tools/pointcull-train" --sim 36 --holdout-sim 12 --seed 1 \
  --model-id default-sim6 --version "2 (pointcull-train --sim 36 --seed 1)" \
  --out service/models/default-sim6.model
