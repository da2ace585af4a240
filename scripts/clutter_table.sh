#!/usr/bin/env bash
# The cluttered scenarios x command filters: runs each shipped clutter
# scenario with every follower on saturation only (no avoidance), on the
# potential field (apf, then saturation) and on the barrier filter (cbf),
# and prints the markdown table the README shows.
# Usage: scripts/clutter_table.sh [OUT_ROOT]   (needs jq; ~6 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
APP=${FORMSIM_APP:-./build/apps/formsim/formsim}
ROOT=${1:-out/clutter_table}
mkdir -p "$ROOT"
QUIET=(--quiet --set output.plots=false --set output.rawlog=false
       --set output.simplemap=false --set output.gridmap=false
       --set output.octomap=false --set output.scene3d=false
       --set output.metrics_csv=false --set output.trajectories_csv=false
       --set checks.navigation=false)

# The table's cells from summary.json: collisions (all robots), the
# smallest wall / robot clearance of any follower, the longest time a
# follower was stuck (error > 1 m for > 10 s) and the filters' deadlocks,
# leader waypoints (each leader's, with extra leaders), followers settled
# (< 5 cm to the end), the last settle time after the last leader's last
# waypoint, the worst final error. The navigation check is off: a leader
# that does not arrive is a cell of the table, not a failed script.
row='
  def r2: . * 100 | round / 100;
  def r1: . * 10 | round / 10;
  [ (.collisions | tostring),
    ("\([.followers[].min_wall_clearance_m | select(. != null)] | min | r2) / \([.followers[].min_robot_clearance_m | select(. != null)] | min | r2)"),
    ([.followers[].stuck_time_s] | max | r1 | tostring),
    ([.followers[].deadlocks] | add | tostring),
    ([.leader] + (.extra_leaders // []) | map("\(.waypoints_reached)/\(.waypoints_total)") | join(" + ")),
    "\([.followers[] | select(.settle_time_s != null)] | length)/\(.followers | length)",
    ([.leader] + (.extra_leaders // []) | map(.navigation_finished_at_s)) as $ends |
    (if ($ends | any(. == null)) or
        ([.followers[].settle_time_s] | any(. == null)) then "–"
     else ([.followers[].settle_time_s] | max) - ($ends | max)
          | r1 | tostring end),
    ([.followers[].final_error_m] | max | . * 1000 | round | tostring)
  ] | join(" | ")'

echo "| scenario | filters | collisions | min wall / robot clearance [m] | longest stuck [s] | deadlocks | waypoints | settled | settled after the leader [s] | worst final error [mm] |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for sc in corridor_wedge office_wedge hexagon_pillars crossing; do
  cfg=config/$sc.ini
  names=$(sed -n 's|^followers *= *\([^/]*\).*|\1|p' "$cfg" | head -1)
  for filters in saturation "apf saturation" cbf; do
    tag=${filters%% *}
    out=$ROOT/$sc.$tag
    sets=()
    for f in $names; do sets+=(--set "$f.filters=$filters"); done
    "$APP" "$cfg" "${QUIET[@]}" "${sets[@]}" --out "$out" 2>/dev/null ||
      { echo "formsim failed on $sc with $filters" >&2; exit 1; }
    echo "| \`$sc\` | \`$filters\` | $(jq -r "$row" "$out/summary.json") |"
  done
done
