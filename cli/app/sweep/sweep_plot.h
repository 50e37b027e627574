#pragma once
// Private to the flotsam program: sweep.png, each panel a difference
// against cost, through gnuplot.

#include "app/sweep/sweep.h"

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace flotsam::cli {

/// One row of the table, as numbers where the plot and the summary need them.
struct Row {
  std::size_t index = 0;
  std::optional<double> cost;  // wall s per simulated s
  std::map<std::string, double> error;
  bool isReference = false;
};

/// A panel of the plot: the column plotted against cost.
struct Panel {
  std::string column, title;
};
/// Writes sweep.png in `dir` through gnuplot (the families of `m` as
/// series); false, and why in `note`, when it was not made.
[[nodiscard]] bool plot(const std::filesystem::path& dir, const std::vector<Panel>& panels,
                        const std::vector<Row>& rows, const std::vector<std::string>& families,
                        const SweepManifest& m, std::string& note);

}  // namespace flotsam::cli
