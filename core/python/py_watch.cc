#include "py_watch.h"

#include <chrono>

namespace rwhe_py {

ProgressWatch::ProgressWatch(const py::object& progress) : progress_(progress) {}

rwhe::ProgressFn ProgressWatch::Reporter() const {
  if (progress_.is_none()) return rwhe::ProgressFn();
  const std::shared_ptr<Shared> shared = shared_;
  return [shared](const std::string& stage, size_t done, size_t total) {
    {
      const std::lock_guard<std::mutex> lock(shared->mutex);
      shared->events.push_back({stage, done, total});
    }
    shared->wake.notify_one();
  };
}

void ProgressWatch::WorkerDone() {
  {
    const std::lock_guard<std::mutex> lock(shared_->mutex);
    shared_->done = true;
  }
  shared_->wake.notify_one();
}

std::exception_ptr ProgressWatch::CallPython(const std::deque<Event>& events) const {
  py::gil_scoped_acquire gil;
  try {
    for (const Event& e : events) {
      const double fraction =
          e.total > 0 ? static_cast<double>(e.done) / static_cast<double>(e.total) : 1.0;
      progress_(e.stage, fraction);
    }
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  } catch (...) {
    return std::current_exception();
  }
  return nullptr;
}

std::exception_ptr ProgressWatch::Wait() {
  std::unique_lock<std::mutex> lock(shared_->mutex);
  for (;;) {
    shared_->wake.wait_for(lock, std::chrono::milliseconds(20),
                           [&] { return shared_->done || !shared_->events.empty(); });
    // The worker reports before it is done: once `done` is seen, every
    // event is in this batch.
    const bool done = shared_->done;
    std::deque<Event> events;
    events.swap(shared_->events);
    lock.unlock();
    if (std::exception_ptr error = CallPython(events)) {
      shared_->cancel = true;
      return error;
    }
    if (done) return nullptr;
    lock.lock();
  }
}

void RethrowWatched(std::exception_ptr python_error, std::exception_ptr worker_error) {
  if (python_error) std::rethrow_exception(python_error);
  if (!worker_error) return;
  try {
    std::rethrow_exception(worker_error);
  } catch (const rwhe::Cancelled&) {
    // Only this thread sets the flag, after a Python error; kept for safety.
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
}

}  // namespace rwhe_py
