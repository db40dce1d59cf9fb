// Shared by the libFuzzer targets: each writes the input to a file in a
// private temporary folder ($TMPDIR or /tmp), calls one parser and lets
// anything but rwhe::InputError escape, so that libFuzzer reports it (an
// uncaught exception aborts; ASan and UBSan report the rest).
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

namespace rwhe_fuzz {

// The folder of this process: <TMPDIR>/rwhe_fuzz_<target>_<pid>, created
// once (and left for the next run to reuse; it holds a few small files).
inline const std::filesystem::path& Folder(const char* target) {
  static const std::filesystem::path dir = [target] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path d =
        std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
        (std::string("rwhe_fuzz_") + target + "_" + std::to_string(static_cast<long>(getpid())));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes the input as `name` in the folder; returns its path.
inline std::string WriteInput(const char* target, const std::string& name, const uint8_t* data,
                              size_t size) {
  const std::string path = (Folder(target) / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

// Writes a fixed helper file beside the input (once).
inline void WriteFixture(const char* target, const std::string& name, const std::string& text) {
  std::ofstream(Folder(target) / name, std::ios::binary | std::ios::trunc) << text;
}

// RWHE_FUZZ_VERBOSE=1 prints each InputError (to see what the seeds reach:
// fuzz_manifest corpus/fuzz_manifest/*).
inline void Refused(const std::exception& e) {
  static const bool verbose = std::getenv("RWHE_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
}

}  // namespace rwhe_fuzz
