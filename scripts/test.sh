#!/usr/bin/env bash
# The one command that runs every test: installs the test tools, then runs the whole suite
# (unit, integration, validator on every output, CLI) and the release build of all species.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --all-targets --no-fail-fast "$@"
