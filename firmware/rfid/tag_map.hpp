// The building's RFID deployment (docs/formats.md section 2): one row per tag, keyed by EPC.
// Loading allocates (one vector of tags reserved from the file's line count, sorted through an
// index and permuted in place: memory ~ 160 bytes a tag); after load, lookups are
// allocation-free (sorted array + binary search). Files: regular files only, at most 256 MiB,
// lines of at most 4096 characters, an optional UTF-8 byte order mark; positions within
// 100 km (horizontal) and 1 km (vertical) of the origin, range and accuracy at most 10 km.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "base/geodesy.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::rfid {

/// An EPC packed two hex digits a byte (63 bytes instead of Epc's 126), for tables that hold
/// many: the tag map. Orders as the hex text does; unused digits are kept zero.
struct PackedEpc {
  std::array<uint8_t, Epc::kMaxHex / 2> bytes{};
  uint8_t len = 0;  ///< hex digits

  /// Sets from text (the rules of Epc::assign); false (and empty) when it is not an EPC.
  bool assign(std::string_view text) {
    Epc e;
    const bool ok = e.assign(text);
    pack(e);
    return ok;
  }
  void pack(const Epc& e) {
    bytes.fill(0);
    len = e.len;
    for (std::size_t i = 0; i < len; ++i)
      bytes[i / 2] = static_cast<uint8_t>(bytes[i / 2] | digit(e.hex[i]) << (i % 2 ? 0 : 4));
  }
  Epc unpacked() const {
    static constexpr char kHex[] = "0123456789ABCDEF";
    Epc e;
    for (std::size_t i = 0; i < len; ++i) e.hex[i] = kHex[nibble(i)];
    e.len = len;
    e.hex[len] = '\0';
    return e;
  }
  /// <0, 0, >0 as the hex texts compare.
  int compare(const Epc& e) const {
    const std::size_t n = len < e.len ? len : e.len;
    for (std::size_t i = 0; i < n; ++i) {
      const int a = nibble(i), b = digit(e.hex[i]);
      if (a != b) return a < b ? -1 : 1;
    }
    return static_cast<int>(len) - static_cast<int>(e.len);
  }
  int compare(const PackedEpc& o) const {
    const std::size_t n = len < o.len ? len : o.len;
    const int c = std::memcmp(bytes.data(), o.bytes.data(), n / 2);
    if (c != 0) return c;
    if (n % 2 != 0 && nibble(n - 1) != o.nibble(n - 1)) return nibble(n - 1) - o.nibble(n - 1);
    return static_cast<int>(len) - static_cast<int>(o.len);
  }
  bool operator==(const PackedEpc& o) const { return len == o.len && bytes == o.bytes; }
  bool operator!=(const PackedEpc& o) const { return !(*this == o); }
  bool operator==(const Epc& e) const { return compare(e) == 0; }
  bool operator!=(const Epc& e) const { return compare(e) != 0; }
  /// Digit i (0..len-1) as 0..15.
  int nibble(std::size_t i) const { return i % 2 ? bytes[i / 2] & 0x0F : bytes[i / 2] >> 4; }

 private:
  static int digit(char c) { return c <= '9' ? c - '0' : c - 'A' + 10; }
};

/// One deployed tag, in the world frame (local ENU, m).
// Members ordered for the least padding (144 bytes; the packed EPC is 63 of them).
struct Tag {
  Vec2 lobe_centre = Vec2::Zero();  ///< T_i: r/2 in front of the tag (the tag itself if omni)
  Vec3 pos = Vec3::Zero();          ///< mounting point, m, world ENU
  double facing_rad = 0.0;          ///< lobe direction, rad CCW from world +x (0 when omni)
  double range_m = 0.0;             ///< read range r, m
  double accuracy_m = 0.0;          ///< sigma of the position the tag vouches for, m (default r/2)
  double lobe_radius_m = 0.0;       ///< r/2 (r if omni)
  PackedEpc epc;                    ///< unpacked() for the text
  bool omni = true;                 ///< facing_deg was empty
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
  const base::Geodetic& origin() const { return origin_; }

  /// Replaces the content (sorts by EPC). Returns false, naming the first duplicate, if an EPC
  /// repeats. Used by the loader and by tests that build maps in code.
  bool assign(std::vector<Tag> tags, std::string* err);
  void set_origin(const base::Geodetic& o) {
    origin_ = o;
    has_origin_ = true;
  }

 private:
  std::vector<Tag> tags_;
  base::Geodetic origin_{};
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
