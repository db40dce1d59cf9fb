#include "rwhe/output_file.h"

#include <fcntl.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/statfs.h>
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

// "/proc" or "/sys" when `path` lies on the kernel's procfs or sysfs (whose
// files are the kernel's, not a place for output), else "".
std::string KernelFilesystem(const std::string& path) {
  struct statfs st {};
  if (::statfs(path.c_str(), &st) != 0) return "";
  if (st.f_type == PROC_SUPER_MAGIC) return "/proc";
  if (st.f_type == SYSFS_MAGIC) return "/sys";
  return "";
}

void CheckNotKernel(const std::string& head, const std::string& path) {
  const std::string kernel = KernelFilesystem(path);
  if (!kernel.empty()) {
    throw InputError(head + "it is in " + kernel +
                     ", the kernel's files, not a place for output; name a file in a folder "
                     "you can write");
  }
}

bool Writable(const std::string& folder) { return ::access(folder.c_str(), W_OK | X_OK) == 0; }

// A character device that is an output: /dev/null and a terminal are
// written in place; any other is refused, with the reason when a write of
// nothing already fails (/dev/full: "the disk is full").
void CheckCharacterDevice(const std::string& head, const std::string& path, const struct stat& st) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw InputError(head + "cannot write " + path + ": " + Reason(errno));
  struct stat null {};
  const bool sink = ::isatty(fd) || (::stat("/dev/null", &null) == 0 && null.st_rdev == st.st_rdev);
  const bool refused = ::write(fd, "", 0) < 0;
  const int err = errno;
  ::close(fd);
  if (sink && !refused) return;
  throw InputError(head + "cannot write " + path + ": " + (refused ? Reason(err) + " (" : "(") +
                   "it is a device, not a file); name a file, or /dev/null to discard the output");
}

}  // namespace

void CheckOutputPath(const std::string& flag, const std::string& path, OutputKind kind,
                     const std::string& file_in_folder) {
  if (path.empty()) return;
  const std::string head = flag + " " + path + ": ";
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (kind == OutputKind::kFolder) {
    if (exists) {
      if (!S_ISDIR(st.st_mode)) {
        throw InputError(
            flag + " " + path + " is a file: give a folder (" +
            (file_in_folder.empty() ? std::string("the files go") : file_in_folder + " goes") +
            " in it)");
      }
      CheckNotKernel(head, path);
      if (!Writable(path)) {
        throw InputError(head + "the folder is not writable; give a folder you can write");
      }
      if (!file_in_folder.empty()) {
        CheckOutputPath(flag, (fs::path(path) / file_in_folder).string(), OutputKind::kFile);
      }
      return;
    }
    // Created with its parents: the nearest folder above it that exists
    // must be a writable folder.
    fs::path up = fs::path(path).lexically_normal().parent_path();
    std::error_code ec;
    while (!up.empty() && !fs::exists(up, ec)) up = up.parent_path();
    if (up.empty()) up = ".";
    if (!fs::is_directory(up, ec)) {
      throw InputError(head + "cannot create it: " + up.string() +
                       " is a file, not a folder; name another folder");
    }
    CheckNotKernel(head, up.string());
    if (!Writable(up.string())) {
      throw InputError(head + "cannot create it: " + up.string() +
                       " is not writable; name a folder you can write");
    }
    return;
  }
  if (exists) {
    if (S_ISDIR(st.st_mode)) throw InputError(head + "it is a folder; name a file in it");
    if (S_ISBLK(st.st_mode)) {
      throw InputError(head + "it is a disk (a block device), not a file; name a file");
    }
    if (S_ISCHR(st.st_mode)) return CheckCharacterDevice(head, path, st);
    if (S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)) return;  // a pipe: written in place
    CheckNotKernel(head, path);
  }
  if (path.back() == '/') throw InputError(head + "it names a folder (ends in /); name a file");
  const fs::path parent = fs::path(path).parent_path();
  const std::string folder = parent.empty() ? "." : parent.string();
  struct stat folder_st {};
  if (::stat(folder.c_str(), &folder_st) != 0) {
    throw InputError(head + "its folder " + folder + " does not exist; create it first (mkdir -p " +
                     folder + ")");
  }
  if (!S_ISDIR(folder_st.st_mode)) {
    throw InputError(head + folder + " is a file, not a folder; name a file in a folder");
  }
  CheckNotKernel(head, folder);
  if (!Writable(folder)) {
    throw InputError(head + "its folder " + folder +
                     " is not writable; name a file in a folder you can write");
  }
}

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
