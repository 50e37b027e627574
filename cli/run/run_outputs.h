#pragma once
// Private to flotsam::scene: everything a run writes into its output folder,
// frame by frame (fluid.csv, bodies.csv, VTK and PNG frames) and at the end
// (summary.json). The runner decides when; this decides what and where.

#include <flotsam/cli/runner.h>
#include <flotsam/cli/world_builder.h>

#include "output/html_viewer.h"
#include "output/preview_renderer.h"
#include "output/vtk_writer.h"

#include "output/output_files.h"
#include "run/csv_rows.h"

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace flotsam::cli {

/// Where and why a run stopped early (diverged or interrupted), for summary.json.
struct DivergedAt {
  double time = 0;         ///< s, after the flagged (or the last) step
  std::uint64_t step = 0;  ///< the flagged (or the last) step's number
  std::string reason;      ///< what happened and which setting to change
};

/// The output folder of one run.
class RunOutputs {
 public:
  /// `threeJs`: the text of three.js for view.html, read once by the run
  /// before the world was built (empty without RunOptions::html).
  RunOutputs(const Scene& scene, const RunOptions& options, const SceneWorld& world,
             std::string threeJs);

  RunOutputs(const RunOutputs&) = delete;
  RunOutputs& operator=(const RunOutputs&) = delete;
  ~RunOutputs();

  /// Creates the folder and takes its lock (`.flotsam.lock`, held until
  /// this object goes; a folder another run holds is refused before any of
  /// its files is touched). Then removes what an earlier run left of the
  /// outputs this run writes — summary.json (so a run that dies leaves none
  /// that looks current) and, under frames/, the kinds of frame asked for —
  /// and starts fluid.csv, bodies.csv and the .pvd collections. An error
  /// when any of it fails.
  [[nodiscard]] Result<void> open();

  /// A CSV file's name in the folder and its size in bytes.
  struct CsvSize {
    std::string name;
    std::uint64_t bytes = 0;
  };
  /// The CSV files as they are now (after the last whole frame), for a
  /// checkpoint: resume() cuts them back to these sizes.
  [[nodiscard]] std::vector<CsvSize> csvSizes() const;

  /// As open(), for a run resumed at frame `lastFrame` (the checkpoint's):
  /// the CSV files are cut back to `sizes` and continued; frames up to
  /// `lastFrame` stay, later ones of the kinds asked for are removed, and
  /// the .pvd collections list the frames up to it that are there, at
  /// `frameTime(k)`. An error (naming the file) when a CSV file is missing
  /// or shorter than `sizes` says.
  [[nodiscard]] Result<void> resume(const std::vector<CsvSize>& sizes, std::uint64_t lastFrame,
                                    const std::function<double(std::uint64_t)>& frameTime);

  /// The first value of frame `row` (its fluid.csv row, its bodies.csv rows
  /// and, when asked for, its VTK point data) that is NaN or infinite,
  /// described for a divergence message ("body \"brick\": vy = nan"); empty
  /// when all are finite. Call before writeFrame: no output holds NaN or inf.
  [[nodiscard]] std::string findNonFinite(const FluidRow& row) const;

  /// Writes frame `index` at `row.time`: its fluid.csv row, and the VTK and
  /// PNG frames when asked for; the error says why not.
  [[nodiscard]] Result<void> writeFrame(std::uint64_t index, const FluidRow& row);

  /// Writes view.html when asked for (--html): the frames recorded so far;
  /// the error says why not.
  [[nodiscard]] Result<void> writeViewer();

  /// Writes summary.json (through a temporary and a rename); `stopped` says
  /// where a diverged or interrupted run stopped.
  [[nodiscard]] Result<void> writeSummary(const RunResult& result,
                                          const std::optional<DivergedAt>& stopped);

  /// Closes the files; an error when the last bytes could not be written.
  [[nodiscard]] Result<void> close();

 private:
  // The 19 numbers of body i's bodies.csv row after its time and name.
  void bodyRowValues(std::size_t i, double (&values)[19]) const;
  [[nodiscard]] Result<void> lockFolder();
  // Frames of the kinds asked for (and, with VTK, boundary.vtu and the
  // collections) left by an earlier run; with `keepUpTo`, frames up to that
  // index stay (a resumed run's own), and boundary.vtu too.
  [[nodiscard]] Result<void> removeStaleFrames(
      std::optional<std::uint64_t> keepUpTo = std::nullopt);
  // Creates the output folders and takes the lock; removes summary.json.
  [[nodiscard]] Result<void> prepareFolder();
  // The PNG renderer, with --png.
  void openRenderer();
  [[nodiscard]] Result<void> writeBodyRows(double time);
  // The values of probes.csv's row now, after its time (probes' order, a
  // velocity probe's three), cached for the frame at `time`.
  [[nodiscard]] const std::vector<double>& probeValues(double time) const;
  // With a pressure probe, point-data frames or the playback page, starts
  // the fluid's pressure average anew (at the first row, after each row and
  // at a resume): what they show of the pressure is its mean over the
  // frame's steps.
  void startPressureAverage();
  // Each particle's pressure as the frame shows it (averaged over its
  // steps): computed once a frame for its checks, frames and page, and
  // forgotten when the average starts anew.
  [[nodiscard]] const std::vector<Real>& framePressures() const;
  // Whether boundary set `set` (an index into m_world.boundaries) never moves.
  [[nodiscard]] bool isStaticSet(std::size_t set) const;
  // Boundary samples in the static sets, or in the moving ones.
  [[nodiscard]] std::size_t countSamples(bool statics) const;
  // The static sets (boundary.vtu) or the moving ones (bodies_NNNNN.vtu) into `path`.
  [[nodiscard]] Result<void> writeBoundarySets(const std::filesystem::path& path,
                                               bool statics) const;
  [[nodiscard]] Result<void> writeVtkFrame(std::uint64_t index, double time);
  [[nodiscard]] Result<void> writePlyFrame(std::uint64_t index, double time);
  [[nodiscard]] Result<void> writeSurfaceFrame(std::uint64_t index, double time);
  [[nodiscard]] Result<void> writePngFrame(std::uint64_t index, double time);
  [[nodiscard]] Result<void> openViewer();
  void recordViewerFrame(std::uint64_t index, double time);

  const Scene& m_scene;
  const RunOptions& m_options;
  const SceneWorld& m_world;
  std::filesystem::path m_frames;
  int m_lock = -1;  // descriptor holding the folder's flock
  CsvFile m_fluidCsv;
  CsvFile m_bodiesCsv;
  CsvFile m_probesCsv;  // with the scene's probes only
  mutable std::vector<double> m_probeValues;
  mutable double m_probeTime = -1;
  mutable std::vector<Real> m_framePressures;
  mutable bool m_framePressuresValid = false;
  PvdCollection m_fluidPvd;
  PvdCollection m_bodiesPvd;
  bool m_boundaryWritten = false;           // boundary.vtu, with the first VTK frame
  std::vector<SeriesFile> m_surfaceSeries;  // surface.obj.series: the OBJ frames and their times
  std::unique_ptr<PreviewRenderer> m_renderer;
  std::unique_ptr<ViewerRecorder> m_viewer;
  std::string m_threeJs;  // read before the run starts: a run never ends without it
};

}  // namespace flotsam::cli
