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
