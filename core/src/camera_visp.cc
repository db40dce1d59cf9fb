// ReadVisp (camera_visp.h): ViSP camera XML files.
#include "camera_visp.h"

#include <string>
#include <vector>

namespace rwhe {
namespace camera_file {

namespace {

// Text of <name> under e, or "" when absent.
std::string XmlText(const tinyxml2::XMLElement* e, const char* name) {
  const tinyxml2::XMLElement* c = e->FirstChildElement(name);
  return c && c->GetText() ? c->GetText() : "";
}

// Refuses a second <name> child of e for each of `names`: the reader takes
// the first, as vpXmlParserCamera does, so a second one would be ignored.
void CheckSingle(const Reader& rd, const tinyxml2::XMLElement* e, const std::string& where,
                 const std::vector<const char*>& names) {
  for (const char* name : names) {
    const tinyxml2::XMLElement* first = e->FirstChildElement(name);
    if (first && first->NextSiblingElement(name)) {
      rd.Fail(where + "/" + name,
              "given twice (lines " + std::to_string(first->GetLineNum()) + " and " +
                  std::to_string(first->NextSiblingElement(name)->GetLineNum()) +
                  "): only the first would be read; remove one");
    }
  }
}

struct VispCamera {
  std::string name;
  int width = 0, height = 0;
  const tinyxml2::XMLElement* element = nullptr;
};

double VispNumber(const Reader& rd, const tinyxml2::XMLElement* model, const std::string& where,
                  const char* name) {
  const std::string field = where + "/" + name;
  const tinyxml2::XMLElement* c = model->FirstChildElement(name);
  if (!c) rd.Fail(field, "missing (required)");
  return rd.Number(c->GetText() ? c->GetText() : "", field);
}

// Every <camera> of the file, its name and image size read.
std::vector<VispCamera> ReadVispCameras(const Reader& rd, const tinyxml2::XMLElement* root) {
  std::vector<VispCamera> cams;
  for (const tinyxml2::XMLElement* c = root->FirstChildElement("camera"); c;
       c = c->NextSiblingElement("camera")) {
    VispCamera vc;
    vc.element = c;
    CheckSingle(rd, c, "camera", {"name", "image_width", "image_height"});
    for (const tinyxml2::XMLElement* m = c->FirstChildElement("model"); m;
         m = m->NextSiblingElement("model")) {
      CheckSingle(rd, m, "camera/model", {"type", "px", "py", "u0", "v0", "kud", "kdu"});
    }
    vc.name = XmlText(c, "name");
    const std::string w = XmlText(c, "image_width"), h = XmlText(c, "image_height");
    if (!w.empty()) vc.width = rd.Size(rd.Number(w, "camera/image_width"), "camera/image_width");
    if (!h.empty()) {
      vc.height = rd.Size(rd.Number(h, "camera/image_height"), "camera/image_height");
    }
    cams.push_back(vc);
  }
  if (cams.empty()) rd.Fail("camera", "missing: expected <root><camera>...</camera></root>");
  return cams;
}

// The camera to read. Several <camera> entries (vpXmlParserCamera::save
// appends one per name and image size): the same name and size twice is
// taken as a repeat and the first used; different cameras or sizes cannot be
// told apart without a choice the user has to make, so they are refused.
const VispCamera& PickVispCamera(const Reader& rd, const std::vector<VispCamera>& cams,
                                 KnownCamera* kc) {
  for (size_t i = 1; i < cams.size(); ++i) {
    if (cams[i].name != cams[0].name || cams[i].width != cams[0].width ||
        cams[i].height != cams[0].height) {
      std::string list;
      for (const VispCamera& c : cams) {
        list += (list.empty() ? "" : ", ") + ("'" + c.name + "' ") + std::to_string(c.width) + "x" +
                std::to_string(c.height);
      }
      rd.Fail("camera", "the file holds " + std::to_string(cams.size()) + " cameras (" + list +
                            "); keep only the <camera> you mean in a copy of the file");
    }
  }
  if (cams.size() > 1) {
    kc->notes.push_back("ViSP file has " + std::to_string(cams.size()) +
                        " identical <camera> entries '" + cams[0].name + "'; the first was used");
  }
  return cams[0];
}

// The camera's perspective models: the first of each type (a fisheye model
// is noted and ignored; one alone, or another type, is refused).
struct VispModels {
  const tinyxml2::XMLElement* without = nullptr;  // perspectiveProjWithoutDistortion
  const tinyxml2::XMLElement* with = nullptr;     // perspectiveProjWithDistortion
};

VispModels FindVispModels(const Reader& rd, const VispCamera& vc, KnownCamera* kc) {
  VispModels models;
  bool fisheye = false;
  for (const tinyxml2::XMLElement* m = vc.element->FirstChildElement("model"); m;
       m = m->NextSiblingElement("model")) {
    const std::string type = XmlText(m, "type");
    if (type == "perspectiveProjWithoutDistortion") {
      if (!models.without) models.without = m;
    } else if (type == "perspectiveProjWithDistortion") {
      if (!models.with) models.with = m;
    } else if (type == "ProjWithKannalaBrandtDistortion") {
      fisheye = true;  // refused below unless a perspective model is there too
    } else {
      rd.Fail("camera/model/type",
              "'" + type +
                  "' is not a ViSP projection model; expected perspectiveProjWithoutDistortion "
                  "or perspectiveProjWithDistortion");
    }
  }
  if (!models.without && !models.with) {
    if (fisheye) {
      rd.Fail("camera/model/type",
              "ProjWithKannalaBrandtDistortion (fisheye) is not supported: rwhe's camera is the "
              "pinhole model with OpenCV's distortion; save the camera with "
              "perspectiveProjWithDistortion or perspectiveProjWithoutDistortion");
    }
    rd.Fail("camera/model",
            "missing: expected <model><type>perspectiveProjWithoutDistortion"
            "</type><px>..</px><py>..</py><u0>..</u0><v0>..</v0></model>");
  }
  if (fisheye) kc->notes.push_back("ViSP ProjWithKannalaBrandtDistortion model ignored");
  return models;
}

}  // namespace

KnownCamera ReadVisp(const Reader& rd, const tinyxml2::XMLElement* root) {
  KnownCamera kc;
  kc.format = "visp";
  const std::vector<VispCamera> cams = ReadVispCameras(rd, root);
  const VispCamera& vc = PickVispCamera(rd, cams, &kc);
  const VispModels models = FindVispModels(rd, vc, &kc);
  const tinyxml2::XMLElement* with = models.with;
  // Both models in one file are two separate fits of the same images
  // (vpXmlParserCamera::save adds the second <model> to the <camera> of the
  // same name and size, as the test shows). The one with distortion is the better
  // description of the raw images the hand-eye views come from, and rwhe's
  // Camera reproduces ViSP's projection with it exactly (kud -> k1, below),
  // so it is preferred; the pinhole-only fit is kept for the single-model case.
  const tinyxml2::XMLElement* model = with ? with : models.without;
  const std::string where =
      std::string("camera/model[") +
      (with ? "perspectiveProjWithDistortion" : "perspectiveProjWithoutDistortion") + "]";
  const double px = VispNumber(rd, model, where, "px");
  const double py = VispNumber(rd, model, where, "py");
  const double u0 = VispNumber(rd, model, where, "u0");
  const double v0 = VispNumber(rd, model, where, "v0");
  kc.camera = Camera::Make(vc.width, vc.height, px, py, u0, v0);
  if (with) {
    // ViSP 3.5 (vpMeterPixelConversion::convertPointWithDistortion) projects
    // u = u0 + px * x * (1 + kud * (x^2 + y^2)), v likewise: OpenCV's k1 = kud
    // with k2 = p1 = p2 = k3 = 0, exact for projection. kdu is ViSP's
    // approximate inverse (vpPixelMeterConversion, pixel -> metre), not a
    // further term of the model, so it is not used.
    const double kud = VispNumber(rd, model, where, "kud");
    VispNumber(rd, model, where, "kdu");  // checked for the message, not used
    kc.camera.dist = {kud, 0, 0, 0, 0};
    kc.notes.push_back(
        "ViSP kud/kdu model: kud taken as OpenCV k1 (ViSP's projection model); kdu, ViSP's "
        "approximate inverse, not used");
    if (models.without) {
      kc.notes.push_back(
          "ViSP file has both perspectiveProjWithoutDistortion and perspectiveProjWithDistortion; "
          "perspectiveProjWithDistortion used (the fit that models the lens of the raw images)");
    }
  }
  const Fields f{where + "/px,py,u0,v0", where + "/px",        where + "/py",
                 where + "/kud",         "camera/image_width", "camera/image_height"};
  Validate(rd, f, kc.camera);
  NoteSize(&kc, f);
  if (!vc.name.empty()) kc.notes.push_back("ViSP camera name '" + vc.name + "'");
  return kc;
}

}  // namespace camera_file
}  // namespace rwhe
