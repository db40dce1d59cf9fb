// libFuzzer target: ReadCameraFile on fuzzed bytes (OpenCV FileStorage YAML
// and XML, ROS YAML, ViSP XML: the reader tells them apart by content). An
// accepted camera must pass Camera::CheckModel.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = rwhe_fuzz::WriteInput("camera_file", "camera.yaml", data, size);
  try {
    rwhe::KnownCamera kc = rwhe::ReadCameraFile(path);
    if (kc.camera.width == 0) kc.camera.width = 1;
    if (kc.camera.height == 0) kc.camera.height = 1;
    if (!kc.camera.CheckModel().empty()) __builtin_trap();  // accepted yet unusable
  } catch (const rwhe::InputError& e) {
    rwhe_fuzz::Refused(e);  // a clear message for bad input: the expected outcome
  }
  return 0;
}
