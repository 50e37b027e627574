#include "app/sweep/sweep_plot.h"

#include "app/sweep/sweep_process.h"
#include "output/output_files.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace flotsam::cli {

namespace {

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

}  // namespace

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
  if (const Result<void> written = writeFileAtomically(dir / "sweep_plot.dat", data.str());
      !written) {
    note = written.error();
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
  if (const Result<void> written = writeFileAtomically(dir / "sweep.gp", gp.str()); !written) {
    note = written.error();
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

}  // namespace flotsam::cli
