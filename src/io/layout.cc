#include "io/layout.h"

#include <cctype>

#include "io/input_error.h"

namespace haulsim::io {
namespace {

[[noreturn]] void Fail(const std::string& layout, std::size_t pos, const std::string& what) {
  throw InputError("layout \"" + layout + "\": " + what + " at column " + std::to_string(pos + 1) +
                   " (expected terms like 2*HXD1 or 54W joined by '+')");
}

bool NameStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool NameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
}

}  // namespace

std::vector<LayoutTerm> ParseLayout(const std::string& s) {
  std::vector<LayoutTerm> out;
  std::size_t i = 0;
  auto skip = [&] {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  };
  skip();
  if (i == s.size()) Fail(s, i, "the layout is empty");
  for (;;) {
    LayoutTerm t;
    skip();
    if (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
      const std::size_t start = i;
      long count = 0;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
        count = count * 10 + (s[i] - '0');
        if (count > 100000) Fail(s, start, "count too large (allowed: 1 to 100000)");
        ++i;
      }
      if (count < 1) Fail(s, start, "count must be at least 1");
      t.count = static_cast<int>(count);
      skip();
      if (i < s.size() && s[i] == '*') {
        ++i;
        skip();
      }
    }
    if (i >= s.size() || !NameStart(s[i])) Fail(s, i, "expected a vehicle type name");
    const std::size_t start = i;
    while (i < s.size() && NameChar(s[i])) ++i;
    t.name = s.substr(start, i - start);
    out.push_back(t);
    skip();
    if (i == s.size()) break;
    if (s[i] != '+') Fail(s, i, std::string("unexpected '") + s[i] + "'");
    ++i;
    skip();
    if (i == s.size()) Fail(s, i, "a term must follow '+'");
  }
  return out;
}

std::string FormatLayout(const std::vector<LayoutTerm>& terms) {
  std::string out;
  for (std::size_t k = 0; k < terms.size(); ++k) {
    if (k) out += " + ";
    out += std::to_string(terms[k].count) + "*" + terms[k].name;
  }
  return out;
}

}  // namespace haulsim::io
