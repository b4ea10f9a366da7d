#!/usr/bin/env bash
# Regenerates the default model the server embeds (service/models/default-sim6.model): the six
# simulated objects, 36 views a revolution each, and their clusters on 12 random cluttered tables
# (occluded views as clutter shows them; never the test sets), deterministic for the seed. Prints the
# cross-validated and held-out confusion matrices. Rebuild afterwards to embed the new file.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
build_dir=${POINTCULL_BUILD_DIR:-build}
"$build_dir/tools/pointcull-train" --sim 36 --scenes 12 --holdout-sim 12 --holdout-scenes 6 --seed 1 \
  --model-id default-sim6 --version "3 (pointcull-train --sim 36 --scenes 12 --seed 1)" \
  --out service/models/default-sim6.model
