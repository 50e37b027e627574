// `flotsam sweep`'s command line: the options, and the values of --vary,
// --expect and --expect-curve.
#include "app/sweep/sweep_args.h"

#include "app/options.h"
#include "scene/json_reader.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <string_view>

namespace flotsam::cli {

std::filesystem::path absolutePath(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::path a = std::filesystem::absolute(p, ec);
  return ec ? p : a.lexically_normal();
}

const char* sweepUsage() {
  return "usage:\n"
         "  flotsam sweep SCENE.json --vary KEY=V1,V2,... [--vary ...] [--set KEY=VALUE]...\n"
         "        --out DIR [--jobs N]\n"
         "        [--threads N] [--expect NAME.COLUMN[@T0:T1]=VALUE]...\n"
         "        [--expect-curve NAME.COLUMN=FILE]... [--within TOL] [--quiet]\n"
         "        [--emit-jobs FILE] [--emit-slurm FILE]\n"
         "  flotsam sweep --collect DIR [--expect ...]... [--expect-curve ...]... [--within TOL]\n";
}

std::string parseSweepArgs(std::span<const char* const> argv, SweepArgs& out) {
  std::vector<std::string_view> args(argv.begin(), argv.end());
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view a = args[i];
    if (a.empty() || a[0] != '-') {
      if (out.scene) return "sweep: one scene file at a time, got a second: " + echoedText(a);
      out.scene = std::string(a);
      continue;
    }
    const OptionWord option = splitOption(a);
    const std::string_view name = option.name;
    std::string_view value = option.value;
    const bool hasInline = option.hasValue;
    const bool flag = name == "--quiet" || name == "-q";
    if (flag) {
      if (hasInline) return "sweep: option " + echoedText(name) + " takes no value";
      out.quiet = true;
      continue;
    }
    if (!hasInline) {
      if (i + 1 >= args.size()) return "sweep: " + echoedText(name) + " needs a value";
      value = args[++i];
    }
    const std::string v(value);
    if (name == "--vary") {
      const std::size_t eq = v.find('=');
      if (eq == std::string::npos || eq == 0)
        return "--vary " + echoedText(v) + ": expected KEY=V1,V2,... (no '=' or an empty key)";
      SweepVariation variation{v.substr(0, eq), splitSweepValues(v.substr(eq + 1))};
      for (const std::string& item : variation.values)
        if (item.empty())
          return "--vary " + echoedText(v) + ": " + echoedText(variation.key) + ": an empty value";
      for (const SweepVariation& other : out.variations)
        if (other.key == variation.key)
          return "--vary " + echoedText(v) + ": " + echoedText(variation.key) + ": varied twice";
      out.variations.push_back(std::move(variation));
    } else if (name == "--set") {
      out.overrides.push_back(v);
    } else if (name == "--out") {
      if (v.empty()) return "sweep: --out needs a folder";
      out.outDir = v;
    } else if (name == "--jobs") {
      const auto n = parseWholeNumber(v, 1, kMaxThreads);
      if (!n)
        return "sweep: --jobs: expected a whole number from 1 to " + std::to_string(kMaxThreads) +
               ", got " + echoedText(v);
      out.jobs = *n;
      out.jobsGiven = true;
    } else if (name == "--threads") {
      const auto n = parseWholeNumber(v, 1, kMaxThreads);
      if (!n)
        return "sweep: --threads: expected a whole number from 1 to " +
               std::to_string(kMaxThreads) + ", got " + echoedText(v);
      out.threads = *n;
    } else if (name == "--within") {
      const std::optional<double> tol = parseFiniteNumber(v);
      if (!tol || *tol <= 0)
        return "sweep: --within: expected a tolerance > 0 m, got " + echoedText(v);
      out.within = *tol;
    } else if (name == "--expect") {
      out.expect.push_back(v);
    } else if (name == "--expect-curve") {
      // The file as an absolute path: the manifest is read from elsewhere.
      const std::size_t eq = v.find('=');
      out.expectCurves.push_back(eq == std::string::npos || eq + 1 == v.size()
                                     ? v
                                     : v.substr(0, eq + 1) +
                                           absolutePath(v.substr(eq + 1)).string());
    } else if (name == "--emit-jobs") {
      out.emitJobs = v;
    } else if (name == "--emit-slurm") {
      out.emitSlurm = v;
    } else if (name == "--collect") {
      out.collectDir = v;
    } else if (name == "--run-one") {
      out.runOneDir = v;
      if (i + 1 >= args.size()) return "sweep: --run-one needs DIR and K";
      const std::string_view k = args[++i];
      const auto r = std::from_chars(k.data(), k.data() + k.size(), out.runOneIndex);
      if (k.empty() || r.ec != std::errc() || r.ptr != k.data() + k.size())
        return "sweep: --run-one: K must be a configuration's index, got " + echoedText(k);
    } else {
      return "sweep: unknown option " + echoedText(a);
    }
  }
  return {};
}

Result<SweepExpect> parseSweepExpect(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos)
    return fail(
        "expected NAME.COLUMN=VALUE or NAME.COLUMN@T0:T1=VALUE (a body's name or fluid, a "
        "CSV column, a window in s, a number)");
  SweepExpect e;
  e.label = text.substr(0, eq);
  const std::size_t at = e.label.find('@');
  const std::string series = e.label.substr(0, at);
  const std::size_t dot = series.rfind('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == series.size())
    return fail("expected NAME.COLUMN before '=' (a body's name or fluid, a CSV column), got \"" +
                echoedText(series) + "\"");
  e.name = series.substr(0, dot);
  e.column = series.substr(dot + 1);
  if (at != std::string::npos) {
    const std::string window = e.label.substr(at + 1);
    const std::size_t colon = window.find(':');
    const std::optional<double> t0 =
        colon == std::string::npos ? std::nullopt : parseFiniteNumber(window.substr(0, colon));
    const std::optional<double> t1 =
        colon == std::string::npos ? std::nullopt : parseFiniteNumber(window.substr(colon + 1));
    if (!t0 || !t1 || *t0 > *t1)
      return fail("expected a window T0:T1 in s with T0 <= T1 after '@', got \"" +
                  echoedText(window) + "\"");
    e.window = std::make_pair(*t0, *t1);
  }
  const std::optional<double> value = parseFiniteNumber(std::string_view(text).substr(eq + 1));
  if (!value)
    return fail("expected a number after '=', got \"" + echoedText(text.substr(eq + 1)) + "\"");
  e.value = *value;
  return e;
}

Result<SweepCurve> parseSweepCurve(const std::string& text) {
  const std::size_t eq = text.find('=');
  const std::string series = text.substr(0, eq);
  const std::size_t dot = series.rfind('.');
  if (eq == std::string::npos || eq + 1 == text.size() || dot == std::string::npos || dot == 0 ||
      dot + 1 == series.size())
    return fail(
        "expected NAME.COLUMN=FILE (a body's name or fluid, a CSV column, a CSV file of "
        "time,value rows)");
  SweepCurve c;
  c.name = series.substr(0, dot);
  c.column = series.substr(dot + 1);
  c.label = series;
  c.file = text.substr(eq + 1);
  std::ifstream in(c.file);
  if (!in) return fail(c.file.string() + ": cannot read it");
  // A curve longer than this is not a measured reference but a mistake.
  constexpr std::size_t kMaxCurvePoints = 1000000;
  std::string line;
  std::getline(in, line);  // the header
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::size_t comma = line.find(',');
    const std::optional<double> t =
        comma == std::string::npos ? std::nullopt : parseFiniteNumber(line.substr(0, comma));
    const std::optional<double> v =
        comma == std::string::npos ? std::nullopt : parseFiniteNumber(line.substr(comma + 1));
    const auto where = [&] { return c.file.string() + ": line " + std::to_string(number) + ": "; };
    if (!t || !v)
      return fail(where() + "expected time,value (two numbers), got \"" + echoedText(line) + "\"");
    if (!c.time.empty() && *t <= c.time.back())
      return fail(where() + "times must increase, got " + line.substr(0, comma) +
                  " after a later one");
    if (c.time.size() >= kMaxCurvePoints)
      return fail(where() + "more than " + std::to_string(kMaxCurvePoints) + " points");
    c.time.push_back(*t);
    c.value.push_back(*v);
  }
  if (c.time.empty()) return fail(c.file.string() + ": no time,value rows after the header");
  return c;
}

std::vector<std::string> splitSweepValues(const std::string& text) {
  std::vector<std::string> out;
  std::string current;
  int depth = 0;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '\\' && i + 1 < text.size()) {
        current += c;
        current += text[++i];
        continue;
      }
      if (c == '"') quoted = false;
    } else if (c == '"') {
      quoted = true;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == ',' && depth == 0) {
      out.push_back(current);
      current.clear();
      continue;
    }
    current += c;
  }
  out.push_back(current);
  return out;
}

}  // namespace flotsam::cli
