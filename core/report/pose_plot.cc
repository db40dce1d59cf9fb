#include "rwhe/report/pose_plot.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <sstream>
#include <vector>

#include "rwhe/report/gnuplot.h"

namespace rwhe {
namespace {

// "x y z" of a datablock line.
std::string Point(const Vec3& p) {
  return GnuplotNumber(p.x()) + " " + GnuplotNumber(p.y()) + " " + GnuplotNumber(p.z());
}

// Appends the three axes of `frame` (length `len`, mm) to a vectors block.
void Axes(const Rigid& frame, double len, std::ostringstream* out) {
  static const char* const kColour[3] = {"0xd62728", "0x2ca02c", "0x1f77b4"};
  const Vec3 o = 1e3 * frame.translation();
  for (int a = 0; a < 3; ++a) {
    const Vec3 d = len * frame.rotation().col(a);
    *out << Point(o) << " " << Point(d) << " " << kColour[a] << "\n";
  }
}

// Everything in the robot's base frame. Eye-in-hand: A_i = base_from_tool,
// the camera at A_i X, the board at Z. Eye-to-hand: A_i = tool_from_base,
// X = base_from_cam, Z = tool_from_target: the board at inv(A_i) Z.
struct PoseFrames {
  std::vector<Rigid> tools, cams, boards;
  std::vector<Rigid> seen;  // the board as each view sees it through the robot and X
};

PoseFrames FramesInBase(const Problem& p, Setup setup, const Rigid& x, const Rigid& z) {
  const bool eye_in_hand = setup == Setup::kEyeInHand;
  PoseFrames f;
  for (const View& v : p.views) {
    const Rigid base_from_tool = eye_in_hand ? v.base_from_tool : v.base_from_tool.inverse();
    f.tools.push_back(base_from_tool);
    if (eye_in_hand) {
      f.cams.push_back(v.base_from_tool * x);
      f.seen.push_back(v.base_from_tool * x * v.cam_from_target);
    } else {
      f.boards.push_back(base_from_tool * z);
      f.seen.push_back(x * v.cam_from_target);
    }
  }
  if (eye_in_hand) f.boards.push_back(z);
  if (!eye_in_hand) f.cams.push_back(x);
  return f;
}

// The axes' length (mm), from the scene's size.
double AxisLength(const PoseFrames& f) {
  Eigen::AlignedBox3d box;
  box.extend(Vec3::Zero());
  for (const auto* set : {&f.tools, &f.cams, &f.boards}) {
    for (const Rigid& t : *set) box.extend(1e3 * t.translation());
  }
  const double extent = std::max(1.0, box.diagonal().norm());
  return 0.06 * extent;
}

// The frames' origins, one line each (mm).
std::string Origins(const std::vector<Rigid>& frames) {
  std::ostringstream out;
  for (const Rigid& t : frames) out << Point(1e3 * t.translation()) << "\n";
  return out.str();
}

// Rays to the image's corners (normalised, z = 1); a 4:3-ish stand-in
// without a camera.
std::vector<Vec3> ImageCornerRays(const std::optional<Camera>& camera) {
  if (!camera)
    return {Vec3(-0.5, -0.4, 1), Vec3(0.5, -0.4, 1), Vec3(0.5, 0.4, 1), Vec3(-0.5, 0.4, 1)};
  const Camera& cam = *camera;
  std::vector<Vec3> rays;
  for (const Vec2& px :
       {Vec2(0, 0), Vec2(cam.width, 0), Vec2(cam.width, cam.height), Vec2(0, cam.height)}) {
    rays.push_back(Vec3((px.x() - cam.cx()) / cam.fx(), (px.y() - cam.cy()) / cam.fy(), 1));
  }
  return rays;
}

// A pyramid per camera from its centre to the image's corners at `depth`.
std::string Frusta(const std::vector<Rigid>& cams, const std::vector<Vec3>& rays, double depth) {
  std::ostringstream frusta;
  for (const Rigid& c : cams) {
    const Vec3 o = 1e3 * c.translation();
    std::vector<Vec3> corners;
    for (const Vec3& ray : rays) corners.push_back(o + c.rotation() * (depth * ray));
    for (const Vec3& q : corners) frusta << Point(o) << "\n" << Point(q) << "\n\n";
    for (int k = 0; k <= 4; ++k) frusta << Point(corners[k % 4]) << "\n";
    frusta << "\n";
  }
  return frusta.str();
}

// The board's outline in its own frame (m): the bounding box of its corners,
// or a square of side `len` mm without a board.
std::vector<Vec3> BoardRim(const std::optional<BoardSpec>& board, double len) {
  if (!board) {
    const double s = len / 1e3;
    return {Vec3(0, 0, 0), Vec3(s, 0, 0), Vec3(s, s, 0), Vec3(0, s, 0)};
  }
  const BoardSpec& b = *board;
  Eigen::AlignedBox3d bb;
  for (int id = 0; id < b.NumCorners(); ++id) bb.extend(b.CornerPoint(id));
  return {bb.min(), Vec3(bb.max().x(), bb.min().y(), 0), bb.max(),
          Vec3(bb.min().x(), bb.max().y(), 0)};
}

std::string Outlines(const std::vector<Rigid>& boards, const std::vector<Vec3>& rim) {
  std::ostringstream outline;
  for (const Rigid& b : boards) {
    for (int k = 0; k <= 4; ++k) outline << Point(1e3 * (b * rim[k % 4])) << "\n";
    outline << "\n";
  }
  return outline.str();
}

// The two panels (perspective, from above) over the datablocks.
std::string PanelsScript(const std::string& title) {
  std::ostringstream g;
  g << "set view equal xyz\nset xyplane 0.05\nset grid\nset key off\nset ticslevel 0\n"
       "set xlabel 'x (mm)'\nset ylabel 'y (mm)'\nset zlabel 'z (mm)' rotate parallel\n";
  g << "set multiplot title " << GnuplotQuote(title) << "\n";
  const std::string plot =
      "splot $tools using 1:2:3 with linespoints lc rgb '#888888' pt 7 ps 0.4, $axes using "
      "1:2:3:4:5:6:7 with vectors nohead lw 2 lc rgb variable, $frusta using 1:2:3 with lines lc "
      "rgb '#1f77b4', $outline using 1:2:3 with lines lw 2 lc rgb '#000000', $seen using 1:2:3 "
      "with points pt 1 ps 0.8 lc rgb '#d62728'\n";
  g << "set origin 0,0\nset size 0.62,0.95\nset view 62,35,1.35\nset title 'perspective'\n" << plot;
  g << "set origin 0.6,0\nset size 0.4,0.95\nset view 0,0,1.2\nunset ztics\nunset zlabel\n"
       "set title 'from above (down the base z axis)'\n"
    << plot;
  g << "unset multiplot\n";
  return g.str();
}

std::string Datablock(const std::string& name, const std::string& lines) {
  return "$" + name + " << EOD\n" + lines + "EOD\n";
}

}  // namespace

std::string PosePlotPng(const Problem& p, Setup setup, const std::optional<BoardSpec>& board,
                        const Rigid& x, const Rigid& z, const std::string& title,
                        const std::string& what) {
  const PoseFrames f = FramesInBase(p, setup, x, z);
  const double len = AxisLength(f);
  std::ostringstream axes;
  Axes(Rigid::Identity(), 2 * len, &axes);
  for (const Rigid& c : f.cams) Axes(c, len, &axes);
  const std::string script =
      Datablock("axes", axes.str()) +
      Datablock("frusta", Frusta(f.cams, ImageCornerRays(p.camera), 1.5 * len)) +
      Datablock("outline", Outlines(f.boards, BoardRim(board, len))) +
      Datablock("tools", Origins(f.tools)) + Datablock("seen", Origins(f.seen)) +
      PanelsScript(title);
  return GnuplotPng(script, 1200, 620, what);
}

}  // namespace rwhe
