// `flotsam sweep --collect DIR`: one row per configuration of what its run
// cost and how far its outputs are from its family's reference, the finest
// finished run of the same solver and kernel; a plot of error against cost
// with the Pareto front; a short summary.
//
// Differences are taken on the run's own frame times, the reference
// interpolated linearly between its frames (orientations by normalised
// linear interpolation of the quaternions): runs of different output_fps
// compare, and equal ones compare frame by frame with no interpolation.

#include "app/sweep/sweep.h"

#include "app/exit_codes.h"
#include "app/sweep/sweep_plot.h"
#include "app/sweep/sweep_runs.h"
#include "output/output_files.h"

#include "invariants.h"  // the core's FLOTSAM_ASSERT, from src/

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace flotsam::cli {

namespace {

std::string csvCell(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string num(std::optional<double> v) {
  if (!v || !std::isfinite(*v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", *v);
  return buf;
}

// Three significant digits, for the summary's reader.
std::string shortNum(std::optional<double> v) {
  if (!v || !std::isfinite(*v)) return "?";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", *v);
  return buf;
}

bool isFinished(const std::string& status) { return status == "ok" || status == "diverged"; }

// What a collection works from: the manifest, every configuration's run,
// the families with their references (the finest run of each that
// finished ok) and the known answers compared.
struct Collection {
  SweepManifest m;
  std::vector<RunData> runs;
  std::vector<std::string> families;  // in the order of their first configuration
  std::map<std::string, std::size_t> reference;
  std::vector<SweepExpect> expected;
  std::vector<SweepCurve> curves;
  std::optional<double> within;
  bool hasBodies = false;
};

// How the runs ended, for the summary.
struct Tally {
  std::size_t finished = 0, ok = 0, diverged = 0;
  std::vector<std::string> invalidRuns;
};

void findReferences(Collection& c) {
  for (std::size_t k = 0; k < c.m.configurations.size(); ++k) {
    const std::string& fam = c.m.configurations[k].family;
    if (std::find(c.families.begin(), c.families.end(), fam) == c.families.end())
      c.families.push_back(fam);
    if (c.runs[k].status != "ok") continue;
    const auto it = c.reference.find(fam);
    if (it == c.reference.end() ||
        c.m.configurations[k].coarseness < c.m.configurations[it->second].coarseness)
      c.reference[fam] = k;
  }
}

// The --expect and --expect-curve texts; false (printed) when one is bad.
bool parseAnswers(const std::vector<std::string>& expect, const std::vector<std::string>& curves,
                  Collection& c) {
  for (const std::string& e : expect) {
    Result<SweepExpect> parsed = parseSweepExpect(e);
    if (!parsed) {
      std::fprintf(stderr, "error: --expect %s: %s\n", e.c_str(), parsed.error().c_str());
      return false;
    }
    c.expected.push_back(std::move(*parsed));
  }
  for (const std::string& e : curves) {
    Result<SweepCurve> parsed = parseSweepCurve(e);
    if (!parsed) {
      std::fprintf(stderr, "error: --expect-curve %s: %s\n", e.c_str(), parsed.error().c_str());
      return false;
    }
    c.curves.push_back(std::move(*parsed));
  }
  return true;
}

// sweep.csv's header line.
std::string tableHeader(const Collection& c) {
  std::ostringstream csv;
  csv << "index,dir";
  for (const SweepVariation& v : c.m.variations) csv << "," << csvCell(v.key);
  csv << ",status,family,reference,wall_s_per_sim_s,wall_seconds,peak_rss_mb,steps,"
         "avg_iterations,avg_density_error,max_density_error,fluid_particles";
  csv << ",pos_rms_m,pos_max_m,rot_rms_deg,rot_max_deg,force_rms_n,torque_rms_nm,bounds_max_m,"
         "kinetic_energy_rms_j";
  for (const std::string& b : c.m.dynamicBodies)
    csv << "," << csvCell(b + ".pos_rms_m") << "," << csvCell(b + ".pos_max_m") << ","
        << csvCell(b + ".rot_rms_deg") << "," << csvCell(b + ".rot_max_deg") << ","
        << csvCell(b + ".force_rms_n");
  for (const SweepExpect& e : c.expected)
    csv << "," << csvCell("expect." + e.label) << "," << csvCell("expect." + e.label + "_err");
  for (const SweepCurve& curve : c.curves) {
    const std::string& label = curve.label;
    csv << "," << csvCell("curve." + label + "_err") << "," << csvCell("curve." + label + "_max")
        << "," << csvCell("curve." + label + "_points");
  }
  csv << "\n";
  return csv.str();
}

// Configuration k's differences from its family's reference, into its
// sweep.csv cells and its row.
void compareWithReference(const Collection& c, std::size_t k, std::size_t ref,
                          std::ostringstream& csv, Row& row) {
  const RunData& run = c.runs[k];
  const RunData& r = c.runs[ref];
  row.isReference = ref == k;
  Diff all;
  std::vector<Diff> perBody;
  for (const std::string& b : c.m.dynamicBodies) {
    const auto a = run.bodies.find(b), bb = r.bodies.find(b);
    perBody.push_back(a != run.bodies.end() && bb != r.bodies.end()
                          ? compareBody(a->second, bb->second)
                          : Diff{});
    all.add(perBody.back());
  }
  const auto [bounds, ke] = compareFluid(run.fluid, r.fluid);
  const bool bodies = c.hasBodies && all.samples > 0;
  const auto opt = [&](bool have, double v) {
    return have ? std::optional<double>(v) : std::nullopt;
  };
  csv << "," << num(opt(bodies, all.posRms())) << "," << num(opt(bodies, all.maxPos)) << ","
      << num(opt(bodies, all.rotRms())) << "," << num(opt(bodies, all.maxRot)) << ","
      << num(opt(bodies, all.forceRms())) << "," << num(opt(bodies, all.torqueRms())) << ","
      << num(bounds) << "," << num(ke);
  for (const Diff& d : perBody)
    csv << "," << num(opt(d.samples > 0, d.posRms())) << "," << num(opt(d.samples > 0, d.maxPos))
        << "," << num(opt(d.samples > 0, d.rotRms())) << "," << num(opt(d.samples > 0, d.maxRot))
        << "," << num(opt(d.samples > 0, d.forceRms()));
  if (bodies) {
    row.error["pos_max_m"] = all.maxPos;
    row.error["rot_max_deg"] = all.maxRot;
    row.error["force_rms_n"] = all.forceRms();
  }
  row.error["bounds_max_m"] = bounds;
  row.error["kinetic_energy_rms_j"] = ke;
}

// Configuration k's line of sweep.csv and its row.
Row tableRow(const Collection& c, std::size_t k, std::ostringstream& csv, Tally& tally) {
  const SweepConfiguration& conf = c.m.configurations[k];
  const RunData& run = c.runs[k];
  Row row;
  row.index = k;
  const auto ref = c.reference.find(conf.family);
  const bool done = isFinished(run.status);
  tally.finished += done;
  tally.ok += run.status == "ok";
  tally.diverged += run.status == "diverged";
  if (run.status == "invalid") tally.invalidRuns.push_back(conf.dir);
  csv << k << "," << csvCell(conf.dir);
  for (const std::string& v : conf.values) csv << "," << csvCell(v);
  csv << "," << run.status << "," << csvCell(conf.family) << ","
      << (ref == c.reference.end() ? "" : csvCell(c.m.configurations[ref->second].dir));
  if (done && run.wallSeconds && run.simulatedSeconds && *run.simulatedSeconds > 0)
    row.cost = *run.wallSeconds / *run.simulatedSeconds;
  csv << "," << num(row.cost) << "," << num(run.wallSeconds) << ","
      << num(run.peakRssKb ? std::optional<double>(*run.peakRssKb / 1024) : std::nullopt) << ","
      << num(run.steps) << "," << num(run.avgIterations) << "," << num(run.avgDensityError) << ","
      << num(run.maxDensityError) << "," << num(run.fluidParticles);
  if (run.avgDensityError) row.error["avg_density_error"] = *run.avgDensityError;
  if (done && ref != c.reference.end()) {
    compareWithReference(c, k, ref->second, csv, row);
  } else {
    csv << ",,,,,,,,";
    for (std::size_t b = 0; b < c.m.dynamicBodies.size(); ++b) csv << ",,,,,";
  }
  for (const SweepExpect& e : c.expected) {
    const auto it = run.series.find(e.name + "." + e.column);
    const std::optional<double> v =
        done && it != run.series.end() ? expectedMeasure(it->second, e) : std::nullopt;
    const std::optional<double> err = v ? std::optional<double>(std::abs(*v - e.value)) : v;
    csv << "," << num(v) << "," << num(err);
    if (err) row.error["expect." + e.label + "_err"] = *err;
  }
  for (const SweepCurve& curve : c.curves) {
    const auto it = run.series.find(curve.label);
    const CurveDiff d =
        done && it != run.series.end() ? compareCurve(it->second, curve) : CurveDiff{};
    const bool have = d.points > 0;
    csv << "," << num(have ? std::optional<double>(d.mean) : std::nullopt) << ","
        << num(have ? std::optional<double>(d.max) : std::nullopt) << ","
        << (done ? std::to_string(d.points) : "");
    if (have) row.error["curve." + curve.label + "_err"] = d.mean;
  }
  csv << "\n";
  return row;
}

// The panels of sweep.png: the bodies' differences (when there are
// bodies), the fluid's, the density error and each known answer.
std::vector<Panel> plotPanels(const Collection& c) {
  std::vector<Panel> panels;
  if (c.hasBodies) {
    panels.push_back({"pos_max_m", "body position, largest difference (m)"});
    panels.push_back({"rot_max_deg", "body orientation, largest difference (deg)"});
    panels.push_back({"force_rms_n", "load on the bodies, RMS difference (N)"});
  }
  panels.push_back({"bounds_max_m", "fluid bounds, largest difference (m)"});
  panels.push_back({"kinetic_energy_rms_j", "fluid kinetic energy, RMS difference (J)"});
  panels.push_back({"avg_density_error", "average density error (fraction of rho0)"});
  for (const SweepExpect& e : c.expected)
    panels.push_back({"expect." + e.label + "_err",
                      "|" + e.label + (e.window ? " (mean)" : "") + " - " + num(e.value) + "|"});
  for (const SweepCurve& curve : c.curves)
    panels.push_back({"curve." + curve.label + "_err",
                      curve.label + ": mean |run - " + curve.file.filename().string() + "|"});
  return panels;
}

// sweep.txt: what finished, each family's reference, and with --within
// the cheapest run close enough to its reference.
std::string summaryText(const Collection& c, const std::vector<Row>& rows, const Tally& tally,
                        bool plotted, const std::string& note, const std::filesystem::path& dir) {
  const SweepManifest& m = c.m;
  const std::size_t n = m.configurations.size();
  std::ostringstream text;
  text << "sweep of " << m.scene.string() << ": " << n << " configurations, " << tally.finished
       << " finished (" << tally.ok << " ok, " << tally.diverged << " diverged), "
       << (n - tally.finished) << " not\n";
  for (const std::string& d : tally.invalidRuns)
    text << "  invalid: " << d
         << ": its summary says finished but a CSV row holds NaN, inf or a non-number\n";
  for (const std::string& fam : c.families) {
    const auto ref = c.reference.find(fam);
    text << "  reference of " << fam << ": "
         << (ref == c.reference.end()
                 ? std::string("none (no run of it finished ok)")
                 : m.configurations[ref->second].dir + ", cost " +
                       shortNum(rows[ref->second].cost) + " wall s per simulated s")
         << "\n";
  }
  const std::string measure = c.hasBodies ? "pos_max_m" : "bounds_max_m";
  if (c.within) {
    const Row* best = nullptr;
    for (const Row& r : rows) {
      const auto e = r.error.find(measure);
      if (!r.cost || e == r.error.end() || e->second > *c.within || c.runs[r.index].status != "ok")
        continue;
      if (!best || *r.cost < *best->cost) best = &r;
    }
    if (best)
      text << "  cheapest within " << num(*c.within) << " m of its reference (" << measure
           << "): " << m.configurations[best->index].dir << ", cost " << shortNum(best->cost)
           << " wall s per simulated s, " << measure << " " << shortNum(best->error.at(measure))
           << (best->isReference ? " (a family's reference)" : "") << "\n";
    else
      text << "  no finished run is within " << num(*c.within) << " m (" << measure << ")\n";
  }
  text << (plotted ? "  wrote sweep.csv, sweep.png" : "  wrote sweep.csv; " + note) << " in "
       << dir.string() << "\n";
  return text.str();
}

}  // namespace

int collectSweep(const std::filesystem::path& dir, const std::vector<std::string>& expectArg,
                 const std::vector<std::string>& curvesArg, std::optional<double> withinArg,
                 bool quiet) {
  Result<SweepManifest> read = readManifest(dir);
  if (!read) {
    std::fprintf(stderr, "error: %s\n", read.error().c_str());
    return kExitBadInput;
  }
  Collection c;
  c.m = std::move(*read);
  const std::vector<std::string>& expect = expectArg.empty() ? c.m.expect : expectArg;
  const std::vector<std::string>& curveTexts = curvesArg.empty() ? c.m.expectCurves : curvesArg;
  c.within = withinArg ? withinArg : c.m.within;
  c.hasBodies = !c.m.dynamicBodies.empty();
  c.runs.reserve(c.m.configurations.size());
  for (const SweepConfiguration& conf : c.m.configurations)
    c.runs.push_back(readRun(dir / conf.dir));
  findReferences(c);
  if (!parseAnswers(expect, curveTexts, c)) return kExitBadInput;

  std::ostringstream csv;
  csv << tableHeader(c);
  std::vector<Row> rows;
  Tally tally;
  for (std::size_t k = 0; k < c.m.configurations.size(); ++k)
    rows.push_back(tableRow(c, k, csv, tally));
  FLOTSAM_ASSERT(rows.size() == c.runs.size(), "one row per configuration");
  if (const Result<void> written = writeFileAtomically(dir / "sweep.csv", csv.str()); !written) {
    std::fprintf(stderr, "error: %s\n", written.error().c_str());
    return kExitFailure;
  }

  std::string note;
  const bool plotted = plot(dir, plotPanels(c), rows, c.families, c.m, note);
  const std::string text = summaryText(c, rows, tally, plotted, note, dir);
  if (const Result<void> written = writeFileAtomically(dir / "sweep.txt", text); !written) {
    std::fprintf(stderr, "error: %s\n", written.error().c_str());
    return kExitFailure;
  }
  if (!quiet) std::fputs(text.c_str(), stdout);
  return kExitOk;
}

}  // namespace flotsam::cli
