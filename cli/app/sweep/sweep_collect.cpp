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

#include "app/sweep/sweep_process.h"
#include "output/output_files.h"

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

namespace flotsam::cli {

namespace {

// A run's frame time counts as inside the reference's time range up to this
// much past its last frame (s): the CSV's times are printed rounded.
constexpr double kTimeSlack = 1e-9;

struct BodyTrack {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p, force, torque;
  std::vector<Eigen::Quaterniond> q;
};

struct FluidTrack {
  std::vector<double> t, kineticEnergy;
  std::vector<Eigen::Matrix<double, 6, 1>> bounds;
};

// One column of one body (or the fluid) over time.
struct Series {
  std::vector<double> t, v;
};

// What one configuration's folder holds.
struct RunData {
  std::string status = "missing";
  std::optional<double> wallSeconds, simulatedSeconds, steps, avgIterations, avgDensityError,
      maxDensityError, fluidParticles, peakRssKb;
  std::map<std::string, BodyTrack> bodies;
  FluidTrack fluid;
  // Every numeric column over time, for --expect and --expect-curve:
  // "NAME.COLUMN" → frame times and values.
  std::map<std::string, Series> series;
};

// Differences from the reference.
struct Diff {
  double sumPos2 = 0, maxPos = 0, sumRot2 = 0, maxRot = 0, sumForce2 = 0, sumTorque2 = 0;
  std::size_t samples = 0;
  [[nodiscard]] double posRms() const { return samples ? std::sqrt(sumPos2 / samples) : 0; }
  [[nodiscard]] double rotRms() const { return samples ? std::sqrt(sumRot2 / samples) : 0; }
  [[nodiscard]] double forceRms() const { return samples ? std::sqrt(sumForce2 / samples) : 0; }
  [[nodiscard]] double torqueRms() const { return samples ? std::sqrt(sumTorque2 / samples) : 0; }
  void add(const Diff& o) {
    sumPos2 += o.sumPos2;
    sumRot2 += o.sumRot2;
    sumForce2 += o.sumForce2;
    sumTorque2 += o.sumTorque2;
    maxPos = std::max(maxPos, o.maxPos);
    maxRot = std::max(maxRot, o.maxRot);
    samples += o.samples;
  }
};

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string::npos ? comma : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::optional<double> toNumber(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// Rows of a CSV file as column name → text, the header first.
bool readCsv(const std::filesystem::path& path, std::vector<std::string>& header,
             std::vector<std::vector<std::string>>& rows) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  if (!std::getline(in, line)) return false;
  header = splitCsv(line);
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(splitCsv(line));
  return true;
}

std::optional<double> jsonNumber(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

// Whether every row has the header's cells, each a finite number but `name`'s.
bool allCellsFinite(const std::vector<std::string>& header,
                    const std::vector<std::vector<std::string>>& rows) {
  for (const std::vector<std::string>& row : rows) {
    if (row.size() != header.size()) return false;
    for (std::size_t i = 0; i < row.size(); ++i)
      if (header[i] != "name" && !toNumber(row[i])) return false;
  }
  return true;
}

RunData readRun(const std::filesystem::path& runDir) {
  RunData run;
  if (std::ifstream in(runDir / "resources.json"); in) {
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_object()) {
      run.peakRssKb = jsonNumber(j, "peak_rss_kb");
      const std::optional<double> code = jsonNumber(j, "exit_code");
      if (code && !isFinishedExit(*code)) run.status = "failed";
    }
  }
  if (std::ifstream in(runDir / "summary.json"); in) {
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_object() && j.contains("status") && j["status"].is_string()) {
      run.status = j["status"].get<std::string>();
      run.wallSeconds = jsonNumber(j, "wall_seconds");
      run.simulatedSeconds = jsonNumber(j, "simulated_seconds");
      run.steps = jsonNumber(j, "steps");
      run.avgIterations = jsonNumber(j, "avg_solver_iterations");
      run.avgDensityError = jsonNumber(j, "avg_density_error");
      run.maxDensityError = jsonNumber(j, "max_density_error");
      run.fluidParticles = jsonNumber(j, "fluid_particles");
    }
  }
  if (run.status != "ok" && run.status != "diverged") return run;

  // A cell that is not a finite number (nan, inf, a cut row) breaks the
  // contract's "no row holds NaN or inf": the run's outputs are not a result.
  bool invalid = false;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  if (readCsv(runDir / "bodies.csv", header, rows)) {
    invalid = invalid || !allCellsFinite(header, rows);
    std::map<std::string, std::size_t> col;
    for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
    const auto at = [&](const std::vector<std::string>& row, const char* name) {
      const auto it = col.find(name);
      return it == col.end() || it->second >= row.size() ? std::optional<double>()
                                                         : toNumber(row[it->second]);
    };
    const auto vec = [&](const std::vector<std::string>& row, const char* a, const char* b,
                         const char* c) {
      return Eigen::Vector3d(at(row, a).value_or(0), at(row, b).value_or(0),
                             at(row, c).value_or(0));
    };
    for (const std::vector<std::string>& row : rows) {
      if (!col.contains("name") || col["name"] >= row.size()) continue;
      const std::optional<double> t = at(row, "time");
      if (!t) continue;
      const std::string& name = row[col["name"]];
      BodyTrack& b = run.bodies[name];
      b.t.push_back(*t);
      b.p.push_back(vec(row, "x", "y", "z"));
      b.q.emplace_back(at(row, "qw").value_or(1), at(row, "qx").value_or(0),
                       at(row, "qy").value_or(0), at(row, "qz").value_or(0));
      b.force.push_back(vec(row, "fx", "fy", "fz"));
      b.torque.push_back(vec(row, "tx", "ty", "tz"));
      for (std::size_t i = 0; i < header.size() && i < row.size(); ++i)
        if (const auto v = toNumber(row[i])) {
          Series& s = run.series[name + "." + header[i]];
          s.t.push_back(*t);
          s.v.push_back(*v);
        }
    }
  }
  header.clear();
  rows.clear();
  if (readCsv(runDir / "fluid.csv", header, rows)) {
    invalid = invalid || !allCellsFinite(header, rows);
    std::map<std::string, std::size_t> col;
    for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
    const auto at = [&](const std::vector<std::string>& row, const char* name) {
      const auto it = col.find(name);
      return it == col.end() || it->second >= row.size() ? 0.0
                                                         : toNumber(row[it->second]).value_or(0);
    };
    for (const std::vector<std::string>& row : rows) {
      run.fluid.t.push_back(at(row, "time"));
      run.fluid.kineticEnergy.push_back(at(row, "kinetic_energy"));
      Eigen::Matrix<double, 6, 1> b;
      b << at(row, "min_x"), at(row, "min_y"), at(row, "min_z"), at(row, "max_x"), at(row, "max_y"),
          at(row, "max_z");
      run.fluid.bounds.push_back(b);
      const std::optional<double> t = col.contains("time") && col["time"] < row.size()
                                          ? toNumber(row[col["time"]])
                                          : std::nullopt;
      if (!t) continue;
      const double time = *t;
      for (std::size_t i = 0; i < header.size() && i < row.size(); ++i)
        if (const auto v = toNumber(row[i])) {
          Series& s = run.series["fluid." + header[i]];
          s.t.push_back(time);
          s.v.push_back(*v);
        }
    }
  }
  if (invalid) run.status = "invalid";
  return run;
}

// Where t falls in the sorted `times`: segment i and weight w (value =
// (1−w)·v[i] + w·v[i+1]); nullopt outside [front, back].
std::optional<std::pair<std::size_t, double>> locate(const std::vector<double>& times, double t) {
  if (times.empty() || t < times.front() - kTimeSlack || t > times.back() + kTimeSlack)
    return std::nullopt;
  if (times.size() == 1) return std::make_pair(std::size_t(0), 0.0);
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  std::size_t i = it == times.begin() ? 0 : std::size_t(it - times.begin()) - 1;
  i = std::min(i, times.size() - 2);
  const double span = times[i + 1] - times[i];
  const double w = span > 0 ? std::clamp((t - times[i]) / span, 0.0, 1.0) : 0.0;
  return std::make_pair(i, w);
}

Diff compareBody(const BodyTrack& run, const BodyTrack& ref) {
  Diff d;
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    const auto where = locate(ref.t, run.t[k]);
    if (!where) continue;
    const auto [i, w] = *where;
    const std::size_t j = std::min(i + 1, ref.t.size() - 1);
    const Eigen::Vector3d p = (1 - w) * ref.p[i] + w * ref.p[j];
    const Eigen::Vector3d f = (1 - w) * ref.force[i] + w * ref.force[j];
    const Eigen::Vector3d tq = (1 - w) * ref.torque[i] + w * ref.torque[j];
    Eigen::Quaterniond qa = ref.q[i], qb = ref.q[j];
    if (qa.dot(qb) < 0) qb.coeffs() = -qb.coeffs();
    Eigen::Quaterniond q;
    q.coeffs() = (1 - w) * qa.coeffs() + w * qb.coeffs();
    q.normalize();
    Eigen::Quaterniond qr = run.q[k];
    qr.normalize();
    // The angle of the rotation taking one orientation to the other, by
    // atan2: acos of a dot product near 1 loses half the digits.
    const Eigen::Quaterniond rel = q.conjugate() * qr;
    const double angleDeg =
        2 * std::atan2(rel.vec().norm(), std::abs(rel.w())) * 180 / std::numbers::pi;
    const double dp = (run.p[k] - p).norm();
    d.sumPos2 += dp * dp;
    d.maxPos = std::max(d.maxPos, dp);
    d.sumRot2 += angleDeg * angleDeg;
    d.maxRot = std::max(d.maxRot, angleDeg);
    d.sumForce2 += (run.force[k] - f).squaredNorm();
    d.sumTorque2 += (run.torque[k] - tq).squaredNorm();
    ++d.samples;
  }
  return d;
}

// Largest difference of the fluid's bounds (m) and RMS of its kinetic energy's (J).
std::pair<double, double> compareFluid(const FluidTrack& run, const FluidTrack& ref) {
  double maxBounds = 0, sumKe2 = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < run.t.size(); ++k) {
    const auto where = locate(ref.t, run.t[k]);
    if (!where) continue;
    const auto [i, w] = *where;
    const std::size_t j = std::min(i + 1, ref.t.size() - 1);
    const Eigen::Matrix<double, 6, 1> b = (1 - w) * ref.bounds[i] + w * ref.bounds[j];
    const double ke = (1 - w) * ref.kineticEnergy[i] + w * ref.kineticEnergy[j];
    maxBounds = std::max(maxBounds, (run.bounds[k] - b).cwiseAbs().maxCoeff());
    sumKe2 += (run.kineticEnergy[k] - ke) * (run.kineticEnergy[k] - ke);
    ++n;
  }
  return {maxBounds, n ? std::sqrt(sumKe2 / n) : 0.0};
}

// The value an --expect compares: the last frame's, or the mean over the
// frames in its window; nullopt when the run has no such frame.
std::optional<double> expectedMeasure(const Series& s, const SweepExpect& e) {
  if (s.v.empty()) return std::nullopt;
  if (!e.window) return s.v.back();
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < s.t.size(); ++k)
    if (s.t[k] >= e.window->first - kTimeSlack && s.t[k] <= e.window->second + kTimeSlack) {
      sum += s.v[k];
      ++n;
    }
  return n ? std::optional<double>(sum / double(n)) : std::nullopt;
}

// Against a known curve: the mean and largest |run − curve| over the
// curve's points inside the run's time range, the run interpolated
// linearly between its frames, and how many points that was.
struct CurveDiff {
  double mean = 0, max = 0;
  std::size_t points = 0;
};

CurveDiff compareCurve(const Series& s, const SweepCurve& c) {
  CurveDiff d;
  double sum = 0;
  for (std::size_t i = 0; i < c.time.size(); ++i) {
    const auto where = locate(s.t, c.time[i]);
    if (!where) continue;
    const auto [k, w] = *where;
    const std::size_t j = std::min(k + 1, s.t.size() - 1);
    const double diff = std::abs((1 - w) * s.v[k] + w * s.v[j] - c.value[i]);
    sum += diff;
    d.max = std::max(d.max, diff);
    ++d.points;
  }
  d.mean = d.points ? sum / double(d.points) : 0;
  return d;
}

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

// One row of the table, as numbers where the plot and the summary need them.
struct Row {
  std::size_t index = 0;
  std::optional<double> cost;  // wall s per simulated s
  std::map<std::string, double> error;
  bool isReference = false;
};

// A panel of the plot: the column plotted against cost.
struct Panel {
  std::string column, title;
};

std::string findInPath(const char* name) {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::stringstream dirs(path);
  std::string d;
  while (std::getline(dirs, d, ':')) {
    const std::filesystem::path p = std::filesystem::path(d.empty() ? "." : d) / name;
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return {};
}

// sweep.png through gnuplot; false (and why, in `note`) when it was not made.
bool plot(const std::filesystem::path& dir, const std::vector<Panel>& panels,
          const std::vector<Row>& rows, const std::vector<std::string>& families,
          const SweepManifest& m, std::string& note) {
  const std::string gnuplot = findInPath("gnuplot");
  if (gnuplot.empty()) {
    note = "gnuplot not found (Debian: apt-get install -y gnuplot-nox): no sweep.png";
    return false;
  }
  std::vector<const Panel*> shown;
  std::ostringstream data;
  for (const Panel& panel : panels) {
    std::vector<std::pair<double, const Row*>> points;
    for (const Row& r : rows) {
      const auto e = r.error.find(panel.column);
      // The references (zero against themselves) cannot sit on a log scale.
      if (r.cost && *r.cost > 0 && e != r.error.end() && e->second > 0)
        points.emplace_back(*r.cost, &r);
    }
    if (points.empty()) continue;
    shown.push_back(&panel);
    std::sort(points.begin(), points.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [cost, r] : points) {
      const std::string& fam = m.configurations[r->index].family;
      const auto f = std::find(families.begin(), families.end(), fam) - families.begin();
      data << cost << " " << r->error.at(panel.column) << " " << f << "\n";
    }
    data << "\n\n";
    // The Pareto front: each point cheaper than every point with a smaller error.
    double best = INFINITY;
    for (const auto& [cost, r] : points) {
      const double e = r->error.at(panel.column);
      if (e < best) {
        data << cost << " " << e << "\n";
        best = e;
      }
    }
    data << "\n\n";
  }
  if (shown.empty()) {
    note = "no finished run besides the references: no sweep.png";
    return false;
  }
  std::string error;
  if (!writeFileAtomically(dir / "sweep_plot.dat", data.str(), error)) {
    note = error;
    return false;
  }
  const std::size_t cols = std::min<std::size_t>(3, shown.size());
  const std::size_t rowsCount = (shown.size() + cols - 1) / cols;
  std::ostringstream gp;
  gp << "set terminal pngcairo size " << 460 * cols << "," << 400 * rowsCount
     << " font \",9\" noenhanced\n"
     << "set output \"" << (dir / "sweep.png.tmp").string() << "\"\n"
     << "set multiplot layout " << rowsCount << "," << cols << " title \""
     << m.scene.filename().string() << ": difference from each family's finest run against cost\"\n"
     << "set logscale xy\nset grid\nset key top right\n"
     << "set xlabel \"wall seconds per simulated second\"\n";
  static const char* const kColours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e"};
  for (std::size_t i = 0; i < shown.size(); ++i) {
    gp << "set title \"" << shown[i]->title << "\"\nset ylabel \"" << shown[i]->column << "\"\n"
       << "plot ";
    for (std::size_t f = 0; f < families.size(); ++f)
      gp << "\"" << (dir / "sweep_plot.dat").string() << "\" index " << 2 * i
         << " using 1:($3==" << f << "?$2:1/0) with points pt 7 ps 1.2 lc rgb \"" << kColours[f % 5]
         << "\" title \"" << families[f] << "\", ";
    gp << "\"" << (dir / "sweep_plot.dat").string() << "\" index " << 2 * i + 1
       << " using 1:2 with linespoints lw 2 pt 6 ps 2 lc rgb \"black\" title \"Pareto front\"\n";
  }
  gp << "unset multiplot\n";
  if (!writeFileAtomically(dir / "sweep.gp", gp.str(), error)) {
    note = error;
    return false;
  }
  const std::string script = (dir / "sweep.gp").string(), log = (dir / "gnuplot.log").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
    }
    ::execl(gnuplot.c_str(), gnuplot.c_str(), script.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  if (pid < 0 || ::waitpid(pid, &status, 0) != pid || !WIFEXITED(status) ||
      WEXITSTATUS(status) != 0) {
    note = "gnuplot failed (see " + log + "): no sweep.png";
    return false;
  }
  std::error_code ec;
  std::filesystem::rename(dir / "sweep.png.tmp", dir / "sweep.png", ec);
  if (ec) {
    note = "sweep.png: " + ec.message();
    return false;
  }
  return true;
}

}  // namespace

int collectSweep(const std::filesystem::path& dir, const std::vector<std::string>& expectArg,
                 const std::vector<std::string>& curvesArg, std::optional<double> withinArg,
                 bool quiet) {
  std::string error;
  const std::optional<SweepManifest> read = readManifest(dir, error);
  if (!read) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return kExitBadInput;
  }
  const SweepManifest& m = *read;
  const std::vector<std::string>& expect = expectArg.empty() ? m.expect : expectArg;
  const std::vector<std::string>& curveTexts = curvesArg.empty() ? m.expectCurves : curvesArg;
  const std::optional<double> within = withinArg ? withinArg : m.within;
  const std::size_t n = m.configurations.size();

  std::vector<RunData> runs;
  runs.reserve(n);
  for (const SweepConfiguration& c : m.configurations) runs.push_back(readRun(dir / c.dir));

  // The reference of each family: its finest finished-ok run.
  std::vector<std::string> families;
  std::map<std::string, std::size_t> reference;
  for (std::size_t k = 0; k < n; ++k) {
    const std::string& fam = m.configurations[k].family;
    if (std::find(families.begin(), families.end(), fam) == families.end()) families.push_back(fam);
    if (runs[k].status != "ok") continue;
    const auto it = reference.find(fam);
    if (it == reference.end() ||
        m.configurations[k].coarseness < m.configurations[it->second].coarseness)
      reference[fam] = k;
  }

  const bool hasBodies = !m.dynamicBodies.empty();
  std::ostringstream csv;
  csv << "index,dir";
  for (const SweepVariation& v : m.variations) csv << "," << csvCell(v.key);
  csv << ",status,family,reference,wall_s_per_sim_s,wall_seconds,peak_rss_mb,steps,"
         "avg_iterations,avg_density_error,max_density_error,fluid_particles";
  csv << ",pos_rms_m,pos_max_m,rot_rms_deg,rot_max_deg,force_rms_n,torque_rms_nm,bounds_max_m,"
         "kinetic_energy_rms_j";
  for (const std::string& b : m.dynamicBodies)
    csv << "," << csvCell(b + ".pos_rms_m") << "," << csvCell(b + ".pos_max_m") << ","
        << csvCell(b + ".rot_rms_deg") << "," << csvCell(b + ".rot_max_deg") << ","
        << csvCell(b + ".force_rms_n");
  std::vector<SweepExpect> expected;
  for (const std::string& e : expect) {
    std::string problem;
    std::optional<SweepExpect> parsed = parseSweepExpect(e, problem);
    if (!parsed) {
      std::fprintf(stderr, "error: --expect %s: %s\n", e.c_str(), problem.c_str());
      return kExitBadInput;
    }
    expected.push_back(std::move(*parsed));
    csv << "," << csvCell("expect." + expected.back().label) << ","
        << csvCell("expect." + expected.back().label + "_err");
  }
  std::vector<SweepCurve> curves;
  for (const std::string& e : curveTexts) {
    std::string problem;
    std::optional<SweepCurve> parsed = parseSweepCurve(e, problem);
    if (!parsed) {
      std::fprintf(stderr, "error: --expect-curve %s: %s\n", e.c_str(), problem.c_str());
      return kExitBadInput;
    }
    curves.push_back(std::move(*parsed));
    const std::string& label = curves.back().label;
    csv << "," << csvCell("curve." + label + "_err") << "," << csvCell("curve." + label + "_max")
        << "," << csvCell("curve." + label + "_points");
  }
  csv << "\n";

  std::vector<Row> rows;
  std::size_t finished = 0, ok = 0, diverged = 0;
  std::vector<std::string> invalidRuns;
  for (std::size_t k = 0; k < n; ++k) {
    const SweepConfiguration& c = m.configurations[k];
    const RunData& run = runs[k];
    Row row;
    row.index = k;
    const auto ref = reference.find(c.family);
    const bool done = isFinished(run.status);
    finished += done;
    ok += run.status == "ok";
    diverged += run.status == "diverged";
    if (run.status == "invalid") invalidRuns.push_back(c.dir);
    csv << k << "," << csvCell(c.dir);
    for (const std::string& v : c.values) csv << "," << csvCell(v);
    csv << "," << run.status << "," << csvCell(c.family) << ","
        << (ref == reference.end() ? "" : csvCell(m.configurations[ref->second].dir));
    if (done && run.wallSeconds && run.simulatedSeconds && *run.simulatedSeconds > 0)
      row.cost = *run.wallSeconds / *run.simulatedSeconds;
    csv << "," << num(row.cost) << "," << num(run.wallSeconds) << ","
        << num(run.peakRssKb ? std::optional<double>(*run.peakRssKb / 1024) : std::nullopt) << ","
        << num(run.steps) << "," << num(run.avgIterations) << "," << num(run.avgDensityError) << ","
        << num(run.maxDensityError) << "," << num(run.fluidParticles);
    if (run.avgDensityError) row.error["avg_density_error"] = *run.avgDensityError;
    if (done && ref != reference.end()) {
      const RunData& r = runs[ref->second];
      row.isReference = ref->second == k;
      Diff all;
      std::vector<Diff> perBody;
      for (const std::string& b : m.dynamicBodies) {
        const auto a = run.bodies.find(b), bb = r.bodies.find(b);
        perBody.push_back(a != run.bodies.end() && bb != r.bodies.end()
                              ? compareBody(a->second, bb->second)
                              : Diff{});
        all.add(perBody.back());
      }
      const auto [bounds, ke] = compareFluid(run.fluid, r.fluid);
      const bool bodies = hasBodies && all.samples > 0;
      const auto opt = [&](bool have, double v) {
        return have ? std::optional<double>(v) : std::nullopt;
      };
      csv << "," << num(opt(bodies, all.posRms())) << "," << num(opt(bodies, all.maxPos)) << ","
          << num(opt(bodies, all.rotRms())) << "," << num(opt(bodies, all.maxRot)) << ","
          << num(opt(bodies, all.forceRms())) << "," << num(opt(bodies, all.torqueRms())) << ","
          << num(bounds) << "," << num(ke);
      for (const Diff& d : perBody)
        csv << "," << num(opt(d.samples > 0, d.posRms())) << ","
            << num(opt(d.samples > 0, d.maxPos)) << "," << num(opt(d.samples > 0, d.rotRms()))
            << "," << num(opt(d.samples > 0, d.maxRot)) << ","
            << num(opt(d.samples > 0, d.forceRms()));
      if (bodies) {
        row.error["pos_max_m"] = all.maxPos;
        row.error["rot_max_deg"] = all.maxRot;
        row.error["force_rms_n"] = all.forceRms();
      }
      row.error["bounds_max_m"] = bounds;
      row.error["kinetic_energy_rms_j"] = ke;
    } else {
      csv << ",,,,,,,,";
      for (std::size_t b = 0; b < m.dynamicBodies.size(); ++b) csv << ",,,,,";
    }
    for (const SweepExpect& e : expected) {
      const auto it = run.series.find(e.name + "." + e.column);
      const std::optional<double> v =
          done && it != run.series.end() ? expectedMeasure(it->second, e) : std::nullopt;
      const std::optional<double> err = v ? std::optional<double>(std::abs(*v - e.value)) : v;
      csv << "," << num(v) << "," << num(err);
      if (err) row.error["expect." + e.label + "_err"] = *err;
    }
    for (const SweepCurve& c : curves) {
      const auto it = run.series.find(c.label);
      const CurveDiff d =
          done && it != run.series.end() ? compareCurve(it->second, c) : CurveDiff{};
      const bool have = d.points > 0;
      csv << "," << num(have ? std::optional<double>(d.mean) : std::nullopt) << ","
          << num(have ? std::optional<double>(d.max) : std::nullopt) << ","
          << (done ? std::to_string(d.points) : "");
      if (have) row.error["curve." + c.label + "_err"] = d.mean;
    }
    csv << "\n";
    rows.push_back(std::move(row));
  }
  if (!writeFileAtomically(dir / "sweep.csv", csv.str(), error)) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return kExitFailure;
  }

  std::vector<Panel> panels;
  if (hasBodies) {
    panels.push_back({"pos_max_m", "body position, largest difference (m)"});
    panels.push_back({"rot_max_deg", "body orientation, largest difference (deg)"});
    panels.push_back({"force_rms_n", "load on the bodies, RMS difference (N)"});
  }
  panels.push_back({"bounds_max_m", "fluid bounds, largest difference (m)"});
  panels.push_back({"kinetic_energy_rms_j", "fluid kinetic energy, RMS difference (J)"});
  panels.push_back({"avg_density_error", "average density error (fraction of rho0)"});
  for (const SweepExpect& e : expected)
    panels.push_back({"expect." + e.label + "_err",
                      "|" + e.label + (e.window ? " (mean)" : "") + " - " + num(e.value) + "|"});
  for (const SweepCurve& c : curves)
    panels.push_back({"curve." + c.label + "_err",
                      c.label + ": mean |run - " + c.file.filename().string() + "|"});
  std::string note;
  const bool plotted = plot(dir, panels, rows, families, m, note);

  // The summary.
  std::ostringstream text;
  text << "sweep of " << m.scene.string() << ": " << n << " configurations, " << finished
       << " finished (" << ok << " ok, " << diverged << " diverged), " << (n - finished)
       << " not\n";
  for (const std::string& d : invalidRuns)
    text << "  invalid: " << d
         << ": its summary says finished but a CSV row holds NaN, inf or a non-number\n";
  for (const std::string& fam : families) {
    const auto ref = reference.find(fam);
    text << "  reference of " << fam << ": "
         << (ref == reference.end()
                 ? std::string("none (no run of it finished ok)")
                 : m.configurations[ref->second].dir + ", cost " +
                       shortNum(rows[ref->second].cost) + " wall s per simulated s")
         << "\n";
  }
  const std::string measure = hasBodies ? "pos_max_m" : "bounds_max_m";
  if (within) {
    const Row* best = nullptr;
    for (const Row& r : rows) {
      const auto e = r.error.find(measure);
      if (!r.cost || e == r.error.end() || e->second > *within || runs[r.index].status != "ok")
        continue;
      if (!best || *r.cost < *best->cost) best = &r;
    }
    if (best)
      text << "  cheapest within " << num(*within) << " m of its reference (" << measure
           << "): " << m.configurations[best->index].dir << ", cost " << shortNum(best->cost)
           << " wall s per simulated s, " << measure << " " << shortNum(best->error.at(measure))
           << (best->isReference ? " (a family's reference)" : "") << "\n";
    else
      text << "  no finished run is within " << num(*within) << " m (" << measure << ")\n";
  }
  text << (plotted ? "  wrote sweep.csv, sweep.png" : "  wrote sweep.csv; " + note) << " in "
       << dir.string() << "\n";
  if (!writeFileAtomically(dir / "sweep.txt", text.str(), error)) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return kExitFailure;
  }
  if (!quiet) std::fputs(text.str().c_str(), stdout);
  return kExitOk;
}

}  // namespace flotsam::cli
