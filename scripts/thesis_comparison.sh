#!/usr/bin/env bash
# The thesis's controller comparison, both ways: its own ROS set-up (no
# filter: the raw estimator) and formsim's (SVSF), with the Burger's
# saturation on (the ODE Burgers, commands saturated) and off (ideal
# unicycles, no limit), for both laws on both ROS trajectories; and the
# MATLAB cases at common thresholds. Prints the markdown tables the README
# shows. Usage: scripts/thesis_comparison.sh [OUT_ROOT]   (needs jq)
set -euo pipefail
cd "$(dirname "$0")/.."
APP=./build/apps/formsim/formsim
ROOT=${1:-out/thesis_comparison}
mkdir -p "$ROOT"
QUIET=(--quiet --set output.plots=false --set output.rawlog=false
       --set output.simplemap=false --set output.gridmap=false
       --set output.octomap=false --set output.scene3d=false
       --set output.metrics_csv=false --set output.trajectories_csv=false)

# Settle time in s of the slowest follower ("never" if one never settles).
slowest='[.followers[].settle_time_s] | if any(. == null) then "never"
         else (max * 10 | round / 10 | tostring) end'
# Mean over the followers, in mm / mrad.
mean_mm='[.followers[].steady_rms_error_m] | if any(. == null) then "-"
         else (add / length * 10000 | round / 10 | tostring) end'
mean_mrad='[.followers[].steady_rms_heading_error_rad] | if any(. == null)
           then "-" else (add / length * 10000 | round / 10 | tostring) end'
each='[.followers[].settle_time_s | if . == null then "never"
      else (. * 10 | round / 10 | tostring) end] | join(" / ")'

echo "| trajectory | law | saturation | estimator | settle < 1 cm [s] | settle < 2 cm [s] | settle < 5 cm, fol1 / fol2 / fol3 [s] | steady RMS [mm] | steady heading RMS [mrad] |"
echo "|---|---|---|---|---|---|---|---|---|"
for traj in rounded s; do
  for law in lyapunov fl; do
    cfg=config/seed_${traj}_${law}.ini
    for sat in true false; do
      for est in raw svsf; do
        # Off: ideal unicycles (kinematic backend) and no saturation filter:
        # the ODE Burger's wheel servos clamp its speed whatever the law
        # asks, so only the kinematic plant shows the unsaturated laws.
        sets=(--set saturation.enabled=$sat)
        [ $sat = false ] && sets+=(--set scenario.backend=kinematic)
        for f in fol1 fol2 fol3; do sets+=(--set "$f.estimator=$est"); done
        row="| $traj | $law | $([ $sat = true ] && echo on || echo off) | $est"
        for th in 0.01 0.02 0.05; do
          out="$ROOT/$traj.$law.sat_$sat.$est.$th"
          "$APP" "$cfg" "${QUIET[@]}" "${sets[@]}" \
            --set metrics.settle_threshold_m=$th --out "$out" >/dev/null
          case $th in
            0.05) row="$row | $(jq -r "$each" "$out/summary.json") | $(jq -r "$mean_mm" "$out/summary.json") | $(jq -r "$mean_mrad" "$out/summary.json") |" ;;
            *) row="$row | $(jq -r "$slowest" "$out/summary.json")" ;;
          esac
        done
        echo "$row"
      done
    done
  done
done

echo
echo "| MATLAB case | settle < 1 cm [s] | settle < 2 cm [s] | settle < 5 cm [s] | steady heading error [rad] |"
echo "|---|---|---|---|---|"
for c in lyapunov fl kanayama; do
  row="| seed_matlab_$c"
  for th in 0.01 0.02 0.05; do
    out="$ROOT/matlab_$c.$th"
    "$APP" "config/seed_matlab_$c.ini" "${QUIET[@]}" \
      --set metrics.settle_threshold_m=$th --out "$out" >/dev/null
    row="$row | $(jq -r '.followers[0].settle_time_s | if . == null then "never" else (. * 1000 | round / 1000 | tostring) end' "$out/summary.json")"
  done
  row="$row | $(jq -r '.followers[0].steady_rms_heading_error_rad | if . == null then "-" else (. * 1000 | round / 1000 | tostring) end' "$out/summary.json") |"
  echo "$row"
done
