#!/usr/bin/env bash
# Installs what the tests need beyond Rust, and does nothing for what is already there:
# - the Khronos glTF-Validator (npm, pinned in tools/validator/package-lock.json);
# - glTF-Transform's CLI (npm, pinned in tools/gltf-transform/package-lock.json: the size
#   yardstick of --compress);
# - three.js, Babylon.js (babylonjs, babylonjs-loaders) and playwright-core (npm, pinned in
#   tools/clients/package-lock.json);
# - Debian's blender, python3-numpy and chromium (apt; needs root, as on CI);
# - Debian's godot3 with xvfb and xauth (apt, as root; where that is impossible tests/godot.rs
#   says SKIPPED, except on CI, where it fails).
set -euo pipefail
cd "$(dirname "$0")/.."

command -v node >/dev/null || { echo "setup: node (>= 18) is needed for the glTF validator and three.js" >&2; exit 1; }
# True if a dependency in $1/package.json is not in $1/node_modules (e.g. one added since).
lacks_a_dependency() {
  node -e 'const fs = require("fs"), dir = process.argv[1];
    const deps = Object.keys(JSON.parse(fs.readFileSync(dir + "/package.json")).dependencies || {});
    process.exit(deps.some((d) => !fs.existsSync(dir + "/node_modules/" + d)) ? 0 : 1)' "$1"
}
for dir in tools/validator tools/clients tools/gltf-transform; do
  if [ ! -d "$dir/node_modules" ] || [ "$dir/package-lock.json" -nt "$dir/node_modules" ] || lacks_a_dependency "$dir"; then
    echo "setup: npm ci in $dir"
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
  fi
done

missing=()
command -v blender >/dev/null || missing+=(blender)
# Blender runs Debian's python3, so numpy must come from Debian too.
dpkg -s python3-numpy >/dev/null 2>&1 || missing+=(python3-numpy)
command -v chromium >/dev/null || missing+=(chromium)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup: please install these Debian packages (as root): ${missing[*]}" >&2
    exit 1
  fi
  echo "setup: apt-get install ${missing[*]} (a few minutes the first time)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Godot 3 imports every plant headless under a virtual X server (tests/godot.rs). Where it
# cannot be installed (not root, no such Debian package) that test says SKIPPED (on CI it fails).
godot_missing=()
command -v godot3 >/dev/null || godot_missing+=(godot3)
command -v xvfb-run >/dev/null || godot_missing+=(xvfb)
command -v xauth >/dev/null || godot_missing+=(xauth)
if [ ${#godot_missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup: tests/godot.rs will be SKIPPED: install (as root) ${godot_missing[*]}" >&2
  else
    apt-cache show godot3 >/dev/null 2>&1 || apt-get update -qq
    if ! apt-cache show godot3 >/dev/null 2>&1; then
      echo "setup: tests/godot.rs will be SKIPPED: no Debian package godot3 here" >&2
    else
      echo "setup: apt-get install ${godot_missing[*]}"
      # Another install may hold the apt lock for a while: wait (up to 10 min), retry once.
      for attempt in 1 2; do
        DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
          --no-install-recommends "${godot_missing[@]}" >/dev/null && break
        [ "$attempt" -eq 2 ] && { echo "setup: could not install ${godot_missing[*]}" >&2; exit 1; }
        sleep 30
      done
    fi
  fi
fi
