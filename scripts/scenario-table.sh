#!/usr/bin/env bash
# Issue 5's simulator table: every scenario, lidar-only and RGB-D-only, with the dik preset and
# baseline-mcl side by side. Usage: scripts/scenario-table.sh [SEED] [RATE_HZ] [WORK_DIR]
# Needs a release build (cargo build --release); prints a Markdown table on stdout.
set -euo pipefail
seed=${1:-1}
rate=${2:-1}
work=${3:-target/scenario-table}
bin=${DIKSLAM:-target/release/dikslam}
mkdir -p "$work"

row() { # name sim-args...
  local name=$1
  shift
  local data="$work/$name-data"
  [ -f "$data/events.json" ] || "$bin" sim "$@" --seed "$seed" --rate "$rate" -o "$data" >/dev/null
  runs "$name" "$data"
}

sessions() { # each day of the sessions scenario on its own (the demo runs day 2 against day 1)
  local data="$work/sessions-data"
  [ -f "$data/session_2/events.json" ] ||
    "$bin" sim --scenario sessions --seed "$seed" --rate "$rate" -o "$data" >/dev/null
  runs sessions-day1 "$data/session_1"
  runs sessions-day2 "$data/session_2"
}

runs() { # name dataset
  local name=$1 data=$2
  for sensors in lidar rgbd; do
    for preset in dik baseline-mcl; do
      local out="$work/$name-$sensors-$preset"
      "$bin" run "$data" --sensors "$sensors" --preset "$preset" --seed "$seed" -o "$out" --json \
        >"$out.json"
      python3 - "$name" "$sensors" "$preset" "$out.json" <<'PY'
import json, sys
name, sensors, preset, path = sys.argv[1:]
r = json.load(open(path))
k, c = r.get("kidnaps") or {}, r.get("changes") or {}
def f(v, fmt):
    return "–" if v is None else format(v, fmt)
kid = f"{k['detected']}/{k['recovered']}/{k['events']} ({k['false_alarms']} false)" if k else "–"
rate = None if c.get("rate") is None else 100 * c["rate"]
chg = f"{f(rate, '.0f')} % / {f(c.get('precision'), '.2f')}" if c.get("truth") else "–"
total = r["timings_ms"].get("total", {})
print(f"| {name} | {sensors} | {preset} | {r['frames']} | {f(r.get('ate_rmse_m'), '.3f')} | {kid} | {chg} | {f(total.get('mean'), '.1f')} | {f(r.get('fps'), '.1f')} |")
PY
    done
  done
}

echo "| scenario | sensors | preset | frames | ATE m | kidnaps det/rec/all | changes rate / precision | ms/frame | fps |"
echo "|---|---|---|---|---|---|---|---|---|"
row static --scenario static
row kidnap --scenario kidnap
row dynamic --scenario dynamic
row dynamic-noise5 --scenario dynamic --noise 5
row illumination-5 --scenario illumination --noise 5
row illumination-10 --scenario illumination --noise 10
sessions
