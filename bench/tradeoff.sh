#!/usr/bin/env bash
# The speed–accuracy trade: runs bench_tradeoff (hydrostatic tank, Martin &
# Moyce dam break, floating brick over solver × radius × tolerance × CFL ×
# kernel) and plots error against cost per scene with the Pareto front.
#
#   bench/tradeoff.sh [BUILD_DIR] [RESULTS_DIR]
#   bench/tradeoff.sh --plot CSV      (plot an existing CSV beside it)
#
# BUILD_DIR    a Release build with the benchmarks (default build)
# RESULTS_DIR  where tradeoff.csv and tradeoff.png go
#              (default bench/results/<cores>core-<arch>)
# The plot needs gnuplot (Debian: apt-get install -y gnuplot-nox); without
# it the CSV is still written. A double-precision build
# (-DFLOTSAM_DOUBLE=ON) writes its own rows with precision "double": pass
# its folder and another RESULTS_DIR to compare.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [[ "${1:-}" == "--plot" ]]; then
  [[ -f "${2:-}" ]] || { echo "tradeoff.sh: --plot needs an existing CSV" >&2; exit 2; }
  results="$(cd "$(dirname "$2")" && pwd)"
  csv="$results/$(basename "$2")"
else
  build="${1:-build}"
  results="${2:-$here/results/$(nproc)core-$(uname -m)}"
  program="$build/bench/bench_tradeoff"
  if [[ ! -x "$program" ]]; then
    echo "tradeoff.sh: $program not found: build it first (cmake --build $build --target bench_tradeoff)" >&2
    exit 2
  fi
  mkdir -p "$results"
  csv="$results/tradeoff.csv"
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
  OMP_WAIT_POLICY=PASSIVE "$program" --threads "$(nproc)" --csv "$csv" --work "$work" > /dev/null
  echo "wrote $csv"
fi

if ! command -v gnuplot > /dev/null; then
  echo "tradeoff.sh: gnuplot not found (apt-get install -y gnuplot-nox): no plot" >&2
  exit 0
fi
# One panel per scene: x = wall seconds per simulated second, y = the
# scene's headline error; points by solver, the Pareto front as a line.
scenes=""
for s in hydrostatic dam_break brick; do
  if awk -F, -v s="$s" 'NR>1 && $1==s && $9=="ok" {found=1} END {exit !found}' "$csv"; then scenes="$scenes $s"; fi
done
count=$(wc -w <<< "$scenes")
[[ $count -gt 0 ]] || { echo "tradeoff.sh: no finished runs in $csv: no plot" >&2; exit 1; }
gnuplot <<EOF
set terminal pngcairo size $((500 * count)),480 font ",10"
set output "$results/tradeoff.png"
set datafile separator ","
set multiplot layout 1,$count title "Accuracy against cost (2 threads; one run each)"
set logscale xy
set xlabel "wall seconds per simulated second"
set key top right
set grid
do for [s in "$scenes"] {
  if (s eq "hydrostatic") { set ylabel "|floor pressure / rho0 g H - 1|"; set title "hydrostatic tank" }
  if (s eq "dam_break") { set ylabel "mean |Z - Z_MM| / Z_MM, T = 0.8-3"; set title "dam break vs Martin and Moyce 1952" }
  if (s eq "brick") { set ylabel "|submerged fraction - 0.6|"; set title "0.6 rho0 brick, Archimedes" }
  plot "< awk -F, -v s=".s." 'NR>1 && \$1==s && \$9==\"ok\" && \$2==\"wcsph\"' $csv" using 15:27 with points pt 7 ps 1.2 lc rgb "#d95f02" title "wcsph", \
       "< awk -F, -v s=".s." 'NR>1 && \$1==s && \$9==\"ok\" && \$2==\"dfsph\"' $csv" using 15:27 with points pt 5 ps 1.2 lc rgb "#1b9e77" title "dfsph", \
       "< awk -F, -v s=".s." 'NR>1 && \$1==s && \$28==1' $csv | sort -t, -k15,15g" using 15:27 with lines lw 2 lc rgb "black" title "Pareto front"
}
unset multiplot
EOF
echo "wrote $results/tradeoff.png"
