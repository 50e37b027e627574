// How fast Flotsam is: against a reference SPH code on the same dam break,
// across problem sizes and thread counts, and what coupling rigid bodies
// costs. Three parts, each a table on stdout and a CSV under --out;
// bench/performance.sh runs them all and plots scaling.csv. See bench/README.md.
//
//   --reference  assets/scenes/bench_dam_break.json (a 1 m cube of water in a
//                4 × 3 × 1.5 m open tank) at r = 0.025 and 0.0125, DFSPH and
//                WCSPH, through runScene as `flotsam run` runs it, beside the
//                figures SPlisHSPlasH 2.16 gave for its DamBreakModel scene on
//                a 2-core x86_64 VM (performance.csv)
//   --scaling    a 0.5 m deep layer of water from 10k to 1M particles, both
//                solvers, a fixed number of fixed steps: cost per
//                particle-step and resident memory per particle; 1 against N
//                threads at 100k (scaling.csv)
//   --coupling   assets/scenes/bench_bricks.json, 20 floating bricks: the
//                share of the loop spent in the coupling and in Bullet
//                (coupling.csv)
//
// Every case runs in a child process of this program (`--one`, the binary
// re-executed through /proc/self/exe), so that its peak resident memory
// (VmHWM) is its own and not the largest of the cases before it.
//
// The harness (child processes, repeats, formatting) is perf_harness.*; each
// part is a file of its own: perf_reference.cpp, perf_scaling.cpp,
// perf_coupling.cpp. This file reads the flags.
#include "perf_harness.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

using namespace flotsam::bench;

namespace {

// ---------------------------------------------------------------------------
// Flags

void printUsage(std::FILE* to) {
  std::fprintf(
      to,
      "usage: bench_performance [--reference] [--scaling] [--coupling] [--out DIR] [--threads N]\n"
      "                         [--duration-scale F] [--runs LIST] [--max-particles N] [--repeats "
      "K]\n"
      "                         [--steps N] [--assets DIR] [--work DIR]\n"
      "  --reference         the dam break against SPlisHSPlasH's figures (performance.csv)\n"
      "  --scaling           10k to 1M particles, and 1 against N threads (scaling.csv)\n"
      "  --coupling          20 floating bricks: coupling and Bullet share (coupling.csv)\n"
      "                      (none of the three: all of them)\n"
      "  --out DIR           folder of the CSVs (default bench/results/2core-x86_64)\n"
      "  --threads N         threads, >= 1 (default 2)\n"
      "  --duration-scale F  multiplies every simulated duration, > 0 (default 1; 0.02 for a quick "
      "check)\n"
      "  --runs LIST         reference runs, comma-separated, of dfsph-0.025, dfsph-0.0125,\n"
      "                      wcsph-0.025, wcsph-0.0125 (default all)\n"
      "  --max-particles N   largest scaling size, of 10k 30k 100k 300k 1M (default 1000000)\n"
      "  --repeats K         repeats of every case, the median by loop time reported, >= 1\n"
      "                      (default 3; sizes of 1M run once)\n"
      "  --steps N           timed steps of each scaling case, after %d warm-up, >= 1 (default "
      "%d)\n"
      "  --assets DIR        the assets folder (default %s)\n"
      "  --work DIR          keep the runs' outputs here (default a temporary folder, removed)\n"
      "internal: bench_performance --one SCENE --result FILE [--threads N] [--work DIR]\n"
      "                            [--steps N [--warmup W]] [--set KEY=VALUE]...\n"
      "  runs one case in this process and writes its figures to FILE\n",
      kWarmupSteps, kDefaultTimedSteps, FLOTSAM_ASSETS_DIR);
}

int badFlag(const std::string& message) {
  std::fprintf(stderr, "bench_performance: %s\n", message.c_str());
  printUsage(stderr);
  return 2;
}

bool parseInt(const std::string& text, int& value) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && ptr == text.data() + text.size();
}

bool parseDouble(const std::string& text, double& value) {
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size() && std::isfinite(value);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  ChildOptions child;
  bool one = false, stepsGiven = false;
  std::vector<std::string> childOnly;  // flags given that only --one takes
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      printUsage(stdout);
      return 0;
    }
    if (flag == "--reference") {
      o.reference = true;
      continue;
    }
    if (flag == "--scaling") {
      o.scaling = true;
      continue;
    }
    if (flag == "--coupling") {
      o.coupling = true;
      continue;
    }
    static const char* const kValued[] = {
        "--out",     "--threads", "--duration-scale", "--runs", "--max-particles",
        "--repeats", "--steps",   "--assets",         "--work", "--one",
        "--result",  "--set",     "--warmup"};
    if (std::find(std::begin(kValued), std::end(kValued), flag) == std::end(kValued))
      return badFlag(flag + ": unknown flag");
    if (i + 1 >= argc) return badFlag(flag + ": missing value");
    const std::string value = argv[++i];
    if (flag == "--out") {
      o.out = value;
    } else if (flag == "--threads") {
      if (!parseInt(value, o.threads) || o.threads < 1)
        return badFlag("--threads = " + value + ": must be an integer >= 1");
      child.threads = o.threads;
    } else if (flag == "--duration-scale") {
      if (!parseDouble(value, o.durationScale) || !(o.durationScale > 0))
        return badFlag("--duration-scale = " + value + ": must be a number > 0");
    } else if (flag == "--runs") {
      std::stringstream ss(value);
      std::string name;
      while (std::getline(ss, name, ',')) {
        if (!isReferenceRun(name))
          return badFlag("--runs: unknown run \"" + name +
                         "\": one of dfsph-0.025, dfsph-0.0125, wcsph-0.025, wcsph-0.0125");
        o.runs.push_back(name);
      }
      if (o.runs.empty()) return badFlag("--runs: empty list");
    } else if (flag == "--max-particles") {
      if (!parseDouble(value, o.maxParticles) || o.maxParticles < smallestScalingSize())
        return badFlag("--max-particles = " + value +
                       ": must be a number >= " + g(smallestScalingSize()) + ", the smallest size");
    } else if (flag == "--repeats") {
      if (!parseInt(value, o.repeats) || o.repeats < 1)
        return badFlag("--repeats = " + value + ": must be an integer >= 1");
    } else if (flag == "--steps") {
      if (!parseInt(value, o.steps) || o.steps < 1)
        return badFlag("--steps = " + value + ": must be an integer >= 1");
      child.steps = o.steps;
      stepsGiven = true;
    } else if (flag == "--assets") {
      o.assets = value;
    } else if (flag == "--work") {
      o.work = value;
      child.work = value;
    } else if (flag == "--one") {
      one = true;
      child.scene = value;
    } else if (flag == "--result") {
      childOnly.push_back(flag);
      child.result = value;
    } else if (flag == "--set") {
      childOnly.push_back(flag);
      child.overrides.push_back(value);
    } else if (flag == "--warmup") {
      childOnly.push_back(flag);
      if (!parseInt(value, child.warmup) || child.warmup < 0)
        return badFlag("--warmup = " + value + ": must be an integer >= 0");
    }
  }

  if (one) {
    if (child.result.empty()) return badFlag("--one needs --result FILE");
    if (!stepsGiven && child.work.empty())
      return badFlag("--one without --steps runs the scene and needs --work DIR");
    return runOne(child);
  }
  if (!childOnly.empty()) return badFlag(childOnly.front() + ": only with --one");
  if (!o.reference && !o.scaling && !o.coupling) o.reference = o.scaling = o.coupling = true;

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "bench_performance: --out %s: %s\n", o.out.c_str(), ec.message().c_str());
    return 1;
  }
  fs::path work = o.work;
  const bool temporary = work.empty();
  if (temporary) {
    std::string pattern = (fs::temp_directory_path() / "bench_performance.XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      std::fprintf(stderr, "bench_performance: cannot make a temporary folder: %s\n",
                   std::strerror(errno));
      return 1;
    }
    work = pattern;
  }
  int status = 0;
  // Each part's table is flushed before the next part's progress lines go to stderr.
  if (o.reference) status = std::max(status, partReference(o, work));
  std::fflush(stdout);
  if (o.scaling) status = std::max(status, partScaling(o, work));
  std::fflush(stdout);
  if (o.coupling) status = std::max(status, partCoupling(o, work));
  std::fflush(stdout);
  if (temporary) fs::remove_all(work, ec);
  std::printf("\nwrote %s\n", o.out.c_str());
  return status;
}
