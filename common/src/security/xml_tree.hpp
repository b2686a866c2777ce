#pragma once

// A small XML reader for the DDS Security documents (governance and permissions, OMG DDS
// Security 1.1 §9.4): elements, their text, comments, the prolog. Enough to check the
// documents `teleop pki init` writes and ones edited by hand; attributes are read and
// ignored (the documents use none we need), DTDs and CDATA are refused.

#include <memory>
#include <string>
#include <vector>

namespace teleop::security::detail {

struct XmlElement {
  std::string name;  // local name (a namespace prefix is dropped)
  std::string text;  // the element's own character data, trimmed, entities decoded
  std::vector<std::unique_ptr<XmlElement>> children;

  /// The children named n, in document order.
  std::vector<const XmlElement*> all(const std::string& n) const;
  /// The first child named n, or nullptr.
  const XmlElement* first(const std::string& n) const;
  /// The text of the first child named n, or "" if there is none.
  std::string child_text(const std::string& n) const;
};

/// Parses a document; throws std::runtime_error with the reason and the offset.
std::unique_ptr<XmlElement> parse_xml(const std::string& text);

}  // namespace teleop::security::detail
