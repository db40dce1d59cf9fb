// RunWatched: the library's long calls run on a worker thread while the
// calling (Python) thread waits without the GIL, calls the progress
// callable and runs Python's signal handlers (Ctrl-C), cancelling the
// worker (rwhe/cancel.h) when either raises.
#pragma once

#include <pybind11/pybind11.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "rwhe/cancel.h"
#include "rwhe/prepare.h"

namespace rwhe_py {

namespace py = pybind11;

// The calling thread's side of a watched call: the progress events the
// worker reports, its end, and the cancel flag the worker's CancelScope
// watches.
class ProgressWatch {
 public:
  explicit ProgressWatch(const py::object& progress);
  // What the worker reports through (empty when progress is None).
  rwhe::ProgressFn Reporter() const;
  std::atomic<bool>* CancelFlag() { return &shared_->cancel; }
  // Called by the worker once its body has returned or thrown.
  void WorkerDone();
  // Waits (the GIL released) until the worker is done or Python raises:
  // every 20 ms, or when the worker reports, takes the GIL to call progress
  // with the events so far and to run the signal handlers. A Python error
  // there sets the cancel flag and is returned (else null).
  std::exception_ptr Wait();

 private:
  struct Event {
    std::string stage;
    size_t done, total;
  };
  struct Shared {
    std::mutex mutex;
    std::condition_variable wake;
    std::deque<Event> events;
    bool done = false;
    std::atomic<bool> cancel{false};
  };
  // Calls progress with `events` and runs the signal handlers (GIL taken).
  std::exception_ptr CallPython(const std::deque<Event>& events) const;

  py::object progress_;
  std::shared_ptr<Shared> shared_ = std::make_shared<Shared>();
};

// Raises the Python error first, else the worker's (a Cancelled as
// KeyboardInterrupt).
void RethrowWatched(std::exception_ptr python_error, std::exception_ptr worker_error);

// Runs body(progress_fn) on a worker thread, watched (ProgressWatch) with
// `progress` (a callable(stage: str, fraction: float), or None). An
// exception there (KeyboardInterrupt, or one the callable raised) stops the
// pipeline at its next check and is raised here once the worker has ended.
// The body runs without the GIL: it must not touch Python objects.
template <typename Body>
auto RunWatched(const py::object& progress, Body body) -> decltype(body(rwhe::ProgressFn())) {
  using Result = decltype(body(rwhe::ProgressFn()));
  ProgressWatch watch(progress);
  const rwhe::ProgressFn report = watch.Reporter();
  std::optional<Result> result;
  std::exception_ptr worker_error, python_error;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        const rwhe::CancelScope scope(watch.CancelFlag());
        result.emplace(body(report));
      } catch (...) {
        worker_error = std::current_exception();
      }
      watch.WorkerDone();
    });
    python_error = watch.Wait();
    worker.join();
  }
  RethrowWatched(python_error, worker_error);
  return std::move(*result);
}

}  // namespace rwhe_py
