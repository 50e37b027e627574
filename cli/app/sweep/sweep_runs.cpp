// A sweep's runs read back, and compared (see sweep_collect.cpp's head for
// how differences are taken).
#include "app/sweep/sweep_runs.h"

#include "app/exit_codes.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

namespace flotsam::cli {

namespace {

// A run's frame time counts as inside the reference's time range up to this
// much past its last frame (s): the CSV's times are printed rounded.
constexpr double kTimeSlack = 1e-9;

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

}  // namespace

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

}  // namespace flotsam::cli
