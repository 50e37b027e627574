#pragma once
// Private to the flotsam program: how its OpenMP threads wait.

namespace flotsam::cli {

/// Makes OpenMP threads wait passively (sleep at a barrier) unless the user
/// chose a policy. When OMP_WAIT_POLICY is unset, sets it to PASSIVE and
/// executes the program again with the same arguments: libgomp reads the
/// variable once, in its initialiser, before main runs. Returns (without
/// re-executing) when the variable was already set or the program cannot
/// be executed again; in the latter case OpenMP keeps its default. Call
/// first thing in main, before any thread or file is opened.
void preferPassiveOpenMpWaiting(char** argv);

}  // namespace flotsam::cli
