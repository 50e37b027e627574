// The pressure-solver registry: one row per scene name. Adding a solver is
// one line here and one file beside this one; nothing else switches on names.
#include "pressure_solver.h"

#include <array>

namespace flotsam {

std::unique_ptr<PressureSolver> makeWcsph();
std::unique_ptr<PressureSolver> makeDfsph();

namespace {
struct Entry {
  std::string_view name;
  std::unique_ptr<PressureSolver> (*make)();
};
constexpr std::array kSolvers = {Entry{"wcsph", makeWcsph}, Entry{"dfsph", makeDfsph}};
constexpr std::array<std::string_view, kSolvers.size()> kNames = [] {
  std::array<std::string_view, kSolvers.size()> names{};
  for (std::size_t i = 0; i < kSolvers.size(); ++i) names[i] = kSolvers[i].name;
  return names;
}();
}  // namespace

std::unique_ptr<PressureSolver> makePressureSolver(std::string_view name) {
  for (const Entry& e : kSolvers)
    if (e.name == name) return e.make();
  return nullptr;
}

std::span<const std::string_view> pressureSolverNames() { return kNames; }

}  // namespace flotsam
