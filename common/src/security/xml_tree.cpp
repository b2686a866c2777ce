#include "xml_tree.hpp"

#include <cctype>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::security::detail {
namespace {

class Parser {
 public:
  explicit Parser(const std::string& s) : s_(s) {}

  std::unique_ptr<XmlElement> document() {
    skip_misc();
    if (!at("<")) fail("expected the root element");
    auto root = element(0);
    skip_misc();
    if (pos_ != s_.size()) fail("text after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw InputError("XML: " + why + " (at byte " + std::to_string(pos_) + ")");
  }
  bool at(const char* t) const {
    return s_.compare(pos_, std::char_traits<char>::length(t), t) == 0;
  }
  void skip_ws() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void skip_past(const char* end) {
    const std::size_t e = s_.find(end, pos_);
    if (e == std::string::npos) fail(std::string("no closing ") + end);
    pos_ = e + std::char_traits<char>::length(end);
  }
  // Whitespace, comments and processing instructions (the <?xml ...?> prolog).
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (at("<?")) {
        skip_past("?>");
      } else if (at("<!--")) {
        skip_past("-->");
      } else if (at("<!")) {
        fail("DTDs and CDATA sections are not supported");
      } else {
        return;
      }
    }
  }
  std::string name() {
    const std::size_t b = pos_;
    while (pos_ < s_.size() &&
           (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_' ||
            s_[pos_] == '-' || s_[pos_] == '.' || s_[pos_] == ':'))
      ++pos_;
    if (pos_ == b) fail("expected a name");
    return s_.substr(b, pos_ - b);
  }
  static std::string local(const std::string& n) {
    const std::size_t c = n.rfind(':');
    return c == std::string::npos ? n : n.substr(c + 1);
  }
  std::string decode(const std::string& t) const {
    std::string out;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] != '&') {
        out += t[i];
        continue;
      }
      const std::size_t semi = t.find(';', i);
      if (semi == std::string::npos) fail("an unterminated entity");
      const std::string e = t.substr(i + 1, semi - i - 1);
      if (e == "lt")
        out += '<';
      else if (e == "gt")
        out += '>';
      else if (e == "amp")
        out += '&';
      else if (e == "quot")
        out += '"';
      else if (e == "apos")
        out += '\'';
      else
        fail("unknown entity &" + e + ";");
      i = semi;
    }
    return out;
  }
  static std::string trim(const std::string& t) {
    std::size_t b = 0, e = t.size();
    while (b < e && std::isspace(static_cast<unsigned char>(t[b]))) ++b;
    while (e > b && std::isspace(static_cast<unsigned char>(t[e - 1]))) --e;
    return t.substr(b, e - b);
  }

  std::unique_ptr<XmlElement> element(int depth) {
    if (depth > 64) fail("elements nested too deeply");
    ++pos_;  // '<'
    auto el = std::make_unique<XmlElement>();
    const std::string full = name();
    el->name = local(full);
    // Attributes: name="value" or name='value', skipped.
    for (;;) {
      skip_ws();
      if (at("/>")) {
        pos_ += 2;
        return el;
      }
      if (at(">")) {
        ++pos_;
        break;
      }
      (void)name();
      skip_ws();
      if (!at("=")) fail("expected = after an attribute name");
      ++pos_;
      skip_ws();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) fail("expected a quote");
      const char q = s_[pos_++];
      const std::size_t e = s_.find(q, pos_);
      if (e == std::string::npos) fail("an unterminated attribute value");
      pos_ = e + 1;
    }
    std::string text;
    for (;;) {
      if (pos_ >= s_.size()) fail("no closing tag for <" + full + ">");
      if (at("</")) {
        pos_ += 2;
        if (name() != full) fail("mismatched closing tag for <" + full + ">");
        skip_ws();
        if (!at(">")) fail("expected >");
        ++pos_;
        el->text = trim(decode(text));
        return el;
      }
      if (at("<!--")) {
        skip_past("-->");
      } else if (at("<?")) {
        skip_past("?>");
      } else if (at("<!")) {
        fail("DTDs and CDATA sections are not supported");
      } else if (at("<")) {
        el->children.push_back(element(depth + 1));
      } else {
        text += s_[pos_++];
      }
    }
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

}  // namespace

std::vector<const XmlElement*> XmlElement::all(const std::string& n) const {
  std::vector<const XmlElement*> v;
  for (const auto& c : children)
    if (c->name == n) v.push_back(c.get());
  return v;
}

const XmlElement* XmlElement::first(const std::string& n) const {
  for (const auto& c : children)
    if (c->name == n) return c.get();
  return nullptr;
}

std::string XmlElement::child_text(const std::string& n) const {
  const XmlElement* c = first(n);
  return c ? c->text : std::string();
}

std::unique_ptr<XmlElement> parse_xml(const std::string& text) { return Parser(text).document(); }

}  // namespace teleop::security::detail
