#include "firmware/calibration/calibration_file.hpp"
#include "base/toml_file.hpp"

#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "base/text_file.hpp"
#include "base/text_writer.hpp"

#include <Eigen/LU>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace hips::calibration {
namespace {

// Collects the first error with its place; every check goes through here.
class Checker {
 public:
  explicit Checker(const std::string& name) : name_(name) {}
  bool fail(const toml::source_region& where, const std::string& key, const std::string& why) {
    if (err_.empty()) {
      err_ = name_ + ":" + std::to_string(where.begin.line) + ": " + key + ": " + why;
    }
    return false;
  }
  const std::string& error() const { return err_; }

  bool number(const toml::node& n, const std::string& key, double* out) {
    const auto v = n.value<double>();
    if (!(n.is_integer() || n.is_floating_point()) || !v)
      return fail(n.source(), key, "expected a number");
    if (!std::isfinite(*v)) return fail(n.source(), key, "must be finite");
    *out = *v;
    return true;
  }
  bool vec3(const toml::node& n, const std::string& key, Vec3* out) {
    const toml::array* a = n.as_array();
    if (!a || a->size() != 3) return fail(n.source(), key, "expected an array of 3 numbers");
    for (std::size_t i = 0; i < 3; ++i)
      if (!number((*a)[i], key + "[" + std::to_string(i) + "]", &(*out)(static_cast<int>(i))))
        return false;
    return true;
  }
  /// A vector whose every element lies in `range`.
  bool vec3_in(const toml::node& n, const std::string& key, const base::Range& range, Vec3* out) {
    if (!vec3(n, key, out)) return false;
    if (const std::string why = base::range_error(range, *out); !why.empty())
      return fail(n.source(), key, why);
    return true;
  }
  /// A correction matrix: finite, well conditioned (base::conditioning_error), det > 0.
  bool correction_matrix(const toml::node& n, const std::string& key, Mat3* out) {
    if (!mat3(n, key, out)) return false;
    if (const std::string why = base::conditioning_error(*out); !why.empty())
      return fail(n.source(), key, why);
    if (!(out->determinant() > 0.0))
      return fail(n.source(), key, "must have a positive determinant");
    return true;
  }
  bool mat3(const toml::node& n, const std::string& key, Mat3* out) {
    const toml::array* a = n.as_array();
    if (!a || a->size() != 3)
      return fail(n.source(), key, "expected a 3x3 matrix [[..], [..], [..]]");
    for (std::size_t i = 0; i < 3; ++i) {
      Vec3 row;
      if (!vec3((*a)[i], key + "[" + std::to_string(i) + "]", &row)) return false;
      out->row(static_cast<int>(i)) = row.transpose();
    }
    return true;
  }

 private:
  std::string name_;
  std::string err_;
};

// Checks that a table holds only the known keys.
bool only_keys(Checker& ck, const toml::table& t, const std::string& section,
               std::initializer_list<std::string_view> keys) {
  for (const auto& [k, v] : t) {
    bool known = false;
    for (auto kk : keys) known = known || k.str() == kk;
    if (!known)
      return ck.fail(k.source().begin.line ? k.source() : v.source(),
                     "[" + section + "] " + std::string(k.str()), "unknown key");
  }
  return true;
}

// The shortest of 15..17 significant digits that reads back as the same double.
std::string num(double v) {
  std::string s;
  for (int prec = 15; prec <= 17; ++prec) {
    s = base::format_string("%.*g", prec, v);
    if (std::strtod(s.c_str(), nullptr) == v) break;
  }
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // keep it a TOML float
  return s;
}
std::string vec(const Vec3& v) {
  return "[" + num(v(0)) + ", " + num(v(1)) + ", " + num(v(2)) + "]";
}
std::string mat(const Mat3& m) {
  return "[\n  " + vec(m.row(0).transpose()) + ",\n  " + vec(m.row(1).transpose()) + ",\n  " +
         vec(m.row(2).transpose()) + ",\n]";
}

// [hips-calibration]: the file's version, which this build must read.
bool read_head(Checker& ck, const toml::table& root, Calibration& c) {
  toml::source_region top{};
  top.begin.line = 1;
  top.begin.column = 1;
  const toml::table* head = root["hips-calibration"].as_table();
  if (!head) return ck.fail(top, "[hips-calibration]", "missing (not a calibration file?)");
  if (!only_keys(ck, *head, "hips-calibration", {"version", "device", "created_by", "note"}))
    return false;
  const toml::node* ver = head->get("version");
  if (!ver) return ck.fail(head->source(), "[hips-calibration] version", "missing");
  const auto vi = ver->value_exact<int64_t>();
  if (!vi) return ck.fail(ver->source(), "[hips-calibration] version", "expected an integer");
  if (*vi != kCalibrationFileVersion)
    return ck.fail(ver->source(), "[hips-calibration] version",
                   "unsupported version " + std::to_string(*vi) + " (this build reads " +
                       std::to_string(kCalibrationFileVersion) + ")");
  c.version = static_cast<int>(*vi);
  return true;
}

// A bias vector within `range` and a correction matrix, both required.
bool read_bias_and_matrix(Checker& ck, const toml::table& t, const std::string& section,
                          const char* bias_key, const base::Range& range, const char* matrix_key,
                          Vec3& bias, Mat3& matrix) {
  const toml::node* b = t.get(bias_key);
  const toml::node* m = t.get(matrix_key);
  const std::string at = "[" + section + "] ";
  if (!b) return ck.fail(t.source(), at + bias_key, "missing");
  if (!m) return ck.fail(t.source(), at + matrix_key, "missing");
  return ck.vec3_in(*b, at + bias_key, range, &bias) &&
         ck.correction_matrix(*m, at + matrix_key, &matrix);
}

bool read_accelerometer(Checker& ck, const toml::table& t, Calibration& c) {
  if (!only_keys(ck, t, "accelerometer", {"bias", "matrix"}) ||
      !read_bias_and_matrix(ck, t, "accelerometer", "bias", base::ranges::kAccelBias, "matrix",
                            c.accel.bias, c.accel.matrix))
    return false;
  if (!(c.accel.matrix.determinant() > 0.0) || c.accel.matrix.diagonal().minCoeff() <= 0.0)
    return ck.fail(t.get("matrix")->source(), "[accelerometer] matrix",
                   "must have a positive diagonal and determinant");
  c.accel.valid = true;
  return true;
}

bool read_gyroscope(Checker& ck, const toml::table& t, Calibration& c) {
  if (!only_keys(ck, t, "gyroscope", {"bias", "scale_error"})) return false;
  if (const toml::node* b = t.get("bias")) {
    if (!ck.vec3_in(*b, "[gyroscope] bias", base::ranges::kGyroBias, &c.gyro.bias)) return false;
    c.gyro.bias_valid = true;
  }
  if (const toml::node* s = t.get("scale_error")) {
    if (!ck.vec3(*s, "[gyroscope] scale_error", &c.gyro.scale_error)) return false;
    if (c.gyro.scale_error.cwiseAbs().maxCoeff() >= 0.5)
      return ck.fail(s->source(), "[gyroscope] scale_error", "must lie in (-0.5, 0.5)");
    c.gyro.scale_valid = true;
  }
  if (!c.gyro.bias_valid && !c.gyro.scale_valid)
    return ck.fail(t.source(), "[gyroscope]", "needs bias and/or scale_error");
  return true;
}

bool read_magnetometer(Checker& ck, const toml::table& t, Calibration& c) {
  if (!only_keys(ck, t, "magnetometer", {"hard_iron", "soft_iron", "field_ut"}) ||
      !read_bias_and_matrix(ck, t, "magnetometer", "hard_iron", base::ranges::kHardIron,
                            "soft_iron", c.mag.hard_iron, c.mag.soft_iron))
    return false;
  if (const toml::node* f = t.get("field_ut")) {
    if (!ck.number(*f, "[magnetometer] field_ut", &c.mag.field_ut)) return false;
    if (const std::string why = base::range_error(base::ranges::kFieldUt, c.mag.field_ut);
        !why.empty())
      return ck.fail(f->source(), "[magnetometer] field_ut", why);
  }
  c.mag.valid = true;
  return true;
}

bool read_walker(Checker& ck, const toml::table& t, Calibration& c) {
  if (!only_keys(ck, t, "walker", {"step_k", "activity_threshold"})) return false;
  if (const toml::node* k = t.get("step_k")) {
    if (!ck.number(*k, "[walker] step_k", &c.walker.step_k)) return false;
    if (!(c.walker.step_k > 0.0))
      return ck.fail(k->source(), "[walker] step_k", "must be positive");
    if (const std::string why = base::range_error(base::ranges::kStepK, c.walker.step_k);
        !why.empty())
      return ck.fail(k->source(), "[walker] step_k", why);
    c.walker.step_k_valid = true;
  }
  if (const toml::node* a = t.get("activity_threshold")) {
    if (!ck.number(*a, "[walker] activity_threshold", &c.walker.activity_threshold)) return false;
    if (!(c.walker.activity_threshold > 0.0))
      return ck.fail(a->source(), "[walker] activity_threshold", "must be positive");
    c.walker.activity_valid = true;
  }
  return true;
}

// The optional sections, read in this order after [hips-calibration].
struct Section {
  std::string_view name;
  bool (*read)(Checker&, const toml::table&, Calibration&);
};
constexpr Section kSections[] = {{"accelerometer", read_accelerometer},
                                 {"gyroscope", read_gyroscope},
                                 {"magnetometer", read_magnetometer},
                                 {"walker", read_walker}};

// Every top-level key is a known section, and a table.
bool known_sections(Checker& ck, const toml::table& root) {
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    bool known = key == "hips-calibration";
    for (const Section& sec : kSections) known = known || key == sec.name;
    if (!known) return ck.fail(k.source(), "[" + key + "]", "unknown section");
    if (!v.is_table()) return ck.fail(v.source(), key, "expected a table [" + key + "]");
  }
  return true;
}

}  // namespace

bool parse_calibration(std::string_view text, const std::string& name, Calibration* out,
                       std::string* err) {
  toml::table root;
  if (!base::parse_toml_text(base::strip_bom(text), name, root, err)) {
    if (err) base::clip_message(*err);
    return false;
  }
  Checker ck(name);
  Calibration c;
  bool ok = known_sections(ck, root) && read_head(ck, root, c);
  for (const Section& sec : kSections) {
    if (!ok) break;
    if (const toml::table* t = root[sec.name].as_table()) ok = sec.read(ck, *t, c);
  }
  if (!ok && err) *err = ck.error();
  if (ok) *out = c;
  return ok;
}

bool read_calibration(const std::string& path, Calibration* out, std::string* err) {
  std::string text;
  if (!base::read_text_file(path, base::TextFileLimits{}, text, err)) return false;
  return parse_calibration(text, path, out, err);
}

std::string format_calibration(const Calibration& c, const std::string& note) {
  std::string s = "# HIPS calibration file, format described in docs/calibration.md\n";
  if (!note.empty()) s += "# " + note + "\n";
  s += "[hips-calibration]\nversion = " + std::to_string(kCalibrationFileVersion) + "\n";
  if (c.accel.valid) {
    const AccelErrors e = accel_errors(c.accel.matrix);
    const std::string errors = base::format_string(
        "# scale error (ppm): %.0f %.0f %.0f; non-orthogonality yx zx zy (deg): "
        "%.4f %.4f %.4f\n",
        e.scale_error(0) * 1e6, e.scale_error(1) * 1e6, e.scale_error(2) * 1e6,
        e.nonorthogonality_rad(0) * kRadToDeg, e.nonorthogonality_rad(1) * kRadToDeg,
        e.nonorthogonality_rad(2) * kRadToDeg);
    s += "\n[accelerometer]\n# a_cal = matrix (a_raw - bias); bias in m/s^2\n";
    s += errors;
    s += "bias = " + vec(c.accel.bias) + "\n";
    s += "matrix = " + mat(c.accel.matrix) + "\n";
  }
  if (c.gyro.bias_valid || c.gyro.scale_valid) {
    s += "\n[gyroscope]\n# w_cal = (w_raw - bias) / (1 + scale_error); bias in rad/s\n";
    if (c.gyro.bias_valid) s += "bias = " + vec(c.gyro.bias) + "\n";
    if (c.gyro.scale_valid) s += "scale_error = " + vec(c.gyro.scale_error) + "\n";
  }
  if (c.mag.valid) {
    s += "\n[magnetometer]\n# m_cal = soft_iron (m_raw - hard_iron); hard_iron in uT\n";
    s += "hard_iron = " + vec(c.mag.hard_iron) + "\n";
    s += "soft_iron = " + mat(c.mag.soft_iron) + "\n";
    if (c.mag.field_ut > 0.0) s += "field_ut = " + num(c.mag.field_ut) + "\n";
  }
  if (c.walker.step_k_valid || c.walker.activity_valid) {
    s += "\n[walker]\n";
    if (c.walker.step_k_valid) s += "step_k = " + num(c.walker.step_k) + "  # m/(m/s^2)^0.25\n";
    if (c.walker.activity_valid)
      s += "activity_threshold = " + num(c.walker.activity_threshold) + "  # m^2/s^4\n";
  }
  return s;
}

bool write_calibration(const std::string& path, const Calibration& c, std::string* err,
                       const std::string& note) {
  const std::string text = format_calibration(c, note);
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) {
    if (err) *err = path + ": write failed: " + std::strerror(errno);
    std::remove(tmp.c_str());
    return false;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    if (err) *err = path + ": cannot replace: " + std::strerror(errno);
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

}  // namespace hips::calibration
