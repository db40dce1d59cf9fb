// A calibration board to print (tools/make_board): the renderer's flat
// pattern (render.h, BoardPattern) sampled at the printer's resolution, and
// a PNG that carries that resolution.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "rwhe/dataset.h"

namespace rwhe {

// A board to print: black 0 and white 255 at `dpi` dots per inch, the
// printed pattern (PatternExtent) inside a white margin of `margin` metres.
// Pixel (c, r) takes the pattern's grey at its centre, target point
// (x0 - margin + (c + 0.5) / d, y0 - margin + (r + 0.5) / d) with d the dots
// per metre: no anti-aliasing, edges within half a dot of their place. The
// target frame's x runs right and y down the image (its z into the paper).
// Throws std::invalid_argument for a board that cannot be drawn, a dpi
// outside 50..2400 or an image of more than kMaxImagePixels.
cv::Mat RenderPrintableBoard(const BoardSpec& board, double dpi, double margin);

// PNG bytes of an 8-bit image with its physical resolution (a pHYs chunk of
// `dpi` in dots per metre) so that printing at actual size gives the board's
// sizes.
std::string EncodePngWithDpi(const cv::Mat& image, double dpi);

}  // namespace rwhe
