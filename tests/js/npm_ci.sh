#!/usr/bin/env bash
# The ctest fixture of the recording checks (tests/recording.cmake): installs the pinned npm
# packages of tests/js/package-lock.json into DIR/node_modules with `npm ci`, unless DIR already
# holds the install of this very lock file (then it does nothing).
#   npm_ci.sh DIR
set -euo pipefail
dir=$1
here=$(cd "$(dirname "$0")" && pwd)
command -v npm >/dev/null || { echo "npm_ci: npm not installed: skipped"; exit 77; }
mkdir -p "$dir"
if [ -d "$dir/node_modules" ] && cmp -s "$here/package-lock.json" "$dir/package-lock.json"; then
  echo "npm_ci: $dir/node_modules is the install of tests/js/package-lock.json"
  exit 0
fi
cp "$here/package.json" "$here/package-lock.json" "$dir/"
cd "$dir"
npm ci --no-audit --no-fund
