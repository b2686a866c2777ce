# bench/load.sh: sourced by the benchmark scripts (runtime_bench.sh, record_cost.sh): the load
# average and the wait for a quiet machine before measuring (docs/results.md, "Machine").

# The 1-, 5- and 15-minute load averages, "a b c".
loadavg() { local a b c _r; read -r a b c _r </proc/loadavg; echo "$a $b $c"; }

# wait_for_load LIMIT MAX_S STEP_S: sleeps in steps of STEP_S while the 1-minute load average
# is at least LIMIT, for at most MAX_S seconds (then says so and returns); LIMIT 0: no wait.
wait_for_load() {
  local limit=$1 max=${2%.*} step=$3 waited=0
  awk -v t="$limit" 'BEGIN{exit !(t > 0)}' || return 0
  while awk -v l="$(cut -d' ' -f1 /proc/loadavg)" -v t="$limit" 'BEGIN{exit !(l >= t)}'; do
    if (( waited >= max )); then
      echo "== load average $(loadavg) still >= $limit after ${waited} s: running anyway" >&2
      return 0
    fi
    (( waited % 60 == 0 )) && echo "== load average $(loadavg), waiting for < $limit (${waited} s)" >&2
    sleep "$step"
    waited=$((waited + step))
  done
}
