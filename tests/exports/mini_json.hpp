// A strict RFC 8259 JSON parser for the tests (no NaN, no trailing commas, no leading zeros,
// one value per text). Numbers keep their source text so tests can count decimals.
#pragma once

#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace hips::test {

struct JValue {
  enum Type { kNull, kBool, kNum, kStr, kArr, kObj } type = kNull;
  bool b = false;
  double n = 0.0;
  std::string s;  // string value, or the number's source text
  std::vector<JValue> a;
  std::vector<std::pair<std::string, JValue>> o;

  /// The member, or a shared null value when absent (never nullptr: tests chain get()).
  const JValue* get(const std::string& key) const {
    for (const auto& kv : o) {
      if (kv.first == key) return &kv.second;
    }
    return &missing();
  }
  bool has(const std::string& key) const {
    for (const auto& kv : o) {
      if (kv.first == key) return true;
    }
    return false;
  }
  static const JValue& missing() {
    static const JValue m;
    return m;
  }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& t) : t_(t) {}
  bool parse(JValue& v, std::string& err) {
    ws();
    if (!value(v, 0)) {
      err = err_ + " at offset " + std::to_string(i_);
      return false;
    }
    ws();
    if (i_ != t_.size()) {
      err = "trailing characters at offset " + std::to_string(i_);
      return false;
    }
    return true;
  }

 private:
  bool fail(const char* m) {
    if (err_.empty()) err_ = m;
    return false;
  }
  void ws() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\n' || t_[i_] == '\r' || t_[i_] == '\t'))
      ++i_;
  }
  bool lit(const char* w) {
    std::size_t k = 0;
    while (w[k]) {
      if (i_ + k >= t_.size() || t_[i_ + k] != w[k]) return false;
      ++k;
    }
    i_ += k;
    return true;
  }
  bool value(JValue& v, int depth) {
    if (depth > 64) return fail("nesting too deep");
    if (i_ >= t_.size()) return fail("unexpected end");
    const char c = t_[i_];
    if (c == '{') return object(v, depth);
    if (c == '[') return array(v, depth);
    if (c == '"') {
      v.type = JValue::kStr;
      return string(v.s);
    }
    if (lit("true")) {
      v.type = JValue::kBool;
      v.b = true;
      return true;
    }
    if (lit("false")) {
      v.type = JValue::kBool;
      v.b = false;
      return true;
    }
    if (lit("null")) {
      v.type = JValue::kNull;
      return true;
    }
    return number(v);
  }
  bool number(JValue& v) {
    const std::size_t s = i_;
    if (i_ < t_.size() && t_[i_] == '-') ++i_;
    if (i_ >= t_.size() || t_[i_] < '0' || t_[i_] > '9') return fail("bad value");
    if (t_[i_] == '0') {
      ++i_;
      if (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') return fail("leading zero");
    } else {
      while (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') ++i_;
    }
    if (i_ < t_.size() && t_[i_] == '.') {
      ++i_;
      const std::size_t f = i_;
      while (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') ++i_;
      if (i_ == f) return fail("digit expected after '.'");
    }
    if (i_ < t_.size() && (t_[i_] == 'e' || t_[i_] == 'E')) {
      ++i_;
      if (i_ < t_.size() && (t_[i_] == '+' || t_[i_] == '-')) ++i_;
      const std::size_t f = i_;
      while (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') ++i_;
      if (i_ == f) return fail("digit expected in exponent");
    }
    v.type = JValue::kNum;
    v.s = t_.substr(s, i_ - s);
    v.n = std::strtod(v.s.c_str(), nullptr);
    return true;
  }
  bool string(std::string& out) {
    ++i_;  // opening quote
    out.clear();
    while (i_ < t_.size()) {
      const char c = t_[i_++];
      if (c == '"') return true;
      if (static_cast<unsigned char>(c) < 0x20) return fail("control character in string");
      if (c == '\\') {
        if (i_ >= t_.size()) return fail("bad escape");
        const char e = t_[i_++];
        switch (e) {
          case '"': out += '"'; break;
          case '\\': out += '\\'; break;
          case '/': out += '/'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'n': out += '\n'; break;
          case 'r': out += '\r'; break;
          case 't': out += '\t'; break;
          case 'u': {
            if (i_ + 4 > t_.size()) return fail("bad \\u escape");
            unsigned code = 0;
            for (int k = 0; k < 4; ++k) {
              const char h = t_[i_++];
              code <<= 4;
              if (h >= '0' && h <= '9')
                code |= static_cast<unsigned>(h - '0');
              else if (h >= 'a' && h <= 'f')
                code |= static_cast<unsigned>(h - 'a' + 10);
              else if (h >= 'A' && h <= 'F')
                code |= static_cast<unsigned>(h - 'A' + 10);
              else
                return fail("bad hex digit");
            }
            if (code < 0x80)
              out += static_cast<char>(code);
            else
              out += '?';  // the tests only need ASCII
            break;
          }
          default: return fail("bad escape");
        }
      } else {
        out += c;
      }
    }
    return fail("unterminated string");
  }
  bool array(JValue& v, int depth) {
    v.type = JValue::kArr;
    ++i_;
    ws();
    if (i_ < t_.size() && t_[i_] == ']') {
      ++i_;
      return true;
    }
    for (;;) {
      JValue e;
      ws();
      if (!value(e, depth + 1)) return false;
      v.a.push_back(std::move(e));
      ws();
      if (i_ < t_.size() && t_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < t_.size() && t_[i_] == ']') {
        ++i_;
        return true;
      }
      return fail("',' or ']' expected");
    }
  }
  bool object(JValue& v, int depth) {
    v.type = JValue::kObj;
    ++i_;
    ws();
    if (i_ < t_.size() && t_[i_] == '}') {
      ++i_;
      return true;
    }
    for (;;) {
      ws();
      if (i_ >= t_.size() || t_[i_] != '"') return fail("member name expected");
      std::string key;
      if (!string(key)) return false;
      for (const auto& kv : v.o) {
        if (kv.first == key) return fail("duplicate member name");
      }
      ws();
      if (i_ >= t_.size() || t_[i_] != ':') return fail("':' expected");
      ++i_;
      ws();
      JValue e;
      if (!value(e, depth + 1)) return false;
      v.o.emplace_back(key, std::move(e));
      ws();
      if (i_ < t_.size() && t_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < t_.size() && t_[i_] == '}') {
        ++i_;
        return true;
      }
      return fail("',' or '}' expected");
    }
  }

  const std::string& t_;
  std::size_t i_ = 0;
  std::string err_;
};

inline bool parse_json(const std::string& text, JValue& v, std::string& err) {
  JsonParser p(text);
  return p.parse(v, err);
}

}  // namespace hips::test
