#!/usr/bin/env bash
# ctest soak_smoke: bench/soak.sh end to end in a short form (a 20 s run on its own domain,
# RSS every second, 8 s of warm-up), then checks that rss.csv holds samples of each of the
# three programs over the run and that the report names each with its figures. Memory
# figures are not judged: 20 s says nothing about growth (docs/results.md, "Memory over a long
# run"). Usage: bench/soak_smoke.sh BIN_DIR OUT_DIR
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:?BIN_DIR}"
OUT="${2:?OUT_DIR}"
"$ROOT/bench/soak.sh" --bin "$BIN" --duration 20 --interval 1 --warmup 8 --out "$OUT" -- --domain 113
for role in leader follower channel; do
  # samples in 0..20 s of the run: at least 15 (one a second, some lost to a loaded machine)
  n=$(awk -F, -v r="$role" '$2 == r && $1 <= 20 && $4 > 0 && $5 > 0 { n++ } END { print n + 0 }' "$OUT/rss.csv")
  [ "$n" -ge 15 ] || { echo "soak smoke: $n samples of $role in $OUT/rss.csv, expected >= 15" >&2; exit 1; }
  grep -Eq "^$role( +[0-9]+){4} +-?[0-9]+\.[0-9]+( +[0-9]+){2} +-?[0-9]+\.[0-9]+  (FLAT|GROWS)$" "$OUT/report.txt" ||
    { echo "soak smoke: no figures of $role in $OUT/report.txt" >&2; exit 1; }
done
python3 -m json.tool "$OUT/report.json" >/dev/null || { echo "soak smoke: report.json is not JSON" >&2; exit 1; }
echo "soak smoke: ok"
