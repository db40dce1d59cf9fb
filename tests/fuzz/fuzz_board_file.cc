// libFuzzer target: LoadBoardFile on fuzzed bytes; an accepted board must
// also describe itself and place its corners (what the detectors do next).
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "rwhe/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = rwhe_fuzz::WriteInput("board_file", "board.yaml", data, size);
  try {
    const rwhe::BoardSpec b = rwhe::LoadBoardFile(path);
    if (!b.Check().empty()) __builtin_trap();  // accepted yet invalid
    (void)b.Describe();
    const int n = b.NumCorners();
    if (n <= 0) __builtin_trap();
    (void)b.CornerPoint(0);
    (void)b.CornerPoint(n - 1);
  } catch (const rwhe::InputError& e) {
    rwhe_fuzz::Refused(e);  // a clear message for bad input: the expected outcome
  }
  return 0;
}
