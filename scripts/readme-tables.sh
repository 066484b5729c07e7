#!/usr/bin/env bash
# Regenerates the reference tables (docs/properties.md, docs/tracker-params.md) from the element's ParamSpecs
# and the core's parameter declaration (tests/readme_tables.rs checks they are current).
set -euo pipefail
cd "$(dirname "$0")/.."
SPARSETRACK_REGENERATE_README=1 cargo test --release --test readme_tables
