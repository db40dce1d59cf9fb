// libFuzzer target: LoadDataset on a manifest of fuzzed bytes. The folder
// holds what valid manifests refer to (a pose file, camera files and small
// images named as in corpus/fuzz_manifest/*), so that inputs get past the
// first missing file into the readers of every block.
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "rwhe/dataset.h"

namespace {

void WriteFixtures() {
  static bool done = false;
  if (done) return;
  done = true;
  std::string poses;
  for (int i = 0; i < 3; ++i) poses += "1 0 0 0 0 1 0 0 0 0 1 0.5 0 0 0 1\n";
  rwhe_fuzz::WriteFixture("manifest", "poses.txt", poses);
  rwhe_fuzz::WriteFixture("manifest", "cam.txt", poses);
  rwhe_fuzz::WriteFixture("manifest", "quat.txt",
                          "0 0 0 0 0 0 1\n0.1 0 0 0 0 0 1\n0 0.1 0 0 0 0 1\n");
  rwhe_fuzz::WriteFixture("manifest", "camera.yaml",
                          "image_width: 80\nimage_height: 60\ncamera_matrix: {rows: 3, cols: 3, "
                          "data: [100, 0, 40, 0, 100, 30, 0, 0, 1]}\ndistortion_model: "
                          "plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [0, 0, "
                          "0, 0, 0]}\n");
  // Not decoded by LoadDataset: it only checks that the files are there.
  for (const char* name : {"a.png", "b.png", "c.png"}) {
    rwhe_fuzz::WriteFixture("manifest", name, "\x89PNG\r\n\x1a\n");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  WriteFixtures();
  const std::string path = rwhe_fuzz::WriteInput("manifest", "dataset.yaml", data, size);
  try {
    rwhe::LoadDataset(path);
  } catch (const rwhe::InputError& e) {
    rwhe_fuzz::Refused(e);  // a clear message for bad input: the expected outcome
  }
  return 0;
}
