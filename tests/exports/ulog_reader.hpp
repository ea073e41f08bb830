// A minimal ULog reader for the tests, written from the PX4 file-format description: it decodes
// data messages from the 'F' format text alone, so it checks the writer rather than mirroring it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace hips::test {

struct UlogField {
  std::string type;  // base type, e.g. "float"
  int count = 1;     // array length (1 for scalars)
  std::string name;
};

struct UlogFile {
  uint8_t version = 0;
  uint64_t start_us = 0;
  bool flag_bits_first = false;
  std::size_t flag_bits_size = 0;
  std::map<std::string, std::string> info;  // key -> raw value bytes
  std::map<std::string, std::string> info_type;
  std::map<std::string, float> params;
  std::map<std::string, std::vector<UlogField>> formats;
  std::map<uint16_t, std::string> subscriptions;
  std::map<uint16_t, std::vector<std::string>> data;  // msg_id -> payloads without msg_id
  std::vector<std::pair<uint64_t, std::string>> logs;
  std::string error;
};

inline std::size_t ulog_type_size(const std::string& t) {
  if (t == "int8_t" || t == "uint8_t" || t == "bool" || t == "char") return 1;
  if (t == "int16_t" || t == "uint16_t") return 2;
  if (t == "int32_t" || t == "uint32_t" || t == "float") return 4;
  if (t == "int64_t" || t == "uint64_t" || t == "double") return 8;
  return 0;
}

inline uint64_t le(const std::string& b, std::size_t off, std::size_t n) {
  uint64_t v = 0;
  for (std::size_t i = 0; i < n; ++i)
    v |= static_cast<uint64_t>(static_cast<uint8_t>(b[off + i])) << (8 * i);
  return v;
}

inline std::vector<UlogField> parse_ulog_fields(const std::string& fields) {
  std::vector<UlogField> out;
  std::size_t s = 0;
  while (s < fields.size()) {
    const std::size_t e = fields.find(';', s);
    const std::string f = fields.substr(s, e == std::string::npos ? std::string::npos : e - s);
    s = e == std::string::npos ? fields.size() : e + 1;
    if (f.empty()) continue;
    const std::size_t sp = f.find(' ');
    UlogField u;
    std::string t = f.substr(0, sp);
    u.name = f.substr(sp + 1);
    const std::size_t br = t.find('[');
    if (br != std::string::npos) {
      u.count = std::stoi(t.substr(br + 1));
      t = t.substr(0, br);
    }
    u.type = t;
    out.push_back(u);
  }
  return out;
}

inline std::size_t ulog_record_size(const std::vector<UlogField>& fs) {
  std::size_t n = 0;
  for (const UlogField& f : fs) n += ulog_type_size(f.type) * static_cast<std::size_t>(f.count);
  return n;
}

/// Offset of a field in a packed record, or SIZE_MAX.
inline std::size_t ulog_offset(const std::vector<UlogField>& fs, const std::string& name) {
  std::size_t n = 0;
  for (const UlogField& f : fs) {
    if (f.name == name) return n;
    n += ulog_type_size(f.type) * static_cast<std::size_t>(f.count);
  }
  return SIZE_MAX;
}

inline float ulog_float(const std::string& rec, std::size_t off) {
  const uint32_t bits = static_cast<uint32_t>(le(rec, off, 4));
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

inline UlogFile read_ulog(const std::string& path) {
  UlogFile u;
  std::string b;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {  // stdio: GCC 12 -O3 flags streambuf
    char chunk[4096];
    std::size_t n;
    while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) b.append(chunk, n);
    std::fclose(f);
  }
  const char magic[7] = {0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35};
  if (b.size() < 16 || std::memcmp(b.data(), magic, 7) != 0) {
    u.error = "bad header";
    return u;
  }
  u.version = static_cast<uint8_t>(b[7]);
  u.start_us = le(b, 8, 8);
  std::size_t i = 16;
  bool first = true;
  while (i + 3 <= b.size()) {
    const std::size_t size = static_cast<std::size_t>(le(b, i, 2));
    const char type = b[i + 2];
    if (i + 3 + size > b.size()) {
      u.error = "truncated message at " + std::to_string(i);
      return u;
    }
    const std::string m = b.substr(i + 3, size);
    if (type == 'B') {
      u.flag_bits_first = first;
      u.flag_bits_size = size;
    } else if (type == 'I' || type == 'P') {
      const std::size_t kl = static_cast<uint8_t>(m[0]);
      const std::string decl = m.substr(1, kl);
      const std::size_t sp = decl.find(' ');
      const std::string key = decl.substr(sp + 1), ktype = decl.substr(0, sp);
      const std::string val = m.substr(1 + kl);
      if (type == 'I') {
        u.info[key] = val;
        u.info_type[key] = ktype;
      } else if (ktype == "float" && val.size() == 4) {
        u.params[key] = ulog_float(val, 0);
      }
    } else if (type == 'F') {
      const std::size_t colon = m.find(':');
      u.formats[m.substr(0, colon)] = parse_ulog_fields(m.substr(colon + 1));
    } else if (type == 'A') {
      u.subscriptions[static_cast<uint16_t>(le(m, 1, 2))] = m.substr(3);
    } else if (type == 'D') {
      u.data[static_cast<uint16_t>(le(m, 0, 2))].push_back(m.substr(2));
    } else if (type == 'L') {
      u.logs.emplace_back(le(m, 1, 8), m.substr(9));
    }
    first = false;
    i += 3 + size;
  }
  if (i != b.size()) u.error = "trailing bytes";
  return u;
}

}  // namespace hips::test
