// libFuzzer target: ReadPoseFile on fuzzed bytes, in every PoseFormat and
// both units.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "rwhe/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = rwhe_fuzz::WriteInput("pose_file", "poses.txt", data, size);
  for (rwhe::PoseFormat format : rwhe::PoseFormats()) {
    for (const char* units : {"m", "mm"}) {
      try {
        rwhe::ReadPoseFile(path, format, units);
      } catch (const rwhe::InputError& e) {
        rwhe_fuzz::Refused(e);  // a clear message for bad input: the expected outcome
      }
    }
  }
  return 0;
}
