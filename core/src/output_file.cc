#include "rwhe/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "rwhe/dataset.h"

namespace rwhe {
namespace {

namespace fs = std::filesystem;

// Writes all of `text` to `fd`, then syncs a regular file; errno on failure.
bool WriteAll(int fd, const std::string& text, bool sync) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return !sync || ::fsync(fd) == 0;
}

std::string Reason(int err) { return err == ENOSPC ? "the disk is full" : std::strerror(err); }

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& text) {
  if (path.empty()) throw InputError("an output file name is empty");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    if (S_ISDIR(st.st_mode)) {
      throw InputError("cannot write " + path + ": it is a folder; name a file in it");
    }
    // A device or a pipe: written in place (a rename would replace it).
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) throw InputError("cannot write " + path + ": " + Reason(errno));
    const bool ok = WriteAll(fd, text, false);
    const int err = errno;
    ::close(fd);
    if (!ok) throw InputError("cannot write " + path + ": " + Reason(err));
    return;
  }
  const fs::path target(path);
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw InputError("cannot write " + path + ": its folder " + folder.string() +
                     " does not exist; create it first");
  }
  const fs::path tmp =
      folder / ("." + target.filename().string() + ".tmp." + std::to_string(::getpid()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError("cannot write " + path + ": " + Reason(errno) +
                     " (check that its folder is writable)");
  }
  bool ok = WriteAll(fd, text, true);
  int err = errno;
  if (::close(fd) != 0 && ok) ok = false, err = errno;
  if (!ok) {
    fs::remove(tmp, ec);
    throw InputError("cannot write " + path + ": " + Reason(err));
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw InputError("cannot write " + path + ": " + ec.message());
  }
}

void CheckOutputIsNotInput(const std::string& flag, const std::string& path,
                           const std::vector<std::pair<std::string, std::string>>& inputs) {
  if (path.empty()) return;
  for (const auto& [what, input] : inputs) {
    if (input.empty()) continue;
    // One file by any name (a link, "./"); and two outputs that do not
    // exist yet by the same absolute path.
    std::error_code ec, ec_path, ec_input;
    const bool same =
        (fs::equivalent(path, input, ec) && !ec) ||
        (fs::weakly_canonical(path, ec_path) == fs::weakly_canonical(input, ec_input) && !ec_path &&
         !ec_input);
    if (same) {
      throw InputError(flag + " " + path + " is the " + what + " (" + input +
                       "): it would be overwritten; name another file");
    }
  }
}

std::vector<std::pair<std::string, std::string>> DatasetInputs(const Dataset& d) {
  std::vector<std::pair<std::string, std::string>> inputs{{"dataset manifest", d.manifest_path},
                                                          {"robot pose file", d.robot_pose_file},
                                                          {"camera pose file", d.camera_pose_file}};
  for (const std::string& image : d.image_files) inputs.emplace_back("image", image);
  return inputs;
}

}  // namespace rwhe
