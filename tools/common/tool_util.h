// The tools' helpers that do not parse a command line (tables, --methods,
// progress, main(), timings), apart from tool_main.h so that a tool's
// output files compile without CLI11: its header-only code costs ~7 s of
// CPU in every file that includes it (its validators are objects defined in
// the header). tool_main.h includes this file.
#pragma once

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/method_list.h"
#include "rwhe/prepare.h"
#include "rwhe/solver.h"
#include "rwhe/study.h"

namespace rwhe_tools {

// A number for a table: fixed-point with `digits` decimals, "-" when not finite.
inline std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

// "a,b,,c" -> {"a", "b", "c"} (the split of a --methods list, for any
// comma-separated list).
inline std::vector<std::string> SplitList(const std::string& s) { return rwhe::SplitMethodList(s); }

// --methods: a comma-separated list of names, "all" (every registered
// method) and "study" (the study's 12), in the order given, each once
// (rwhe::ExpandMethods). Throws on an unknown name (listing the known ones)
// and on a list that names no method.
inline std::vector<std::string> ExpandMethods(const std::string& arg) {
  const std::vector<std::string> methods = rwhe::ExpandMethods(rwhe::SplitMethodList(arg));
  if (methods.empty())
    throw rwhe::InputError("--methods '" + arg +
                           "' names no method: give all, study, or names from --list-methods");
  return methods;
}

// "3 min 20 s", "42 s".
inline std::string Duration(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  if (s < 60) return std::to_string(s) + " s";
  if (s < 3600) return std::to_string(s / 60) + " min " + std::to_string(s % 60) + " s";
  return std::to_string(s / 3600) + " h " + std::to_string(s / 60 % 60) + " min";
}

// The progress line of this process (MakeProgress), kept in one place so
// that whatever else writes to stderr can take it down first
// (ClearProgressLine) and the run can end it (FinishProgress).
struct ProgressLine {
  bool tty = isatty(fileno(stderr));
  bool open = false;  // a terminal: a line is up, without its newline
  std::string tool, stage;
  size_t done = 0, total = 0;
  std::chrono::steady_clock::time_point start, last;
};
inline ProgressLine& TheProgressLine() {
  static ProgressLine line;
  return line;
}

// Takes the progress line down on a terminal, so that a warning or an error
// printed next starts a line of its own (the next progress report puts it
// back). Nothing elsewhere: a log keeps its lines.
inline void ClearProgressLine() {
  ProgressLine& p = TheProgressLine();
  if (!p.open) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  p.open = false;
}

// The work is over (call it before printing the results): on a terminal the
// progress line is erased, so only results and warnings stay; in a log, whose
// lines cannot be taken back, the last stage gets its closing line
// ("calibrate: held-out views 24/24, done in 3 s") so that the log does not
// end in a step that reads as unfinished. Nothing when no stage was reported.
inline void FinishProgress() {
  ProgressLine& p = TheProgressLine();
  if (p.tty) return ClearProgressLine();
  if (p.stage.empty() || p.done != p.total) return;
  const double elapsed = std::chrono::duration<double>(p.last - p.start).count();
  std::fprintf(stderr, "%s: %s %zu/%zu, done%s\n", p.tool.c_str(), p.stage.c_str(), p.done, p.total,
               elapsed >= 1.0 ? (" in " + Duration(elapsed)).c_str() : "");
  p.stage.clear();
}

// Progress on stderr (empty when quiet): on a terminal one line rewritten in
// place, stage after stage, and erased by FinishProgress; elsewhere a line
// when a stage starts and, for a stage that takes long, one every 10 s, and
// the last stage's end (FinishProgress); both with the elapsed time and an
// estimate of the rest once a stage has run for a second.
inline rwhe::ProgressFn MakeProgress(const char* tool, bool quiet) {
  if (quiet) return {};
  return [tool](const std::string& stage, size_t done, size_t total) {
    ProgressLine& p = TheProgressLine();
    const auto now = std::chrono::steady_clock::now();
    if (done == 0) p.start = p.last = now;
    p.tool = tool, p.stage = stage, p.done = done, p.total = total;
    const double elapsed = std::chrono::duration<double>(now - p.start).count();
    std::string eta;
    if (done > 0 && done < total && elapsed >= 1.0) {
      eta = ", " + Duration(elapsed) + " elapsed, about " +
            Duration(elapsed / done * (total - done)) + " left";
    } else if (done == total && elapsed >= 1.0) {
      eta = ", " + Duration(elapsed);
    }
    if (p.tty) {
      std::fprintf(stderr, "\r%s: %s %zu/%zu%s\033[K", tool, stage.c_str(), done, total,
                   eta.c_str());
      std::fflush(stderr);
      p.open = true;
    } else if (done == 0) {
      std::fprintf(stderr, "%s: %s (%zu)\n", tool, stage.c_str(), total);
    } else if (done < total && std::chrono::duration<double>(now - p.last).count() >= 10.0) {
      p.last = now;
      std::fprintf(stderr, "%s: %s %zu/%zu%s\n", tool, stage.c_str(), done, total, eta.c_str());
    }
    if (done == total) p.last = now;
  };
}

// glibc maps every block of 128 KB or more (a decoded image, OpenCV's
// matrices) with mmap and unmaps it when freed, so the next image's buffer
// is zero-filled by the kernel page by page again: 0.35 of 1.7 s on
// kuka_1's detection, in system time. Blocks up to 32 MB (glibc's maximum)
// come from the heap instead, which is kept rather than trimmed; peak RSS
// grows by about one image.
inline void KeepLargeBlocksInHeap() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 32 << 20);
}

// The tools' main: runs `run`, turning exceptions into one line and an exit
// code. keep_large_blocks: KeepLargeBlocksInHeap first (bench_pipeline
// does not, so that its stock pipeline runs as a plain program would).
inline int Main(const char* tool, int (*run)(int, char**), int argc, char** argv,
                bool keep_large_blocks = true) {
  if (keep_large_blocks) KeepLargeBlocksInHeap();
  try {
    return run(argc, argv);
  } catch (const rwhe::InputError& e) {
    ClearProgressLine();  // the error gets a line of its own
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // unknown method, detector or plugin name
    ClearProgressLine();                      // the error gets a line of its own
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {  // a path the system refuses
    ClearProgressLine();                                  // the error gets a line of its own
    std::fprintf(stderr, "%s: cannot use %s: %s (check the path)\n", tool,
                 e.path1().empty() ? "a path" : e.path1().c_str(), e.code().message().c_str());
    return 2;
  } catch (const std::exception& e) {
    ClearProgressLine();  // the error gets a line of its own
    std::fprintf(stderr, "%s: internal error: %s\n", tool, e.what());
    return 1;
  }
}

// The process's peak resident set so far (getrusage ru_maxrss), MB.
inline double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // Linux: kilobytes
}

// The process's CPU time so far (user + system, every thread), ms.
inline double ProcessCpuMs() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return 1e3 * (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-3 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// Wall time of each stage, for --timings: the stages a ProgressFn reports
// (from their first report to their last) and the ones added by hand, in
// the order they started; with the process's CPU time over the stage (every
// thread's) and its peak RSS at each stage's end (a high-water mark since
// the process started, so it never decreases).
class StageTimer {
 public:
  using Clock = std::chrono::steady_clock;
  // A ProgressFn that times each stage and passes every report on to `inner`.
  rwhe::ProgressFn Wrap(rwhe::ProgressFn inner) {
    auto state = state_;
    return [state, inner](const std::string& stage, size_t done, size_t total) {
      const Clock::time_point now = Clock::now();
      const double cpu = ProcessCpuMs();
      auto it = state->index.find(stage);
      if (it == state->index.end()) {
        it = state->index.emplace(stage, state->stages.size()).first;
        state->stages.push_back({stage, now, now, cpu, cpu});
      }
      state->stages[it->second].end = now;
      state->stages[it->second].cpu_end_ms = cpu;
      state->stages[it->second].peak_rss_mb = PeakRssMb();
      if (inner) inner(stage, done, total);
    };
  }
  // A stage timed by hand: from `start` (and the process CPU time cpu_start_ms,
  // ProcessCpuMs()) to `end`, now.
  void Add(const std::string& stage, Clock::time_point start, double cpu_start_ms,
           Clock::time_point end) {
    state_->index[stage] = state_->stages.size();
    state_->stages.push_back({stage, start, end, cpu_start_ms, ProcessCpuMs(), PeakRssMb()});
  }
  // (stage, milliseconds) in the order the stages started.
  std::vector<std::pair<std::string, double>> Milliseconds() const {
    std::vector<std::pair<std::string, double>> out;
    for (const Timing& t : Timings()) out.emplace_back(t.stage, t.ms);
    return out;
  }
  struct Timing {
    std::string stage;
    double ms = 0;
    double cpu_ms = 0;       // the process's CPU time (every thread) over the stage
    double peak_rss_mb = 0;  // the process's peak RSS when the stage ended
  };
  // Every stage in the order they started.
  std::vector<Timing> Timings() const {
    std::vector<Timing> out;
    for (const Stage& s : state_->stages) {
      out.push_back({s.name, std::chrono::duration<double, std::milli>(s.end - s.start).count(),
                     s.cpu_end_ms - s.cpu_start_ms, s.peak_rss_mb});
    }
    return out;
  }

 private:
  struct Stage {
    std::string name;
    Clock::time_point start, end;
    double cpu_start_ms = 0, cpu_end_ms = 0;
    double peak_rss_mb = 0;
  };
  struct State {
    std::vector<Stage> stages;
    std::map<std::string, size_t> index;
  };
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

}  // namespace rwhe_tools
