// Writing the tools' result files so that a failure is never silent and a
// crash never leaves a half-written file where the last results were.
#pragma once

#include <string>
#include <vector>

namespace rwhe {

// Writes `text` to `path` through a temporary file in the same folder that
// is flushed, synced and renamed over `path`. A path that is a device or a
// pipe (/dev/stdout) is written directly. Throws rwhe::InputError naming
// the path and the reason (folder missing, not writable, disk full).
void WriteFileAtomically(const std::string& path, const std::string& text);

}  // namespace rwhe
