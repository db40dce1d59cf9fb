// Sub-pixel chessboard corners by fitting a blurred X-junction model to the
// image intensities around each corner.
//
// cv::cornerSubPix finds the point where the image gradients around it are
// orthogonal to the lines through it, on a bilinearly interpolated window.
// On clean images its error is set by the estimator, not the image: on
// CS_synthetic_3 (noise-free Blender renders, 8-bit) its corners are
// 0.040 px rms from the exact projections. Fitting the intensities with a
// model of the corner itself,
//
//   v(p) = m + g . d + A (1 + h . d) erf(d1(p) / s) erf(d2(p) / s),  d = p - c,
//
// d1, d2 the signed distances of p to the two board lines through the
// corner c, s the blur, A the contrast, g and h the local shading of the
// level and of the contrast, lands 0.012 px from them; in linear light (the
// pixel values raised to gamma ~2.2, undoing the sRGB-like encoding of the
// render) 0.008 px. The junction part is point-symmetric about c, as an
// imaged X-junction is under any symmetric blur and any pointwise tone
// curve, so its misfit (erf d1 erf d2 is exact only for perpendicular
// lines) does not move c to first order.
//
//   XJunctionFit fit = FitXJunction(gray8, GammaCurve(2.2), start, row_dir, col_dir, radius);
//   if (fit.ok) corner = fit.corner;
//
// or, for all corners of an image, RefineXJunctions.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <vector>

namespace rwhe {

struct XJunctionFit {
  bool ok = false;
  cv::Point2d corner;
  double blur = 0.0;      // s, pixels
  double contrast = 0.0;  // |A|, in the image's units
  // Misfit: the rms residual over the window divided by the contrast.
  double relative_rms = 0.0;
  int iterations = 0;
};

// A tone curve as a table over the 8-bit values: the intensity fitted for
// each pixel value.
using ToneCurve = std::array<double, 256>;

// (v / 255)^gamma: gamma ~2.2 undoes an sRGB-like encoding, 1 keeps the values.
ToneCurve GammaCurve(double gamma);

// gray8: one channel, 8 bits; its pixels are fitted through tone.
// start: the corner to refine; dir1, dir2: directions of the two board lines
// through it in the image (towards the neighbouring corners of its row and
// its column); radius: of the disc of pixels fitted, below half the imaged
// square so that no neighbouring corner enters it. Fails (ok = false) when
// the disc leaves the image, the fit does not converge, the corner would
// move by more than a quarter of the radius, the contrast is under a
// thousandth of full scale, or the model leaves a misfit of a fifth of the
// contrast or more (no X-junction there: a flat patch, an occluder, a
// glare); CS_synthetic_3's corners leave about 0.02.
XJunctionFit FitXJunction(const cv::Mat& gray8, const ToneCurve& tone, const cv::Point2d& start,
                          const cv::Point2d& dir1, const cv::Point2d& dir2, double radius);

// The frontends' disc: this fraction of the local imaged square (below
// half a square, so that no neighbouring corner enters it), at most this
// many pixels. On CS_synthetic_3 the corners' rms error falls from
// 0.0178 px at 0.2 to 0.0124 px at 0.45 (in 8-bit units; 0.008 px in linear
// light); the cap bounds the work on close-up boards.
constexpr double kXJunctionWindowFraction = 0.45;
constexpr double kXJunctionMaxRadius = 20.0;

// Where to fit one corner: the board lines' directions and the disc radius
// (see FitXJunction); radius 0 leaves the corner alone.
struct XJunctionStart {
  cv::Point2d dir1, dir2;
  double radius = 0.0;
};

// Refines the corners of one 8-bit image in place, starts[k] for corners[k];
// a corner whose fit fails keeps its value. The tone curve is chosen per
// image: of the gammas 1.0 (a linear camera), 1.5, 2.2 (sRGB-like encoding:
// renders, most consumer cameras) and 2.8, the one whose fits leave the
// least relative misfit on every max(1, n / 12)-th of the n corners (12 or
// 13 of them on a larger board; on CS_synthetic_3 the misfit is lowest at
// 2.2, and so is the corner error). Those corners are fitted through 2.2
// from their starts and through the other curves from those fits; the
// other corners' fits start from the median blur of the chosen curve's.
// On kuka_1 (30 images, 14280 corners, one thread; bench_xjunction) this
// takes 0.58-0.63x the CPU of the fit before issue 23 (medians of about
// 315 against 505-545 ms, the machine loaded), on CS_synthetic_3 about
// 0.65x (73 against 110 ms); the corners move by at most 0.0016 px
// (kuka_1), 0.0006 px (kuka_3) and 0.00014 px (CS_synthetic_3, whose rms
// error against the truth stays 0.00768 px).
// Returns the number of corners refined (0 for an image that is not 8-bit
// single-channel: such images keep their corners).
int RefineXJunctions(const cv::Mat& gray8, const std::vector<XJunctionStart>& starts,
                     std::vector<cv::Point2f>* corners);

}  // namespace rwhe
