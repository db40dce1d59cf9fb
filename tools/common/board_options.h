// The board flags that make_dataset and make_board share (--board, --cols,
// --rows, --square, ...): the manifest's board fields (datasets/README.md),
// each type's default where a value is not given (rwhe::BoardRequest).
//
//   rwhe_tools::BoardFlags flags;
//   flags.Add(app);
//   ... Parse ...
//   const rwhe::BoardSpec board = flags.Make();   // then board.Check()
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "rwhe/dataset.h"
#include "rwhe/sim/simulator.h"

namespace rwhe_tools {

struct BoardFlags {
  rwhe::BoardRequest request;
  std::string type = "chessboard";

  void Add(CLI::App& app) {
    app.add_option("--board", type, "board type: chessboard, charuco or apriltag")
        ->check(CLI::IsMember(rwhe::BoardSpec::Types()));
    app.add_option("--cols", request.cols,
                   "along x: inner corners (chessboard, default 9), squares (charuco, 7), tags "
                   "(apriltag, 4)");
    app.add_option("--rows", request.rows,
                   "along y: inner corners (chessboard, default 6), squares (charuco, odd, 5), "
                   "tags (apriltag, 3)");
    app.add_option("--square", request.square,
                   "square side, m (default: chessboard 0.03, charuco 0.04)");
    app.add_option("--marker", request.marker,
                   "charuco: marker side, m (default 0.75 of --square)");
    app.add_option("--dictionary", request.dictionary, "charuco: ArUco dictionary (OpenCV's name)");
    app.add_option("--family", request.family,
                   "apriltag: tag36h11, tag25h9, tag16h5 or tagStandard41h12");
    app.add_option("--tag-size", request.tag_size,
                   "apriltag: side of the detected square, m (default 0.05; datasets/README.md)");
    app.add_option("--tag-spacing", request.tag_spacing,
                   "apriltag: gap between neighbouring tags' squares, m (default 0.3 of "
                   "--tag-size)");
    app.add_option("--first-id", request.first_id, "apriltag: id of the top-left tag");
  }

  // The board asked for (not checked: BoardSpec::Check says what is wrong).
  rwhe::BoardSpec Make() {
    rwhe::ParseBoardType(type, &request.type);  // one of BoardSpec::Types(): CLI::IsMember
    return request.Make();
  }
};

}  // namespace rwhe_tools
