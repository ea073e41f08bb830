// A small XML 1.0 well-formedness checker and tree builder for the tests: one root element,
// matching end tags, quoted and unique attributes, only the five predefined entities and
// character references, comments and the XML declaration. No DTDs (none of our outputs has one).
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace hips::test {

struct XNode {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attrs;
  std::vector<std::unique_ptr<XNode>> children;
  std::string text;  // concatenated character data directly inside this element

  const std::string* attr(const std::string& k) const {
    for (const auto& kv : attrs) {
      if (kv.first == k) return &kv.second;
    }
    return nullptr;
  }
  /// The attribute's value, or "" when absent (use attr() to test presence).
  const std::string& at(const std::string& k) const {
    static const std::string empty;
    const std::string* v = attr(k);
    return v ? *v : empty;
  }
  /// The first child of that name, or a shared empty node (never nullptr: tests chain it).
  const XNode* child(const std::string& n) const {
    for (const auto& c : children) {
      if (c->name == n) return c.get();
    }
    static const XNode none;
    return &none;
  }
  bool has_child(const std::string& n) const {
    for (const auto& c : children) {
      if (c->name == n) return true;
    }
    return false;
  }
  std::vector<const XNode*> all(const std::string& n) const {
    std::vector<const XNode*> out;
    for (const auto& c : children) {
      if (c->name == n) out.push_back(c.get());
    }
    return out;
  }
};

class XmlParser {
 public:
  explicit XmlParser(const std::string& t) : t_(t) {}

  std::unique_ptr<XNode> parse(std::string& err) {
    if (t_.compare(0, 5, "<?xml") == 0) {
      const std::size_t e = t_.find("?>");
      if (e == std::string::npos) return fail(err, "unterminated XML declaration");
      decl_ = t_.substr(0, e + 2);
      i_ = e + 2;
    }
    misc();
    if (i_ >= t_.size() || t_[i_] != '<') return fail(err, "root element expected");
    auto root = element(err);
    if (!root) return nullptr;
    misc();
    if (i_ != t_.size()) return fail(err, "content after the root element");
    return root;
  }
  const std::string& declaration() const { return decl_; }

 private:
  std::unique_ptr<XNode> fail(std::string& err, const std::string& m) {
    if (err.empty()) err = m + " at offset " + std::to_string(i_);
    return nullptr;
  }
  static bool name_char(char c, bool first) {
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':';
    return first ? alpha : (alpha || (c >= '0' && c <= '9') || c == '-' || c == '.');
  }
  void ws() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\n' || t_[i_] == '\r' || t_[i_] == '\t'))
      ++i_;
  }
  void misc() {
    for (;;) {
      ws();
      if (t_.compare(i_, 4, "<!--") == 0) {
        const std::size_t e = t_.find("-->", i_ + 4);
        i_ = e == std::string::npos ? t_.size() : e + 3;
        continue;
      }
      return;
    }
  }
  bool name(std::string& out) {
    const std::size_t s = i_;
    if (i_ >= t_.size() || !name_char(t_[i_], true)) return false;
    ++i_;
    while (i_ < t_.size() && name_char(t_[i_], false)) ++i_;
    out = t_.substr(s, i_ - s);
    return true;
  }
  bool chars(char stop, std::string& out, std::string& err) {
    while (i_ < t_.size() && t_[i_] != stop && !(stop == '<' && t_[i_] == '<')) {
      const char c = t_[i_];
      if (c == '<') {
        err = "'<' in attribute value at offset " + std::to_string(i_);
        return false;
      }
      if (c == '&') {
        const std::size_t semi = t_.find(';', i_);
        if (semi == std::string::npos) {
          err = "unterminated entity";
          return false;
        }
        const std::string ent = t_.substr(i_ + 1, semi - i_ - 1);
        if (ent == "amp")
          out += '&';
        else if (ent == "lt")
          out += '<';
        else if (ent == "gt")
          out += '>';
        else if (ent == "quot")
          out += '"';
        else if (ent == "apos")
          out += '\'';
        else if (!ent.empty() && ent[0] == '#')
          out += '?';
        else {
          err = "unknown entity &" + ent + "; at offset " + std::to_string(i_);
          return false;
        }
        i_ = semi + 1;
        continue;
      }
      out += c;
      ++i_;
    }
    return true;
  }
  std::unique_ptr<XNode> element(std::string& err) {
    ++i_;  // '<'
    auto n = std::make_unique<XNode>();
    if (!name(n->name)) return fail(err, "element name expected");
    for (;;) {
      const std::size_t before = i_;
      ws();
      if (i_ >= t_.size()) return fail(err, "unterminated start tag");
      if (t_.compare(i_, 2, "/>") == 0) {
        i_ += 2;
        return n;
      }
      if (t_[i_] == '>') {
        ++i_;
        break;
      }
      if (i_ == before) return fail(err, "space expected between attributes");
      std::string an;
      if (!name(an)) return fail(err, "attribute name expected");
      if (n->attr(an) != nullptr) return fail(err, "duplicate attribute " + an);
      ws();
      if (i_ >= t_.size() || t_[i_] != '=') return fail(err, "'=' expected");
      ++i_;
      ws();
      if (i_ >= t_.size() || (t_[i_] != '"' && t_[i_] != '\''))
        return fail(err, "quoted value expected");
      const char q = t_[i_++];
      std::string v;
      if (!chars(q, v, err)) return nullptr;
      if (i_ >= t_.size()) return fail(err, "unterminated attribute value");
      ++i_;
      n->attrs.emplace_back(an, v);
    }
    for (;;) {
      if (!chars('<', n->text, err)) return nullptr;
      if (i_ >= t_.size()) return fail(err, "unterminated element " + n->name);
      if (t_.compare(i_, 4, "<!--") == 0) {
        const std::size_t e = t_.find("-->", i_ + 4);
        if (e == std::string::npos) return fail(err, "unterminated comment");
        i_ = e + 3;
        continue;
      }
      if (t_.compare(i_, 2, "</") == 0) {
        i_ += 2;
        std::string en;
        if (!name(en) || en != n->name)
          return fail(err, "end tag does not match <" + n->name + ">");
        ws();
        if (i_ >= t_.size() || t_[i_] != '>') return fail(err, "'>' expected");
        ++i_;
        return n;
      }
      auto c = element(err);
      if (!c) return nullptr;
      n->children.push_back(std::move(c));
    }
  }

  const std::string t_;  // a copy: callers often pass a temporary (os.str())
  std::size_t i_ = 0;
  std::string decl_;
};

}  // namespace hips::test
