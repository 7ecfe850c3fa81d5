// Text for XML and HTML attributes and content (VTU part names, the visual report).
#pragma once

#include <string>

namespace simready::io {

/// \p s with &, <, > and " replaced by their character entities.
inline std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace simready::io
