#!/usr/bin/env bash
# The cost of DFSPH's strong fluid–body coupling: the buoyancy scene
# (assets/scenes/buoyancy.json, five bricks of 0.16–7.8 ρ0 in a pool of
# 11,520 particles) under DFSPH with strong coupling (the default), DFSPH
# with weak coupling, and WCSPH, each repeated; and a 0.12 m cube of
# 0.001–100 ρ0 released on the surface of a small tank, strong against weak
# (status and where the cube ends).
#
#   bench/strong_coupling.sh [BUILD_DIR] [RESULTS_DIR] [REPEATS]
#
# BUILD_DIR    a Release build with the flotsam program (default build)
# RESULTS_DIR  where strong_coupling.csv and strong_coupling_sweep.csv go
#              (default bench/results/<cores>core-<arch>)
# REPEATS      runs of each buoyancy case (default 3); the README quotes medians
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
top="$(cd "$here/.." && pwd)"
build="${1:-build}"
results="${2:-$here/results/$(nproc)core-$(uname -m)}"
repeats="${3:-3}"
flotsam="$build/bin/flotsam"
if [[ ! -x "$flotsam" ]]; then
  echo "strong_coupling.sh: $flotsam not found: build it first (cmake --build $build --target flotsam)" >&2
  exit 2
fi
mkdir -p "$results"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
threads="$(nproc)"

# A number from summary.json by key.
field() { grep -o "\"$2\": *[-0-9.e+]*" "$1" | head -n 1 | sed 's/.*: *//'; }
# A column of the last bodies.csv row of a body.
last_column() {
  awk -F, -v name="$2" -v col="$3" 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == col) c = i; next }
                                    $2 == name { v = $c } END { print v }' "$1"
}

csv="$results/strong_coupling.csv"
echo "case,solver,coupling,repeat,status,steps,simulated_seconds,wall_seconds,wall_per_simulated,avg_solver_iterations,threads" > "$csv"
for c in "dfsph strong" "dfsph weak" "wcsph weak"; do
  set -- $c
  for k in $(seq 1 "$repeats"); do
    out="$work/buoyancy_$1_$2_$k"
    rc=0
    OMP_WAIT_POLICY=PASSIVE "$flotsam" run "$top/assets/scenes/buoyancy.json" --out "$out" --quiet \
      --threads "$threads" --set "simulation.solver=$1" --set "simulation.coupling=$2" > /dev/null 2>&1 || rc=$?
    s="$out/summary.json"
    status=$(grep -o '"status": *"[a-z]*"' "$s" | sed 's/.*"\([a-z]*\)"$/\1/')
    wall=$(field "$s" wall_seconds)
    sim=$(field "$s" simulated_seconds)
    echo "buoyancy,$1,$2,$k,$status,$(field "$s" steps),$sim,$wall,$(awk -v w="$wall" -v s="$sim" 'BEGIN { printf "%.3f", w / s }'),$(field "$s" avg_solver_iterations),$threads" >> "$csv"
    echo "buoyancy $1 $2 run $k: exit $rc, $status, $wall s wall" >&2
  done
done
echo "wrote $csv"

sweep="$results/strong_coupling_sweep.csv"
echo "density_ratio,coupling,status,wall_seconds,avg_solver_iterations,final_y,final_vy" > "$sweep"
cube="$work/cube.json"
cat > "$cube" << 'EOF'
{
  "name": "cube",
  "simulation": { "particle_radius": 0.0125, "duration": 2.5, "output_fps": 20 },
  "fluid": { "blocks": [ { "min": [0, 0, 0], "max": [0.3, 0.2, 0.3] } ] },
  "container": { "min": [0, 0, 0], "max": [0.3, 0.4, 0.3] },
  "bodies": [ { "name": "cube", "shape": { "type": "box", "half_extents": [0.06, 0.06, 0.06] },
                "density": 500, "position": [0.15, 0.26, 0.15] } ]
}
EOF
for ratio in 0.001 0.01 0.05 0.2 0.5 0.8 0.95 2 20 100; do
  density=$(awk -v r="$ratio" 'BEGIN { print r * 1000 }')
  for coupling in strong weak; do
    out="$work/cube_${ratio}_$coupling"
    OMP_WAIT_POLICY=PASSIVE "$flotsam" run "$cube" --out "$out" --quiet --threads "$threads" \
      --set "bodies.0.density=$density" --set "simulation.coupling=$coupling" > /dev/null 2>&1 || true
    s="$out/summary.json"
    status=$(grep -o '"status": *"[a-z]*"' "$s" | sed 's/.*"\([a-z]*\)"$/\1/')
    echo "$ratio,$coupling,$status,$(field "$s" wall_seconds),$(field "$s" avg_solver_iterations),$(last_column "$out/bodies.csv" cube y),$(last_column "$out/bodies.csv" cube vy)" >> "$sweep"
  done
done
echo "wrote $sweep"
