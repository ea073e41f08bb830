// The building's RFID deployment (formats.md section 2): one row per tag, keyed by EPC.
// Loading allocates (one vector of tags reserved from the file's line count, sorted through an
// index and permuted in place: memory ~ 210 bytes a tag); after load, lookups are
// allocation-free (sorted array + binary search). Files: regular files only, at most 256 MiB,
// lines of at most 4096 characters, an optional UTF-8 byte order mark; positions within
// 100 km (horizontal) and 1 km (vertical) of the origin, range and accuracy at most 10 km.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/estimation/types.hpp"
#include "firmware/rfid/geodetic.hpp"

namespace hips::rfid {

/// One deployed tag, in the world frame (local ENU, m).
// Members ordered for the least padding (208 bytes; the inline EPC is 126 of them).
struct Tag {
  Vec2 lobe_centre = Vec2::Zero();  ///< T_i: r/2 in front of the tag (the tag itself if omni)
  Vec3 pos = Vec3::Zero();    ///< mounting point, m, world ENU
  double facing_rad = 0.0;    ///< lobe direction, rad CCW from world +x (0 when omni)
  double range_m = 0.0;       ///< read range r, m
  double accuracy_m = 0.0;    ///< sigma of the position the tag vouches for, m (default r/2)
  double lobe_radius_m = 0.0;       ///< r/2 (r if omni)
  Epc epc;
  bool omni = true;           ///< facing_deg was empty
  int line = 0;                     ///< line in the source file, for messages
};

/// The tag map: tags sorted by EPC.
class TagMap {
 public:
  /// Index of the tag with this EPC, or -1. No allocation.
  int index_of(const Epc& epc) const;
  /// The tag with this EPC, or nullptr. No allocation.
  const Tag* find(const Epc& epc) const {
    const int i = index_of(epc);
    return i < 0 ? nullptr : &tags_[static_cast<std::size_t>(i)];
  }
  std::size_t size() const { return tags_.size(); }
  bool empty() const { return tags_.empty(); }
  const Tag& tag(std::size_t i) const { return tags_[i]; }
  const std::vector<Tag>& tags() const { return tags_; }
  /// True when the file carried `# origin:` (the geodetic form was or could be used).
  bool has_origin() const { return has_origin_; }
  const Geodetic& origin() const { return origin_; }

  /// Replaces the content (sorts by EPC). Returns false, naming the first duplicate, if an EPC
  /// repeats. Used by the loader and by tests that build maps in code.
  bool assign(std::vector<Tag> tags, std::string* err);
  void set_origin(const Geodetic& o) {
    origin_ = o;
    has_origin_ = true;
  }

 private:
  std::vector<Tag> tags_;
  Geodetic origin_{};
  bool has_origin_ = false;
};

/// Fills in lobe_centre and lobe_radius_m from pos, omni, facing_rad and range_m, and
/// accuracy_m = r/2 when it is not positive.
void finish_tag(Tag& t);

/// Builds a tag in code (tests, simulators): omni when facing_deg is NaN.
Tag make_tag(std::string_view epc_hex, double x, double y, double facing_deg, double range_m,
             double accuracy_m = 0.0);

/// Parses a tags.csv text. `name` is used in messages ("name:line:field: what").
/// Rows with a bad field are skipped and described in `warnings` (when given); the load fails
/// (returns false, reason in *err) when the header is unusable, an EPC repeats, or no valid
/// tag is left.
bool parse_tag_map(std::string_view text, std::string_view name, TagMap& out, std::string* err,
                   std::vector<std::string>* warnings = nullptr);

/// Reads and parses the file at `path` (see parse_tag_map).
bool load_tag_map(const std::string& path, TagMap& out, std::string* err,
                  std::vector<std::string>* warnings = nullptr);

}  // namespace hips::rfid
