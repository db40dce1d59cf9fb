// Stopping a calibration from another thread: the Python module's Ctrl-C
// (core/python). A caller that may cancel runs the work under a CancelScope
// naming its flag; the long stages (board detection, the camera's
// sensitivity rounds, the screening, the chain of methods, the held-out
// folds, the Ceres solves) check it between their steps and end with
// rwhe::Cancelled once it is set. Work run without a scope never stops.
//
//   std::atomic<bool> stop{false};
//   std::thread worker([&] {
//     rwhe::CancelScope scope(&stop);
//     c = rwhe::CalibrateDataset(dataset, options);  // throws Cancelled once stop is set
//   });
//   ... stop = true; worker.join();
//
// The flag is per thread (thread_local), so two calibrations on two threads
// stop independently; a stage that runs steps on worker threads (OpenMP)
// passes its flag on to them: read CancelFlag() before the parallel region
// and open a CancelScope with it inside each task.
#pragma once

#include <atomic>
#include <stdexcept>

namespace rwhe {

// What a cancelled computation throws (not an InputError: nothing is wrong
// with the input).
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

// The flag that stops this thread's work; nullptr outside any CancelScope.
const std::atomic<bool>* CancelFlag();

// Makes `flag` this thread's CancelFlag() while it lives (nullptr: none);
// the previous one comes back at its end.
class CancelScope {
 public:
  explicit CancelScope(const std::atomic<bool>* flag);
  ~CancelScope();
  CancelScope(const CancelScope&) = delete;
  CancelScope& operator=(const CancelScope&) = delete;

 private:
  const std::atomic<bool>* previous_;
};

// True once this thread's flag is set.
inline bool CancelRequested() {
  const std::atomic<bool>* flag = CancelFlag();
  return flag != nullptr && flag->load(std::memory_order_relaxed);
}

// Throws Cancelled once this thread's flag is set.
inline void ThrowIfCancelled() {
  if (CancelRequested()) throw Cancelled();
}

}  // namespace rwhe
