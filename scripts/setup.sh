#!/usr/bin/env bash
# Installs what the tests need beyond Rust: the Khronos glTF-Validator (npm, pinned in
# tools/validator/package-lock.json). Safe to run again; it does nothing when all is present.
set -euo pipefail
cd "$(dirname "$0")/.."

command -v node >/dev/null || { echo "setup: node (>= 18) is needed for the glTF validator" >&2; exit 1; }
if [ ! -d tools/validator/node_modules/gltf-validator ]; then
  echo "setup: installing the Khronos glTF-Validator (npm)"
  (cd tools/validator && npm ci --no-audit --no-fund --loglevel=error)
fi
