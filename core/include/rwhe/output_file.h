// Writing the tools' result files so that a failure is never silent and a
// crash never leaves a half-written file where the last results were.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "rwhe/dataset.h"

namespace rwhe {

// Writes `text` to `path` through a temporary file in the same folder that
// is flushed, synced and renamed over `path`, so that `path` holds either
// its old contents or all of the new. A path that is a device or a pipe
// (/dev/stdout) is written directly. Throws rwhe::InputError naming the
// path and the reason (folder missing, not writable, disk full, a folder).
void WriteFileAtomically(const std::string& path, const std::string& text);

// What an output option names: a file, or a folder that receives files
// (calibrate --report DIR, make_dataset --out DIR; created when missing).
enum class OutputKind { kFile, kFolder };

// Throws rwhe::InputError when `path` (given with `flag`) cannot receive the
// output, before any work is done, with one line naming the flag, the path
// and the fix:
//   "--json out/run.json: its folder out does not exist; create it first (mkdir -p out)"
// A file: its folder exists and is writable, it is not a folder, not a
// device (but /dev/null and a terminal, which are written in place; a
// device that refuses writes, such as /dev/full, is named with the reason)
// and not in /proc or /sys. A folder: not a file; when missing, the nearest
// folder above it that exists is writable (it will be created); when it
// exists, `file_in_folder` (e.g. "report.html") is checked as a file in it.
// An empty path is ignored (the output was not asked for). Pipes are
// accepted. The one check every tool (and the Python module) runs on its
// outputs; the write itself (WriteFileAtomically) still reports what fails
// later (a disk that fills during the run).
void CheckOutputPath(const std::string& flag, const std::string& path,
                     OutputKind kind = OutputKind::kFile, const std::string& file_in_folder = "");

// Throws rwhe::InputError when the output `path` (given with `flag`, e.g.
// "--json") is one of `inputs` (the same file, by any name), before
// anything is computed: "--json data/dataset.yaml is the dataset manifest;
// name another file". inputs: (what it is, path); empty paths are ignored.
void CheckOutputIsNotInput(const std::string& flag, const std::string& path,
                           const std::vector<std::pair<std::string, std::string>>& inputs);

// The files a dataset was read from, for CheckOutputIsNotInput: the
// manifest, the pose files and the images.
std::vector<std::pair<std::string, std::string>> DatasetInputs(const Dataset& dataset);

}  // namespace rwhe
