// OpenMP's default wait policy spins a thread that waits at a barrier for
// some 300,000 iterations before it sleeps. That assumes a core per thread:
// on a machine whose cores are busy with other work the spinning thread
// takes the core from the one it waits for (bench/results/2core-x86_64/
// NOTES.md has the measurement).
//
// Setting the variable from the program is too late for libgomp, which
// reads it in its own initialiser; so is a .preinit_array function (glibc's
// initialiser, which runs before libgomp's, puts back the environment the
// process started with). Executing the program again with the variable set
// costs a few milliseconds once.

#include "omp_wait_policy.h"

#include <unistd.h>

#include <cstdlib>

namespace flotsam::cli {

void preferPassiveOpenMpWaiting(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 0) != 0) return;
  ::execv("/proc/self/exe", argv);
  // Still here: no /proc, or the file is gone. Run with OpenMP's default.
}

}  // namespace flotsam::cli
