#!/usr/bin/env bash
# Performance: runs bench_performance (the reference dam break against
# SPlisHSPlasH's figures, cost and memory per particle from 10k to 1M
# particles and 1 against 2 threads, the coupling's share with 20 floating
# bricks) and plots the scaling.
#
#   bench/performance.sh [BUILD_DIR] [RESULTS_DIR] [-- FLAG...]
#   bench/performance.sh --plot CSV      (plot an existing scaling.csv beside it)
#
# BUILD_DIR    a Release build with the benchmarks (default build)
# RESULTS_DIR  where performance.csv, scaling.csv, coupling.csv, the printed
#              tables (performance.txt) and scaling.png go
#              (default bench/results/<cores>core-<arch>)
# FLAG...      passed on to bench_performance, e.g. for a quick check:
#              -- --duration-scale 0.02 --max-particles 30000 --repeats 1 --steps 4
# The plot needs gnuplot (Debian: apt-get install -y gnuplot-nox); without
# it the CSVs are still written. Run it on an otherwise idle machine: every
# case uses 2 threads, and a 2-thread step waits at its barrier for a core
# that another process holds.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [[ "${1:-}" == "--plot" ]]; then
  [[ -f "${2:-}" ]] || { echo "performance.sh: --plot needs an existing CSV" >&2; exit 2; }
  results="$(cd "$(dirname "$2")" && pwd)"
  csv="$results/$(basename "$2")"
else
  build="build"
  results="$here/results/$(nproc)core-$(uname -m)"
  if [[ $# -gt 0 && "$1" != "--" ]]; then build="$1"; shift; fi
  if [[ $# -gt 0 && "$1" != "--" ]]; then results="$1"; shift; fi
  if [[ $# -gt 0 ]]; then
    [[ "$1" == "--" ]] || { echo "performance.sh: $1: expected -- before the program's flags" >&2; exit 2; }
    shift
  fi
  program="$build/bench/bench_performance"
  if [[ ! -x "$program" ]]; then
    echo "performance.sh: $program not found: build it first (cmake --build $build --target bench_performance)" >&2
    exit 2
  fi
  mkdir -p "$results"
  # The runs' outputs (fluid.csv, bodies.csv, the scaling scenes) go to a
  # folder of ours, so that an interrupted run leaves nothing behind.
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
  "$program" --out "$results" --work "$work" "$@" | tee "$results/performance.txt"
  echo "wrote $results/performance.txt"
  csv="$results/scaling.csv"
  [[ -f "$csv" ]] || exit 0  # --scaling was not among the parts run
fi

if ! command -v gnuplot > /dev/null; then
  echo "performance.sh: gnuplot not found (apt-get install -y gnuplot-nox): no plot" >&2
  exit 0
fi
# Columns by name, so that a column added to scaling.csv moves nothing here.
col() {
  local i
  i=$(awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) print i; exit }' "$csv")
  [[ -n "$i" ]] || { echo "performance.sh: $csv has no column $1" >&2; exit 1; }
  echo "$i"
}
series=$(col series) solver=$(col solver) status=$(col status) threads=$(col threads)
particles=$(col particles) ns=$(col ns_per_particle_step) bytes=$(col bytes_per_particle)
marginal=$(col marginal_bytes_per_particle)
rows() {  # the size series of one solver, finished runs only (values by -v: no quotes inside gnuplot's)
  echo "< awk -F, -v se=size -v so=$1 -v ok=ok 'NR > 1 && \$$series == se && \$$solver == so && \$$status == ok' $csv"
}
count=$(awk -F, -v s="$series" -v t="$status" 'NR > 1 && $s == "size" && $t == "ok"' "$csv" | wc -l)
[[ $count -gt 0 ]] || { echo "performance.sh: no finished size runs in $csv: no plot" >&2; exit 1; }
nthreads=$(awk -F, -v s="$series" -v t="$threads" 'NR > 1 && $s == "size" { print $t; exit }' "$csv")
# Left: cost per particle-step against size (flat is linear scaling); right:
# peak resident memory per fluid particle, with the 600 B goal, solid; dashed
# without the program's own resident memory before the scene is read, which
# is most of the peak at 10k.
gnuplot <<EOF
set terminal pngcairo size 1000,440 font ",10"
set output "$results/scaling.png"
set datafile separator ","
set multiplot layout 1,2 title "Scaling, 0.5 m deep layer at r = 0.0125 m ($nthreads threads; median of repeats)"
set logscale x
set xlabel "fluid particles"
set format x "%.0s%c"
set grid
set key top left
set yrange [0:*]
set title "cost per particle-step"
set ylabel "ns per particle-step"
plot "$(rows dfsph)" using $particles:$ns with linespoints pt 5 lw 2 lc rgb "#1b9e77" title "dfsph", \
     "$(rows wcsph)" using $particles:$ns with linespoints pt 7 lw 2 lc rgb "#d95f02" title "wcsph"
set title "peak resident memory per fluid particle"
set ylabel "bytes per particle"
set key top right
plot "$(rows dfsph)" using $particles:$bytes with linespoints pt 5 lw 2 lc rgb "#1b9e77" title "dfsph", \
     "$(rows wcsph)" using $particles:$bytes with linespoints pt 7 lw 2 lc rgb "#d95f02" title "wcsph", \
     "$(rows dfsph)" using $particles:$marginal with linespoints pt 4 dt 2 lc rgb "#1b9e77" title "dfsph, less start-up", \
     "$(rows wcsph)" using $particles:$marginal with linespoints pt 6 dt 2 lc rgb "#d95f02" title "wcsph, less start-up", \
     600 with lines dt 2 lw 1 lc rgb "black" title "goal at 1M: 600 B"
unset multiplot
EOF
echo "wrote $results/scaling.png"
