#!/usr/bin/env bash
# The seven controllers side by side (docs/baselines.md): the five of the paper and the two
# baselines `wave` and `tdpa`, through `teleop sim` on the paper scenario under four delays
# (constant, the paper's sines, an OU profile, the `lte` preset with its loss) and on the
# Panda cutting experiment, then `teleop sweep` stability maps (constant delay x gain) on
# the paper scenario and on the one-joint loop of docs/sweep.md §6. Writes the Markdown
# tables to OUT/comparison.md and prints them.
#   bench/compare_baselines.sh [BUILD_DIR] [OUT]     (defaults: build, a temporary folder)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
teleop="$(cd "${1:-$root/build}" && pwd)/bin/teleop"
if [[ -n "${2:-}" ]]; then
  mkdir -p "$2"
  work="$(cd "$2" && pwd)"
else
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
fi
report="$work/comparison.md"
controllers="p_d,pd_d,pd_d_gamma,pd_d_e,afpd_d,wave,tdpa"
paper="$root/config/paper.json"
started=$(date +%s)

# both PROFILE_JSON: the --set pair putting one profile on both directions.
both() { printf -- "--set\ndelay.forward=%s\n--set\ndelay.backward=%s\n" "$1" "$1"; }

# drift CSV: ‖mean over the last 5 s of (q_l − q_f)‖ (rad), the offset the coupling does not
# remove; and the mean F_e over the ticks in contact (N; "-" when none).
csv_metrics() {
  LC_ALL=C awk -F, '
    NR == 1 { for (i = 1; i <= NF; ++i) { if ($i ~ /^ql_[0-9]+$/) l[++n] = i; if ($i ~ /^qf_[0-9]+$/) f[++m] = i; if ($i == "fe") fe = i }; next }
    { t[NR] = $1; rows = NR; for (j = 1; j <= n; ++j) d[NR, j] = $(l[j]) - $(f[j]); if ($(fe) > 0) { fs += $(fe); fc++ } }
    END {
      for (r = 2; r <= rows; ++r) if (t[r] >= t[rows] - 5) { k++; for (j = 1; j <= n; ++j) s[j] += d[r, j] }
      for (j = 1; j <= n; ++j) nrm += (s[j] / k) ^ 2
      printf "%.4f %s\n", sqrt(nrm), fc ? sprintf("%.3f", fs / fc) : "-"
    }' "$1"
}

# scenario TITLE CONFIG [teleop sim options...]: one `teleop sim` of the seven, one table row each.
scenario() {
  local title=$1 config=$2 dir="$work/sim_$3"
  shift 3
  "$teleop" sim "$config" --controller "$controllers" --quiet --jobs 2 --out "$dir" "$@" \
    >"$dir.txt"
  {
    printf '\n### %s\n\n' "$title"
    echo '| controller | rms tracking (rad) | position drift (rad) | max abs e_E (J) | final E_follower (J) | final E_leader (J) | max F_e (N) | mean F_e in contact (N) |'
    echo '|---|---|---|---|---|---|---|---|'
    local c rms dr ee ef el fe fm
    for c in ${controllers//,/ }; do
      # teleop sim's table: controller rms_track rms_dtrack max|eE| final_eE rms_eE E_follower
      # E_leader max_Fe wall_ms
      read -r rms ee ef el fe < <(LC_ALL=C awk -v c="$c" '$1 == c { print $2, $4, $7, $8, $9 }' "$dir.txt")
      read -r dr fm < <(csv_metrics "$dir/$c.csv")
      echo "| \`$c\` | $rms | $dr | $ee | $ef | $el | $fe | $fm |"
    done
    if grep -q '^controller .*cut_%' "$dir.txt"; then
      echo
      echo "The cut (F_e above the threshold on the line; \`teleop sim\`'s cut table):"
      echo
      echo '| controller | cut % | contact losses | longest gap (mm) | F_mean (N) | F_std (N) | deviation rms (mm) | deviation max (mm) |'
      echo '|---|---|---|---|---|---|---|---|'
      LC_ALL=C awk '/^controller .*cut_%/ { on = 1; next } on && NF == 8 { printf "| `%s` | %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7, $8 } on && NF != 8 { on = 0 }' "$dir.txt"
    fi
  } >>"$report"
}

# sweep_map TITLE BASE NAME CONTROLLERS GAIN_PATH GAINS DELAYS WINDOW GROWTH: a `teleop sweep`
# over a constant delay T (each way) x the gain, one map per controller: S stable, G growing,
# D diverged, rows the gain, columns T.
sweep_map() {
  local title=$1 base=$2 name=$3 ctrls=$4 gain_path=$5 gains=$6 delays=$7 window=$8 growth=$9
  local spec="$work/$name.json"
  cat >"$spec" <<EOF
{
  "base": "$base",
  "set": ["delay.forward={\"type\":\"constant\",\"value\":0}", "delay.backward={\"type\":\"constant\",\"value\":0}"],
  "controllers": "$ctrls",
  "axes": [
    {"name": "gain", "path": "$gain_path", "values": [$gains]},
    {"name": "T", "paths": ["delay.forward.value", "delay.backward.value"], "values": [$delays]}
  ],
  "verdict": {"window": $window, "growth": $growth}
}
EOF
  "$teleop" sweep "$spec" --quiet --jobs 2 --out "$work/$name" >/dev/null
  LC_ALL=C awk -F, -v title="$title" -v gp="$gain_path" '
    NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
    { c = $(col["controller"]); g = $(col["gain"]); T = $(col["T"]); v = substr($(col["verdict"]), 1, 1)
      if (!(c in seen)) { seen[c] = 1; order[++nc] = c }
      if (!((c, g) in gseen)) { gseen[c, g] = 1; grow[c, ++ng[c]] = g }
      if (!(T in tseen)) { tseen[T] = 1; ts[++nt] = T }
      cell[c, g, T] = toupper(v) }
    END {
      printf "\n### %s\n\nRows: `%s`; columns: the constant delay T each way (s). S stable, G growing, D diverged.\n\n", title, gp
      for (k = 1; k <= nc; ++k) {
        c = order[k]; printf "| `%s` |", c; for (j = 1; j <= nt; ++j) printf " %s |", ts[j]; printf "\n|---|"
        for (j = 1; j <= nt; ++j) printf "---|"; printf "\n"
        for (i = 1; i <= ng[c]; ++i) { g = grow[c, i]; printf "| %s |", g; for (j = 1; j <= nt; ++j) printf " %s |", cell[c, g, ts[j]]; printf "\n" }
        printf "\n"
      } }' "$work/$name/results.csv" >>"$report"
}

{
  echo "# The seven controllers, measured"
  echo
  echo "\`bench/compare_baselines.sh\`, $(date -u '+%Y-%m-%d %H:%M UTC'), $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?'),"
  echo "$(nproc) cores ($(LC_ALL=C awk -F': ' '/model name/ { print $2; exit }' /proc/cpuinfo)), load average $(cut -d' ' -f1-3 /proc/loadavg) at start."
  echo "\`teleop sim\`, h = 1 ms, every controller with the scenario's gains (\`wave\`: b = 1, no filter, gain on; \`tdpa\`: position-position, controller on)."
} >"$report"

mapfile -t constant < <(both '{"type":"constant","value":1.0}')
mapfile -t ou < <(both '{"type":"ou","mean":1.0,"sigma":0.05,"tau":1.0,"min":0.6,"max":1.4,"dt":0.1,"seed":7}')
mapfile -t lte < <(both "@$root/config/profiles/lte.json")
scenario "Paper scenario, constant 1.0 s each way (30 s)" "$paper" constant "${constant[@]}"
scenario "Paper scenario, the paper's sines (mean 1.0 s, max |d'| 0.7; 30 s)" "$paper" sines
scenario "Paper scenario, OU (mean 1.0 s, sigma 0.05 s, tau 1 s, grid 0.1 s, in [0.6, 1.4], max |d'| 0.70; 30 s)" \
  "$paper" ou "${ou[@]}"
scenario "Paper scenario, the lte preset each way (OU 30 ms, Gilbert-Elliott loss ~1 %; 30 s)" \
  "$paper" lte "${lte[@]}"
scenario "Panda cutting experiment (config/experiment_panda.json, constant 0.1 s, 30 s)" \
  "$root/config/experiment_panda.json" panda

delays="0.05, 0.2, 0.5, 1, 2, 3"
sweep_map "Paper scenario (30 s, verdict window 7.85 s): the six over k_b" "$paper" map_paper \
  "p_d,pd_d,pd_d_gamma,pd_d_e,afpd_d,tdpa" controller.kb "2.5, 10, 40, 160" "$delays" 7.853981634 1.05
sweep_map "Paper scenario: wave over b" "$paper" map_paper_wave wave controller.wave.b \
  "0.25, 1, 4, 25" "$delays" 7.853981634 1.05
loop="$root/config/exact_one_link.json"
loop_delays="0, 0.1, 0.2, 0.3, 0.5, 0.8, 1.2, 1.6"
sweep_map "One-joint loop (config/exact_one_link.json, 40 s, window 10 s, growth 1.001): over k_b" \
  "$loop" map_loop "p_d,tdpa" controller.kb "1, 2, 4, 8" "$loop_delays" 10 1.001
sweep_map "One-joint loop: wave over b" "$loop" map_loop_wave wave controller.wave.b \
  "0.25, 1, 4, 16" "$loop_delays" 10 1.001

echo "Wall time of the script: $(($(date +%s) - started)) s." >>"$report"
cat "$report"
