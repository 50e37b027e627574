// A run's output folder: its lock, and what an earlier run left of the
// outputs this one writes.
#include "run/run_outputs.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace flotsam::cli {

namespace {

namespace fs = std::filesystem;

// The lock file of an output folder: it stays when the run ends (removing
// it would race with a run that has just opened it).
constexpr const char* kLockFile = ".flotsam.lock";

// True when `name` is `stem`_DIGITS.`extension`, or that with .tmp after it
// (the temporary a frame is written through, left by a run that was killed).
bool isFrameFile(std::string_view name, std::string_view stem, std::string_view extension) {
  constexpr std::string_view kTmp = ".tmp";
  if (name.size() > kTmp.size() && name.substr(name.size() - kTmp.size()) == kTmp)
    name.remove_suffix(kTmp.size());
  if (name.size() < stem.size() + extension.size() + 3 || name.substr(0, stem.size()) != stem ||
      name[stem.size()] != '_')
    return false;
  const std::size_t dot = name.size() - extension.size() - 1;
  if (name[dot] != '.' || name.substr(dot + 1) != extension) return false;
  const std::string_view digits = name.substr(stem.size() + 1, dot - stem.size() - 1);
  return !digits.empty() &&
         std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// True when `name` is `file` or its temporary.
bool isFileOrTemporary(std::string_view name, std::string_view file) {
  return name == file || (name.size() == file.size() + 4 && name.substr(0, file.size()) == file &&
                          name.substr(file.size()) == ".tmp");
}

}  // namespace

Result<void> RunOutputs::lockFolder() {
  const fs::path path = m_options.outDir / kLockFile;
  errno = 0;
  m_lock = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (m_lock < 0)
    return fail("cannot create the lock file " + path.string() + ": " + std::strerror(errno));
  while (::flock(m_lock, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    if (errno != EWOULDBLOCK)
      return fail("cannot lock the output folder " + m_options.outDir.string() + ": " +
                  std::strerror(errno));
    // Who holds it, when the holder wrote its process id.
    char buf[32] = {};
    const ssize_t n = ::pread(m_lock, buf, sizeof buf - 1, 0);
    const std::string pid = n > 0 ? std::string(buf, std::size_t(n)) : std::string();
    ::close(m_lock);
    m_lock = -1;
    return fail("the output folder " + m_options.outDir.string() + " is in use by another run" +
                (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos
                     ? std::string()
                     : " (process " + pid + ")") +
                ": wait for it to end or give this run another --out");
  }
  // The holder's process id, for the message of a run that is refused
  // (failing to record it costs only that).
  const std::string pid = std::to_string(::getpid());
  const bool recorded = ::ftruncate(m_lock, 0) == 0 &&
                        ::pwrite(m_lock, pid.data(), pid.size(), 0) == ssize_t(pid.size());
  static_cast<void>(recorded);
  return {};
}

Result<void> RunOutputs::removeStaleFrames(std::optional<std::uint64_t> keepUpTo) {
  std::error_code ec;
  if (!fs::is_directory(m_frames, ec)) return {};
  // A frame file's index: the digits between the stem's '_' and the '.'.
  const auto index = [](const std::string& name) {
    const std::size_t a = name.find('_'), b = name.find('.');
    return a == std::string::npos || b == std::string::npos || b <= a + 1
               ? std::uint64_t(0)
               : std::uint64_t(std::stoull(name.substr(a + 1, b - a - 1)));
  };
  const bool keepsName = keepUpTo.has_value();
  std::vector<fs::path> stale;
  for (const fs::directory_entry& e : fs::directory_iterator(m_frames, ec)) {
    if (e.is_directory(ec)) continue;
    const std::string name = e.path().filename().string();
    const bool temporary = name.size() > 4 && name.substr(name.size() - 4) == ".tmp";
    const auto frame = [&](const char* stem, const char* extension) {
      return isFrameFile(name, stem, extension) &&
             (!keepsName || temporary || index(name) > *keepUpTo);
    };
    const bool vtk = m_options.vtk && (frame("fluid", "vtu") || frame("bodies", "vtu") ||
                                       (!keepsName && isFileOrTemporary(name, "boundary.vtu")) ||
                                       isFileOrTemporary(name, "fluid.pvd") ||
                                       isFileOrTemporary(name, "bodies.pvd"));
    const bool png = m_options.png && frame("frame", "png");
    const bool ply = m_options.ply && frame("fluid", "ply");
    const bool surface = m_options.surface &&
                         (frame("surface", "obj") || isFileOrTemporary(name, "surface.obj.series"));
    if (vtk || png || ply || surface) stale.push_back(e.path());
  }
  if (ec) return fail("cannot list " + m_frames.string() + ": " + ec.message());
  for (const fs::path& p : stale) {
    fs::remove(p, ec);
    if (ec) return fail("cannot remove the earlier run's " + p.string() + ": " + ec.message());
  }
  return {};
}

Result<void> RunOutputs::prepareFolder() {
  const fs::path& dir = m_options.outDir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    return fail("cannot create the output folder " + dir.string() + ": " +
                (ec ? ec.message() : std::string("a file of that name is in the way")));
  // Before any file of the folder is touched: a second run must leave the first's alone.
  if (auto r = lockFolder(); !r) return r;
  if (m_options.vtk || m_options.png || m_options.ply || m_options.surface) {
    fs::create_directories(m_frames, ec);
    if (ec || !fs::is_directory(m_frames))
      return fail("cannot create the frames folder " + m_frames.string() + ": " +
                  (ec ? ec.message() : std::string("a file of that name is in the way")));
  }
  for (const char* name : {"summary.json", "summary.json.tmp"}) {
    fs::remove(dir / name, ec);
    if (ec) return fail("cannot replace " + (dir / name).string() + ": " + ec.message());
  }
  return {};
}

}  // namespace flotsam::cli
