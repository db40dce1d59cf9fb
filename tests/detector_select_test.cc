// ResolveDetectorName (rwhe/detector.h, detector_select.cc): --detector
// against the board's type, for each of the three types. (scenarios/detectors_test.cc
// checks auto on each type and a fixture frontend that reads any board.)
#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>

#include "rwhe/detector.h"
#include "test_util.h"

using namespace rwhe;

TEST_CASE("ResolveDetectorName: each board type's frontend, or the fix naming the manifest",
          "[detector_select]") {
  for (const std::string type : {"chessboard", "charuco", "apriltag"}) {
    INFO(type);
    const BoardSpec board = rwhe_test::TestBoard(type);
    CHECK(ResolveDetectorName("auto", board, "lab/dataset.yaml") == type);
    CHECK(ResolveDetectorName(type, board, "lab/dataset.yaml") == type);
    // Another type's frontend, or a variant of it (name.variant), cannot read
    // the board: an InputError naming the manifest and both ways out.
    for (const std::string other : {"chessboard", "charuco", "apriltag"}) {
      if (other == type) continue;
      for (const std::string& asked : {other, other + ".variant"}) {
        INFO(asked);
        CHECK_INPUT_ERROR(ResolveDetectorName(asked, board, "lab/dataset.yaml"),
                          "--detector " + asked + " cannot read board.type '" + type +
                              "' in lab/dataset.yaml (use --detector auto or " + type + ")");
      }
    }
    // A variant of the board's own type that no plugin registered, or a name
    // of no board type: unknown, with the known frontends listed.
    for (const std::string& asked : {type + ".variant", std::string("lab.detector")}) {
      INFO(asked);
      CHECK_THROWS_AS(ResolveDetectorName(asked, board, "lab/dataset.yaml"), std::invalid_argument);
      CHECK_THROWS_WITH(ResolveDetectorName(asked, board, "lab/dataset.yaml"),
                        Catch::Contains("unknown detector '" + asked + "'") &&
                            Catch::Contains("apriltag, charuco, chessboard"));
    }
  }
}
