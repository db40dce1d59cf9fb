// A quick count of the chessboard an image shows, whatever size the
// manifest gives: X-corner (saddle) candidates on a downscaled image, each
// checked by the grey levels on a small circle around it (four alternating
// sectors, opposite sectors alike), then grown into a grid of integer
// coordinates by stepping from corner to corner along the board lines. The
// largest grid gives the board's size in inner corners. Used to explain a
// miss (the manifest's size is wrong) and to skip OpenCV's slow failure on
// a board of another size.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace rwhe {

struct ChessboardGrid {
  // Extent of the largest grid of X-corners: `across` corners along the grid
  // direction nearer the image's x axis, `down` along the other.
  int across = 0;
  int down = 0;
  int corners = 0;  // X-corners in the grid (across * down when complete)
  // Cells of the grid whose inside is not one flat grey level (a white cell
  // holding an ArUco marker): a chessboard has none.
  int patterned_cells = 0;
  int cells = 0;  // cells checked
  // The grid reaches the image's edge: the board may go on out of view.
  bool clipped = false;
  std::vector<cv::Point2f> pixels;  // the grid's corners, full-resolution pixels

  bool Complete() const { return corners > 0 && corners == across * down; }
};

// The largest grid of X-corners in `gray` (8-bit, 1 or 3 channels), or an
// empty one (corners == 0). Works on a copy at most 1024 px on its long side.
ChessboardGrid FindChessboardGrid(const cv::Mat& gray);

}  // namespace rwhe
