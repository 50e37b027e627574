#!/usr/bin/env bash
# The dam break run side by side with SPlisHSPlasH on this machine: both
# programs alternately (ours, the reference, ours, ...), 2 threads each, with
# the default OpenMP wait policy and with OMP_WAIT_POLICY=PASSIVE for both.
#
#   SPLISHSPLASH_DIR=DIR bench/versus_reference.sh [BUILD_DIR]
#
# SPLISHSPLASH_DIR  a local build of SPlisHSPlasH: DIR/bin/SPHSimulator and
#                   its stock DIR/data/Scenes/DamBreakModel.json (required)
# BUILD_DIR         our build, with BUILD_DIR/bin/flotsam (default build)
# Environment (all optional):
#   RESULTS_DIR   where versus_reference.csv and .txt go
#                 (default bench/results/<cores>core-<arch>)
#   REPEATS       alternating repeats per case and wait policy (default 2, >= 1)
#   THREADS       threads of both programs (default 2)
#   QUICK=1       short durations, a check of the script and not a result
#                 (results then default to RESULTS_DIR/quick)
#   DUR_DFSPH_025, DUR_DFSPH_0125, DUR_WCSPH_025, DUR_WCSPH_0125
#                 simulated seconds of each case (default 3, 1, 0.5, 0.1)
#   CASES         a space-separated subset of the case names below
#   POLICIES      a subset of "default passive" (default both)
#   REF_DENSITY=0 skip the reference's density pass (see below)
#   OURS_CFL      our DFSPH cases' CFL number (default 0.4, the reference's
#                 0.4 x cflFactor 1); our steps then differ from the
#                 reference's, whose cflMethod 1 also lengthens its steps
#                 while its solver converges fast. 0.8 brings our mean
#                 density error to the reference's (bench/README.md)
#   OURS_STIFFNESS  our WCSPH cases' stiffness, m²/s² (default 350, the
#                 reference's speed of sound: c² = κγ/ρ0); a stiffer fluid
#                 at the same fixed step compares at equal density error
#   WORK_DIR      keep the runs' scenes and outputs there (default a
#                 temporary folder, removed at the end)
# Exit codes: 0 done; 2 a missing program, scene or bad setting (nothing run);
# 1 a run failed (the CSV holds the rows measured so far).
set -euo pipefail

die2() { echo "error: versus_reference.sh: $*" >&2; exit 2; }

here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-build}"
[[ $# -le 1 ]] || die2 "usage: SPLISHSPLASH_DIR=DIR bench/versus_reference.sh [BUILD_DIR]"

command -v python3 > /dev/null || die2 "python3 not found (it writes the scenes and reads the outputs)"
[[ -n "${SPLISHSPLASH_DIR:-}" ]] ||
  die2 "SPLISHSPLASH_DIR is not set: point it at a build of SPlisHSPlasH (with bin/SPHSimulator)"
ref_dir="$(cd "$SPLISHSPLASH_DIR" 2> /dev/null && pwd)" ||
  die2 "SPLISHSPLASH_DIR=$SPLISHSPLASH_DIR: no such folder"
ref_bin="$ref_dir/bin/SPHSimulator"
[[ -x "$ref_bin" ]] || die2 "SPLISHSPLASH_DIR: $ref_bin not found or not executable"
ref_scene="$ref_dir/data/Scenes/DamBreakModel.json"
[[ -f "$ref_scene" ]] || die2 "SPLISHSPLASH_DIR: $ref_scene not found (the stock scene)"
ours_bin="$build/bin/flotsam"
[[ -x "$ours_bin" ]] || die2 "BUILD_DIR: $ours_bin not found: build it first (cmake --build $build --target flotsam)"
ours_bin="$(cd "$(dirname "$ours_bin")" && pwd)/flotsam"

repeats="${REPEATS:-2}"
threads="${THREADS:-2}"
[[ "$repeats" =~ ^[1-9][0-9]*$ ]] || die2 "REPEATS=$repeats: must be a whole number >= 1"
[[ "$threads" =~ ^[1-9][0-9]*$ ]] || die2 "THREADS=$threads: must be a whole number >= 1"
quick="${QUICK:-0}"
ours_cfl="${OURS_CFL:-0.4}"
python3 -c 'import sys; c = float(sys.argv[1]); sys.exit(0 if 0 < c <= 1 else 1)' "$ours_cfl" 2> /dev/null ||
  die2 "OURS_CFL=$ours_cfl: must be a number in (0, 1]"
ours_stiffness="${OURS_STIFFNESS:-350}"
python3 -c 'import sys, math; k = float(sys.argv[1]); sys.exit(0 if math.isfinite(k) and 0 < k <= 1e6 else 1)' \
  "$ours_stiffness" 2> /dev/null || die2 "OURS_STIFFNESS=$ours_stiffness: must be a number in (0, 1e6]"
results="${RESULTS_DIR:-$here/results/$(nproc)core-$(uname -m)}"
if [[ "$quick" == 1 ]]; then
  [[ -n "${RESULTS_DIR:-}" ]] || results="$results/quick"
  d_dfsph_025="${DUR_DFSPH_025:-0.1}" d_dfsph_0125="${DUR_DFSPH_0125:-0.02}"
  d_wcsph_025="${DUR_WCSPH_025:-0.02}" d_wcsph_0125="${DUR_WCSPH_0125:-0.005}"
else
  d_dfsph_025="${DUR_DFSPH_025:-3}" d_dfsph_0125="${DUR_DFSPH_0125:-1}"
  d_wcsph_025="${DUR_WCSPH_025:-0.5}" d_wcsph_0125="${DUR_WCSPH_0125:-0.1}"
fi

# The cases: name, solver, particle radius (m), simulated seconds, fixed
# time step (s; 0: adaptive).
all_cases=(
  "dfsph-0.025 dfsph 0.025 $d_dfsph_025 0"
  "dfsph-0.0125 dfsph 0.0125 $d_dfsph_0125 0"
  "wcsph-0.025 wcsph 0.025 $d_wcsph_025 0.00025"
  "wcsph-0.0125 wcsph 0.0125 $d_wcsph_0125 0.00025"
)
cases=()
names=" "
for c in "${all_cases[@]}"; do
  read -r name _ _ dur _ <<< "$c"
  names+="$name "
  python3 -c 'import sys; d = float(sys.argv[1]); sys.exit(0 if d > 0 and d < 1e4 else 1)' "$dur" 2> /dev/null ||
    die2 "the duration of $name ($dur): must be a number of seconds > 0"
  if [[ -z "${CASES:-}" || " $CASES " == *" $name "* ]]; then cases+=("$c"); fi
done
for n in ${CASES:-}; do
  [[ "$names" == *" $n "* ]] || die2 "CASES: unknown case $n (dfsph-0.025 dfsph-0.0125 wcsph-0.025 wcsph-0.0125)"
done
[[ ${#cases[@]} -gt 0 ]] || die2 "CASES=\"${CASES:-}\" selects no case"
read -r -a policies <<< "${POLICIES:-default passive}"
for p in "${policies[@]}"; do
  [[ "$p" == default || "$p" == passive ]] || die2 "POLICIES: unknown wait policy $p (default, passive)"
done

work="${WORK_DIR:-}"
if [[ -z "$work" ]]; then
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
fi
mkdir -p "$work" "$results"
work="$(cd "$work" && pwd)"

# ---------------------------------------------------------------------------
# Scenes. Both sides: the stock scene's dam break, a 1 m cube of water at
# (-1.95, 0.05, -0.5)-(-0.95, 1.05, 0.5) in the open 4 x 3 x 1.5 m tank
# (-2, 0, -0.75)-(2, 3, 0.75); cubic spline; ν = 0.01 m²/s in the fluid and
# none at the walls (the reference's viscosityBoundary is 0 by default);
# CFL 0.4 (the reference's 0.4 × cflFactor 1), dt_max 0.005 s; DFSPH density
# 0.05 %, divergence 0.1 %, at most 100 iterations each (the stock scene's);
# WCSPH at a fixed step, c² = 350 m²/s² on both sides (the reference's Tait
# equation, κ = 50000 Pa and γ = 7, has c² = κγ/ρ0 = 350; ours is linear,
# p = k (ρ − ρ0), with c² = k). No exports on either side.
python3 - "$ref_scene" "$work" "$ours_cfl" "$ours_stiffness" "${cases[@]}" << 'EOF'
import json, os, sys

stock_path, work, ours_cfl = sys.argv[1], sys.argv[2], float(sys.argv[3])
ours_stiffness = float(sys.argv[4])
with open(stock_path) as f:
    stock = json.load(f)
stock_dir = os.path.dirname(os.path.abspath(stock_path))

REF_TAIT_STIFFNESS = 50000.0  # Pa; with γ = 7, c² = κγ/ρ0 = 350 m²/s²
REF_TAIT_EXPONENT = 7.0
OUR_STIFFNESS = ours_stiffness  # m²/s²; 350 is the same speed of sound
OUR_OUTPUT_FPS = 25    # rows of fluid.csv per simulated second (the reference's export rate)

for spec in sys.argv[5:]:
    name, solver, radius, duration, fixed_dt = spec.split()
    radius, duration, fixed_dt = float(radius), float(duration), float(fixed_dt)
    folder = os.path.join(work, name)
    os.makedirs(folder, exist_ok=True)

    # The reference: the stock scene, edited.
    ref = json.loads(json.dumps(stock))
    conf = ref["Configuration"]
    conf["particleRadius"] = radius
    conf["stopAt"] = duration
    conf["pause"] = False
    for key in ("enablePartioExport", "enableVTKExport", "enableRigidBodyExport",
                "enableRigidBodyVTKExport", "enableStateExport", "enableAsyncExport"):
        conf[key] = False
    if solver == "dfsph":
        conf["simulationMethod"] = 4
        dfsph = conf.setdefault("DFSPH", {})
        dfsph.update({"maxIterations": 100, "maxError": 0.05, "maxIterationsV": 100,
                      "maxErrorV": 0.1, "enableDivergenceSolver": True})
        conf["cflMethod"] = 1
        conf["cflFactor"] = 1
        conf["cflMaxTimeStepSize"] = 0.005
    else:
        conf["simulationMethod"] = 0
        conf["WCSPH"] = {"stiffness": REF_TAIT_STIFFNESS, "exponent": REF_TAIT_EXPONENT}
        conf["cflMethod"] = 0
        conf["timeStepSize"] = fixed_dt
    conf["kernel"] = 4      # precomputed cubic spline: the cubic spline, tabulated
    conf["gradKernel"] = 4
    mat = ref["Materials"][0]
    mat["viscosityMethod"] = 1
    mat.setdefault("Standard viscosity", {})["viscosity"] = 0.01
    mat["Standard viscosity"]["viscosityBoundary"] = 0.0
    for body in ref["RigidBodies"]:
        gf = body.get("geometryFile")
        if gf and not os.path.isabs(gf):
            body["geometryFile"] = os.path.normpath(os.path.join(stock_dir, gf))
    with open(os.path.join(folder, "reference.json"), "w") as f:
        json.dump(ref, f, indent=2)
    # The same scene with the densities exported 25 times a second, for the
    # reference's density error (it reports none); never timed.
    conf["enableVTKExport"] = True
    conf["dataExportFPS"] = OUR_OUTPUT_FPS
    conf["particleAttributes"] = "density"
    with open(os.path.join(folder, "reference_density.json"), "w") as f:
        json.dump(ref, f, indent=2)

    # Ours: the same dam break, read off the stock scene's block and box.
    block = stock["FluidBlocks"][0]
    lo = [s + t for s, t in zip(block["start"], block["translation"])]
    hi = [e + t for e, t in zip(block["end"], block["translation"])]
    box = stock["RigidBodies"][0]
    cmin = [t - 0.5 * s for t, s in zip(box["translation"], box["scale"])]
    cmax = [t + 0.5 * s for t, s in zip(box["translation"], box["scale"])]
    sim = {"particle_radius": radius, "kernel": "cubic", "solver": solver,
           "max_iterations": 100, "cfl": ours_cfl if solver == "dfsph" else 0.4, "dt_max": 0.005,
           "gravity": stock["Configuration"].get("gravitation", [0, -9.81, 0]),
           "duration": duration, "output_fps": OUR_OUTPUT_FPS}
    if solver == "dfsph":
        sim["max_density_error"] = 0.0005
        sim["max_divergence_error"] = 0.001
    else:
        sim["fixed_dt"] = fixed_dt
        sim["stiffness"] = OUR_STIFFNESS
    ours = {"name": "versus_" + name, "simulation": sim,
            "fluid": {"rest_density": 1000, "viscosity": 0.01, "boundary_viscosity": 0.0,
                      "blocks": [{"min": lo, "max": hi}]},
            "container": {"min": cmin, "max": cmax, "open_top": True}}
    with open(os.path.join(folder, "ours.json"), "w") as f:
        json.dump(ours, f, indent=2)
EOF

# ---------------------------------------------------------------------------
# One run of each program; each appends one CSV row.
csv="$results/versus_reference.csv"
echo "program,case,solver,radius,wait_policy,repeat,particles,steps,loop_seconds,ms_per_step,particle_steps_per_s,iterations,avg_density_error,density_iterations,divergence_iterations,frame_density_error,boundary_particles,simulated_seconds,wall_seconds,threads,threading,load_before" > "$csv.part"

# env_args: the environment of a wait policy, for both programs alike.
# "default" leaves OMP_WAIT_POLICY unset (libgomp then spins a while at a
# barrier before it sleeps).
policy_env() {
  if [[ "$1" == passive ]]; then
    env_args=(env OMP_WAIT_POLICY=PASSIVE OMP_NUM_THREADS="$threads")
  else
    env_args=(env -u OMP_WAIT_POLICY OMP_NUM_THREADS="$threads")
  fi
}

run_ours() {  # case-name solver radius policy repeat
  local out="$work/$1/ours-$4-$5"
  rm -rf "$out"
  local -a env_args
  policy_env "$4"
  local load
  load="$(cut -d' ' -f1 /proc/loadavg 2> /dev/null || echo nan)"
  if ! "${env_args[@]}" "$ours_bin" run "$work/$1/ours.json" --out "$out" --threads "$threads" --quiet \
    > "$out.log" 2>&1; then
    echo "versus_reference.sh: ours, $1 ($4, repeat $5) failed; its log:" >&2
    cat "$out.log" >&2
    return 1
  fi
  python3 - "$out" "$@" "$threads" "$load" >> "$csv.part" << 'EOF'
import csv, json, math, sys
out, name, solver, radius, policy, repeat, threads, load = sys.argv[1:]
s = json.load(open(out + "/summary.json"))
t = s["time_seconds"]
# The loop: stepping only (fluid + coupling + Bullet), no set-up, no output.
loop = t["fluid"] + t["coupling"] + t["bullet"]
steps, n = s["steps"], s["fluid_particles"]
rows = list(csv.DictReader(open(out + "/fluid.csv")))[1:]  # frames after t = 0
frame_err = sum(float(r["avg_density_error"]) for r in rows) / len(rows) if rows else math.nan
it, div = s["avg_solver_iterations"], s.get("avg_divergence_iterations", 0.0)
dens_it = it - div if solver == "dfsph" else math.nan
div_it = div if solver == "dfsph" else math.nan
print(",".join(str(v) for v in [
    "flotsam", name, solver, radius, policy, repeat, n, steps, f"{loop:.6g}",
    f"{1e3 * loop / steps:.6g}", f"{n * steps / loop:.6g}", f"{it:.4g}",
    f"{s['avg_density_error']:.6g}", f"{dens_it:.4g}", f"{div_it:.4g}", f"{frame_err:.6g}",
    s["boundary_particles"], f"{s['simulated_seconds']:.6g}", f"{s['wall_seconds']:.6g}", threads, "thread_pool",
    load]))
EOF
}

run_ref() {  # case-name solver radius policy repeat
  local out="$work/$1/ref-$4-$5"
  rm -rf "$out"
  mkdir -p "$out"
  local -a env_args
  policy_env "$4"
  local t0 t1 load
  load="$(cut -d' ' -f1 /proc/loadavg 2> /dev/null || echo nan)"
  t0=$(date +%s.%N)
  if ! "${env_args[@]}" "$ref_bin" --no-gui --no-initial-pause --output-dir "$out" \
    "$work/$1/reference.json" > "$out.log" 2>&1; then
    echo "versus_reference.sh: the reference, $1 ($4, repeat $5) failed; its log:" >&2
    tail -20 "$out.log" >&2
    return 1
  fi
  t1=$(date +%s.%N)
  python3 - "$out.log" "$work/$1/ref-density.txt" "$(python3 -c 'import sys; print("%.6g" % (float(sys.argv[2]) - float(sys.argv[1])))' "$t0" "$t1")" \
    "$@" "$threads" "$load" >> "$csv.part" << 'EOF'
import math, re, sys
log, density_file, wall, name, solver, radius, policy, repeat, threads, load = sys.argv[1:]
text = open(log, errors="replace").read()
def last(pattern):
    m = re.findall(pattern, text)
    return float(m[-1]) if m else math.nan
num = r"([-+0-9.eE]+)"
# The reference times each step ("SimStep": the time step itself, with its
# neighbour search; no set-up, no export) and prints the mean and the sum.
avg_ms = last(r"Average time: SimStep: " + num + " ms")
sum_ms = last(r"Time sum: SimStep: " + num + " ms")
n = last(r"Number of fluid particles: " + num)
# Printed only for particle-sampled walls; volume maps (the stock scene's) have none.
nb = last(r"Number of boundary particles: " + num)
nb = 0 if nb != nb else nb
steps = round(sum_ms / avg_ms) if avg_ms > 0 else math.nan
loop = sum_ms / 1e3
if solver == "dfsph":
    dens_it = last(r"Average number: DFSPH - iterations: " + num)
    div_it = last(r"Average number: DFSPH - iterationsV: " + num)
    it = dens_it + div_it
else:
    dens_it = div_it = math.nan
    it = 1.0
# Its density error: none in its output; the density pass's frames, if run.
try:
    frame_err = float(open(density_file).read().split()[0])
except (OSError, ValueError, IndexError):
    frame_err = math.nan
# Every step adds its dt to this counter: the sum is the simulated time.
sim_t = last(r"Total number: Time step size: " + num)
print(",".join(str(v) for v in [
    "splishsplash", name, solver, radius, policy, repeat, int(n) if n == n else "nan", steps,
    f"{loop:.6g}", f"{avg_ms:.6g}", f"{n * steps / loop:.6g}", f"{it:.4g}", f"{frame_err:.6g}",
    f"{dens_it:.4g}", f"{div_it:.4g}", f"{frame_err:.6g}", int(nb), f"{sim_t:.6g}", wall, threads,
    "openmp", load]))
EOF
}

# The reference's density error, from its densities exported 25 times a
# simulated second: the mean over those frames of each frame's mean
# compression max(0, ρ − ρ0)/ρ0, as fluid.csv's rows give ours. Run once per
# case, untimed, before the timed runs.
ref_density_pass() {  # case-name
  local out="$work/$1/ref-density"
  # Kept from an earlier run into the same WORK_DIR when the scene and the
  # program are the same.
  local stamp
  stamp="$(cat "$work/$1/reference_density.json"; stat -c '%n %s %Y' "$ref_bin")"
  if [[ -f "$work/$1/ref-density.txt" && "$(cat "$out.stamp" 2> /dev/null)" == "$stamp" ]]; then
    echo "    (kept from an earlier run in $work)" >&2
    return 0
  fi
  rm -f "$work/$1/ref-density.txt" "$out.stamp"
  rm -rf "$out"
  mkdir -p "$out"
  local -a env_args
  policy_env default
  if ! "${env_args[@]}" "$ref_bin" --no-gui --no-initial-pause --output-dir "$out" \
    "$work/$1/reference_density.json" > "$out.log" 2>&1; then
    echo "versus_reference.sh: the reference's density pass of $1 failed (its density error stays NaN)" >&2
    return 0
  fi
  python3 - "$out" "$work/$1/ref-density.txt" << 'EOF'
import glob, math, os, re, struct, sys
out, dest = sys.argv[1], sys.argv[2]
RHO0 = 1000.0
files = sorted(glob.glob(os.path.join(out, "vtk", "*.vtk")),
               key=lambda p: int(re.findall(r"(\d+)", os.path.basename(p))[-1]))
errs = []
for path in files[1:]:  # frames after t = 0, as ours
    data = open(path, "rb").read()
    m = re.search(rb"\ndensity 1 (\d+) (float|double)\n", data)
    if not m:
        continue
    n = int(m.group(1))
    size = 4 if m.group(2) == b"float" else 8
    vals = struct.unpack(">%d%s" % (n, "f" if size == 4 else "d"), data[m.end():m.end() + n * size])
    errs.append(sum(max(0.0, (r - RHO0) / RHO0) for r in vals) / n)
with open(dest, "w") as f:
    f.write("%.6g %d\n" % (sum(errs) / len(errs) if errs else math.nan, len(errs)))
EOF
  echo "$stamp" > "$out.stamp"
}

start_all=$(date +%s)
load_now="$(cut -d' ' -f1 /proc/loadavg 2> /dev/null || echo 0)"
if python3 -c 'import os, sys; sys.exit(0 if float(sys.argv[1]) > 0.5 * os.cpu_count() else 1)' "$load_now"; then
  echo "versus_reference.sh: warning: load average $load_now on $(nproc) cores before the runs: timings will be noisy (the CSV's load_before column has each run's)" >&2
fi
echo "versus_reference.sh: ${#cases[@]} cases x ${#policies[@]} wait policies x $repeats repeats, $threads threads; work in $work" >&2
if [[ "${REF_DENSITY:-1}" != 0 ]]; then
  for c in "${cases[@]}"; do
    read -r name _ <<< "$c"
    echo "  $name: the reference's density pass" >&2
    ref_density_pass "$name"
  done
fi
for policy in "${policies[@]}"; do
  for c in "${cases[@]}"; do
    read -r name solver radius _ <<< "$c"
    for ((rep = 1; rep <= repeats; ++rep)); do
      echo "  $name, wait policy $policy, repeat $rep: ours, then the reference" >&2
      run_ours "$name" "$solver" "$radius" "$policy" "$rep" || { mv "$csv.part" "$csv"; exit 1; }
      run_ref "$name" "$solver" "$radius" "$policy" "$rep" || { mv "$csv.part" "$csv"; exit 1; }
    done
  done
done
mv "$csv.part" "$csv"
elapsed=$(($(date +%s) - start_all))
echo "wrote $csv" >&2

# ---------------------------------------------------------------------------
# The summary: medians per case and wait policy, and ours / the reference's.
ours_commit="$(git -C "$here" rev-parse --short HEAD 2> /dev/null || echo unknown)"
ours_dirty="$(git -C "$here" status --porcelain --untracked-files=no 2> /dev/null | head -1)"
[[ -z "$ours_dirty" ]] || ours_commit="$ours_commit (with local changes)"
ref_commit="$(git -C "$ref_dir" rev-parse HEAD 2> /dev/null || echo unknown)"
ref_version="$(cat "$ref_dir/version.txt" 2> /dev/null || echo unknown)"
python3 - "$csv" "$results/versus_reference.txt" "$elapsed" "$ours_commit" "$ref_commit" \
  "$ref_version" "$repeats" "$threads" "$quick" "$ours_cfl" "$ours_stiffness" << 'EOF'
import csv, math, platform, statistics, subprocess, sys, time
path, dest, elapsed, ours_commit, ref_commit, ref_version, repeats, threads, quick, ours_cfl, ours_stiffness = sys.argv[1:]
rows = list(csv.DictReader(open(path)))

def f(r, k):
    try:
        return float(r[k])
    except (KeyError, ValueError):
        return math.nan

def med(vals):
    vals = [v for v in vals if v == v]
    return statistics.median(vals) if vals else math.nan

def cpu():
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"

def fmt(v, spec):
    return "nan" if v != v else format(v, spec)

lines = []
lines.append("Flotsam against SPlisHSPlasH, side by side (bench/versus_reference.sh)")
lines.append("date: %s; machine: %s, %s cores; %s threads each" %
             (time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), cpu(),
              subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip(), threads))
lines.append("ours: flotsam at %s (DFSPH cfl %s, WCSPH stiffness %s); reference: SPlisHSPlasH %s at %s" %
             (ours_commit, ours_cfl, ours_stiffness, ref_version, ref_commit))
lines.append("%s alternating repeats per case and wait policy; the whole run took %d s%s" %
             (repeats, int(elapsed), "; QUICK=1: short durations, a check, not a result" if quick == "1" else ""))
lines.append("loop = stepping only (ours: summary.json's fluid + coupling + Bullet seconds;")
lines.append("       the reference: its own 'SimStep' timer); no set-up, no output.")
lines.append("Our core runs on its own thread pool, not OpenMP: OMP_WAIT_POLICY changes nothing")
lines.append("in it (it is set for both programs all the same).")
lines.append("ratio = median particle-steps/s of ours / of the reference's; range = over the")
lines.append("alternating pairs (repeat k of ours against repeat k of the reference).")
lines.append("density error: mean compression max(0, rho - rho0)/rho0; 'frames' = the mean over")
lines.append("the 25-a-second frames after t = 0 (the reference's from a separate untimed run")
lines.append("exporting its densities; it prints none), 'steps' = ours over every step (dt-weighted).")
lines.append("sim/s ratio = ours / the reference's median simulated seconds per loop second (the")
lines.append("programs take different steps; more particles on our side weigh against us here).")
lines.append("load max = the largest 1-minute load average as a run of the row started (about")
lines.append("the thread count is the benchmark itself; more is another program's load).")
lines.append("")
row = "%-13s %-8s %11s %9s %10s %10s %10s %10s %6s %11s %6s %8s %8s %9s %9s %9s %5s"
lines.append(row % ("case", "policy", "particles", "steps", "ours ms/st", "ref ms/st",
                    "ours p-s/s", "ref p-s/s", "ratio", "pair range", "sim/s", "it ours",
                    "it ref", "err ours", "err ours", "err ref", "load"))
lines.append(row % ("", "", "ours/ref", "ours/ref", "", "", "", "", "", "", "ratio",
                    "dens+div", "dens+div", "steps %", "frames %", "frames %", "max"))
order = []
for r in rows:
    key = (r["case"], r["wait_policy"])
    if key not in order:
        order.append(key)
for case, policy in order:
    sel = lambda prog: [r for r in rows if r["case"] == case and r["wait_policy"] == policy
                        and r["program"] == prog]
    o, s = sel("flotsam"), sel("splishsplash")
    po = med([f(r, "particle_steps_per_s") for r in o])
    ps = med([f(r, "particle_steps_per_s") for r in s])
    pairs = [f(a, "particle_steps_per_s") / f(b, "particle_steps_per_s")
             for a in o for b in s if a["repeat"] == b["repeat"]]
    pairs = [p for p in pairs if p == p]
    rng = "%.2f-%.2f" % (min(pairs), max(pairs)) if pairs else "nan"
    def rate(rs):  # median simulated seconds per loop second
        return med([f(r, "simulated_seconds") / f(r, "loop_seconds") for r in rs])
    def its(rs):
        d = med([f(r, "density_iterations") for r in rs])
        v = med([f(r, "divergence_iterations") for r in rs])
        return "%.1f+%.1f" % (d, v) if d == d else "1"
    lines.append(row % (
        case, policy,
        "%s/%s" % (fmt(med([f(r, "particles") for r in o]), ".0f"),
                   fmt(med([f(r, "particles") for r in s]), ".0f")),
        "%s/%s" % (fmt(med([f(r, "steps") for r in o]), ".0f"),
                   fmt(med([f(r, "steps") for r in s]), ".0f")),
        fmt(med([f(r, "ms_per_step") for r in o]), ".3g"),
        fmt(med([f(r, "ms_per_step") for r in s]), ".3g"),
        fmt(po / 1e3, ".0f") + "k", fmt(ps / 1e3, ".0f") + "k",
        fmt(po / ps, ".2f"), rng, fmt(rate(o) / rate(s), ".2f"), its(o), its(s),
        fmt(100 * med([f(r, "avg_density_error") for r in o]), ".3g"),
        fmt(100 * med([f(r, "frame_density_error") for r in o]), ".3g"),
        fmt(100 * med([f(r, "frame_density_error") for r in s]), ".3g"),
        fmt(max([f(r, "load_before") for r in o + s] or [math.nan]), ".1f")))
text = "\n".join(lines) + "\n"
open(dest, "w").write(text)
sys.stdout.write(text)
EOF
echo "wrote $results/versus_reference.txt" >&2
