// The AprilTag library's families that rwhe reads, for the code that links
// the library (apriltag::apriltag): the renderer (rwhe_sim), the AprilTag
// detector plugin and the tests. board.h's AprilTagFamilies() lists the same
// names with their code counts for the manifest checks, which need no
// library; a test checks that the two agree.
#pragma once

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace rwhe {

struct AprilTagFamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
  int bits_corrected;  // what the detector corrects: below half the minimum Hamming distance
};

inline const std::vector<AprilTagFamilyEntry>& AprilTagLibraryFamilies() {
  static const std::vector<AprilTagFamilyEntry> families{
      {"tag36h11", tag36h11_create, tag36h11_destroy, 2},
      {"tag25h9", tag25h9_create, tag25h9_destroy, 2},
      {"tag16h5", tag16h5_create, tag16h5_destroy, 1},
      {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy, 2},
  };
  return families;
}

// nullptr for a family rwhe does not read.
inline const AprilTagFamilyEntry* FindAprilTagFamily(const std::string& name) {
  for (const AprilTagFamilyEntry& f : AprilTagLibraryFamilies())
    if (name == f.name) return &f;
  return nullptr;
}

// Owns one family of the library for a scope.
class AprilTagFamilyHandle {
 public:
  explicit AprilTagFamilyHandle(const AprilTagFamilyEntry& entry)
      : entry_(&entry), family_(entry.create()) {}
  // Throws std::invalid_argument for a family rwhe does not read.
  explicit AprilTagFamilyHandle(const std::string& name)
      : AprilTagFamilyHandle(Checked(FindAprilTagFamily(name), name)) {}
  ~AprilTagFamilyHandle() { entry_->destroy(family_); }
  AprilTagFamilyHandle(const AprilTagFamilyHandle&) = delete;
  AprilTagFamilyHandle& operator=(const AprilTagFamilyHandle&) = delete;
  apriltag_family_t* get() const { return family_; }
  const AprilTagFamilyEntry& entry() const { return *entry_; }

 private:
  static const AprilTagFamilyEntry& Checked(const AprilTagFamilyEntry* e, const std::string& name) {
    if (!e) throw std::invalid_argument("unsupported AprilTag family '" + name + "'");
    return *e;
  }
  const AprilTagFamilyEntry* entry_;
  apriltag_family_t* family_;
};

}  // namespace rwhe
