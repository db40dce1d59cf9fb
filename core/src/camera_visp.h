// ViSP camera XML files, as vpXmlParserCamera::save writes them (internal
// to core/src).
#pragma once

#include <tinyxml2.h>

#include "camera_format.h"

namespace rwhe {
namespace camera_file {

// <root><camera> with a perspectiveProjWithDistortion or
// perspectiveProjWithoutDistortion <model>.
KnownCamera ReadVisp(const Reader& rd, const tinyxml2::XMLElement* root);

}  // namespace camera_file
}  // namespace rwhe
