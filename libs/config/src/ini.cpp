#include "formsim/config/ini.h"

#include <mrpt/config/CConfigFileMemory.h>
#include <mrpt/config/config_parser.h>

#include <sys/stat.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <filesystem>
#include <map>
#include <sstream>

#include "formsim/core/error.h"
#include "formsim/core/files.h"
#include "formsim/core/parse.h"

namespace formsim::config {

namespace {
/// Removes a trailing "// comment" from a key = value line: a "//" at the
/// start of the value or after whitespace. (MRPT keeps the comment as the
/// value when the value itself is empty: "key = // note" reads "// note".)
std::string stripTrailingComment(const std::string& line) {
  const auto eq = line.find('=');
  if (eq == std::string::npos) return line;
  for (auto p = line.find("//", eq + 1); p != std::string::npos;
       p = line.find("//", p + 2)) {
    const std::string before = trim(line.substr(eq + 1, p - eq - 1));
    if (before.empty() || std::isspace(static_cast<unsigned char>(line[p - 1])))
      return line.substr(0, p);
  }
  return line;
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',' || std::isspace(static_cast<unsigned char>(c))) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}
/// `s` cut to `n` bytes (on a UTF-8 boundary) with an ellipsis when longer:
/// what error messages echo of a key, a name or a foreign line.
std::string shortText(const std::string& s, std::size_t n = 80) {
  if (s.size() <= n) return s;
  std::size_t cut = n;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return s.substr(0, cut) + "\u2026";
}

std::string firstLine(const std::string& s) {
  const auto nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

/// An MRPT exception's own message (its what() is a banner, "Message:
/// ...", "Location: ..." and a call stack); the first line otherwise.
std::string mrptMessage(const std::string& what) {
  std::istringstream is(what);
  std::string line;
  while (std::getline(is, line)) {
    const auto at = line.find("Message:");
    if (at != std::string::npos) return trim(line.substr(at + 8));
  }
  return firstLine(what);
}

std::string at(const std::string& source, int line) {
  return source + ":" + std::to_string(line);
}

/// Line (1-based) of byte `pos` of `text`, counting LF and lone CR.
int lineOf(const std::string& text, std::size_t pos) {
  int line = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i)
    if (text[i] == '\n' ||
        (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] != '\n')))
      ++line;
  return line;
}

/// Offset of the first byte that is not part of valid UTF-8 (RFC 3629: no
/// overlong forms, no surrogates, at most U+10FFFF), or npos.
std::size_t invalidUtf8(const std::string& s) {
  const auto* b = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned c = b[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len;
    unsigned lo = 0x80, hi = 0xBF;  // the second byte's range
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (i + len > n) return i;
    if (b[i + 1] < lo || b[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k)
      if ((b[i + k] & 0xC0) != 0x80) return i;
    i += len;
  }
  return std::string::npos;
}

// Bounds on what MRPT's config_parser expands (it has no bounds of its own).
constexpr std::size_t kMaxEvalChars = 1000;
constexpr int kMaxEvalNesting = 32;
constexpr std::size_t kMaxExpandedBytes = std::size_t{64} << 20;

bool isWordChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}

/// Checks each $eval{...} of a line: MRPT hands the text up to the first
/// '}' to exprtk, whose loops (repeat/until, while, for) could run for
/// ever, and whose recursive parser a deep nesting could overflow.
void checkEvals(const std::string& l, const std::string& where) {
  for (auto p = l.find("$eval{"); p != std::string::npos;
       p = l.find("$eval{", p + 6)) {
    const auto end = l.find('}', p);
    const std::string body = l.substr(
        p + 6, end == std::string::npos ? std::string::npos : end - p - 6);
    const std::string shown = "$eval{" + shortText(body) + "}";
    if (body.size() > kMaxEvalChars)
      throw InputError(where, "", "", shown,
                       "a $eval{...} expression of at most 1000 characters");
    int depth = 0;
    for (char c : body) {
      if (c == '(' || c == '[') ++depth;
      if (c == ')' || c == ']') --depth;
      if (depth > kMaxEvalNesting)
        throw InputError(where, "", "", shown,
                         "a $eval{...} expression nested at most 32 deep");
    }
    std::string word;
    for (std::size_t i = 0; i <= body.size(); ++i) {
      if (i < body.size() && isWordChar(body[i])) {
        word += static_cast<char>(
            std::tolower(static_cast<unsigned char>(body[i])));
        continue;
      }
      if (word == "repeat" || word == "until" || word == "while" ||
          word == "for" || word == "break" || word == "continue")
        throw InputError(where, "", "", shown,
                         "a $eval{...} expression without loops ('" + word +
                             "' is not allowed: formsim evaluates only plain "
                             "arithmetic at load time)");
      word.clear();
    }
  }
}

/// Where MRPT's parser fails in `text` (it says no line): the first line
/// that fails on its own, after the @define lines before it; the file if
/// none does.
std::string failingLine(const std::string& text, const std::string& source) {
  std::istringstream is(text);
  std::string line, defines;
  for (int n = 1; std::getline(is, line); ++n) {
    if (trim(line).rfind("@define", 0) == 0) {
      defines += line + '\n';
      continue;
    }
    if (line.find('$') == std::string::npos) continue;
    try {
      (void)mrpt::config::config_parser(defines + line + '\n');
    } catch (const std::exception&) {
      return source + ":" + std::to_string(n);
    }
  }
  return source;
}

std::string joinOptions(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}
}  // namespace

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

bool parseReal(const std::string& text, double& out) {
  return parseNumber(trim(text), out);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string formatReal(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// ------------------------------------------------------------ IniDocument --

struct IniDocument::Impl {
  mrpt::config::CConfigFileMemory cfg;
  std::set<std::pair<std::string, std::string>> consumed;  // lower-cased
  std::set<std::pair<std::string, std::string>> overridden;
  std::set<std::string> known;
  /// (section, key), lower-cased, in the order they first appear in the text.
  std::vector<std::pair<std::string, std::string>> order;
};

IniDocument::IniDocument() : impl_(std::make_unique<Impl>()) {}
IniDocument::IniDocument(IniDocument&&) noexcept = default;
IniDocument& IniDocument::operator=(IniDocument&&) noexcept = default;
IniDocument::~IniDocument() = default;

std::string readConfigText(const std::string& path) {
  // Only a regular file of bounded size is read: a FIFO would block the
  // open, a device such as /dev/zero never ends.
  using P = BoundedFile::Problem;
  BoundedFile f = readBoundedFile(path, kMaxConfigBytes);
  const auto error = [&](const std::string& expected) {
    return InputError(path, "", "", "", expected);
  };
  switch (f.problem) {
    case P::none:
      return std::move(f.text);
    case P::cannot_stat:
    case P::cannot_open:
      throw error(std::string("a readable .ini file (cannot open it: ") +
                  std::strerror(f.error) + ")");
    case P::not_regular:
      if (S_ISDIR(f.mode))
        throw error("a readable .ini file (this is a directory)");
      throw error("a regular .ini file (this is a device, FIFO or socket)");
    case P::too_large:
      throw error("an .ini file of at most 16 MiB (this one has " +
                  std::to_string(f.size) + " bytes)");
    case P::replaced:
      throw error("a regular .ini file");
    case P::cannot_read:
      break;
  }
  throw error(std::string("a readable .ini file (read failed: ") +
              std::strerror(f.error) + ")");
}

IniDocument IniDocument::fromFile(const std::string& path) {
  return fromString(readConfigText(path), path);
}

IniDocument IniDocument::fromString(const std::string& text,
                                    const std::string& source) {
  IniDocument doc;
  doc.source_ = source;
  // Bytes MRPT would misread: a NUL ends its text (the rest of the file
  // would silently fall back to defaults); a lone CR is no line end to
  // std::getline (the whole file would be one line).
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw InputError(at(source, lineOf(text, nul)), "", "", "",
                     "a text file (this line has a NUL byte)");
  if (const auto bad = invalidUtf8(text); bad != std::string::npos) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X",
                  static_cast<unsigned char>(text[bad]));
    throw InputError(at(source, lineOf(text, bad)), "", "", "",
                     std::string("valid UTF-8 text (this line has the byte ") +
                         hex + " that is not UTF-8)");
  }
  for (auto cr = text.find('\r'); cr != std::string::npos;
       cr = text.find('\r', cr + 1))
    if (cr + 1 == text.size() || text[cr + 1] != '\n')
      throw InputError(at(source, lineOf(text, cr)), "", "", "",
                       "LF or CRLF line endings (this line ends in a lone "
                       "CR, as old Mac files do)");

  // Reject lines that are neither blank, comment, directive, section nor
  // key = value: MRPT would silently ignore them.
  // Whole-line comments are blanked before MRPT sees the text (MRPT would
  // read a '//' line containing '=' as a key); line numbers are kept.
  // A value may go on over several lines, each but the last ending in '\'
  // (as in MRPT's own configs): they are joined into one line here, and
  // blank lines keep the line numbers of what follows.
  std::istringstream is(text);
  std::string raw, cleaned, joined, section;
  int lineno = 0, continued = 0, first_of_joined = 0;
  // Where each section and key was first seen (lower-cased, as MRPT
  // compares them): a second one would silently replace the first.
  std::map<std::string, int> section_line;
  std::map<std::pair<std::string, std::string>, int> key_line;
  // @define'd names and the length of their value, to bound what MRPT's
  // ${name} expansion produces.
  std::map<std::string, std::size_t> defines;
  std::size_t expanded = 0;
  while (std::getline(is, raw)) {
    ++lineno;
    std::string l = trim(raw);
    if (continued > 0 || (!l.empty() && l.back() == '\\')) {
      const bool more = !l.empty() && l.back() == '\\';
      if (continued == 0) first_of_joined = lineno;
      joined += ' ' + (more ? l.substr(0, l.size() - 1) : l);
      ++continued;
      if (more) continue;
      l = trim(joined);
      raw = l;
      joined.clear();
    } else {
      first_of_joined = lineno;
    }
    const int here = first_of_joined;
    const std::string where = at(source, here);
    const bool is_comment =
        !l.empty() && (l[0] == '#' || l[0] == ';' || l.rfind("//", 0) == 0);
    cleaned += is_comment ? std::string() : stripTrailingComment(raw);
    cleaned += '\n';
    for (; continued > 1; --continued) cleaned += '\n';
    continued = 0;
    if (l.empty() || is_comment) continue;
    const std::string code = trim(stripTrailingComment(l));
    checkEvals(code, where);
    if (code.find("$env{") != std::string::npos)
      throw InputError(where, "", "", shortText(l),
                       "no $env{...}: a config must not depend on the "
                       "environment (the same config and seed give the same "
                       "outputs, and summary.json records what was run); "
                       "write the value out, or @define it in the file");
    for (auto p = code.find("${"); p != std::string::npos;
         p = code.find("${", p + 2)) {
      const auto end = code.find('}', p);
      if (end == std::string::npos) break;  // MRPT reports it
      const auto it = defines.find(code.substr(p + 2, end - p - 2));
      if (it != defines.end()) expanded += it->second;
      if (expanded > kMaxExpandedBytes)
        throw InputError(where, "", "", shortText(l),
                         "at most 64 MiB of ${name} expansions in a file");
    }
    if (l[0] == '@') {
      // MRPT's only directive: "@define NAME VALUE" (VALUE may be empty).
      const bool define = l.rfind("@define", 0) == 0 &&
                          (l.size() == 7 || l[7] == ' ' || l[7] == '\t');
      if (!define)
        throw InputError(where, "", "", shortText(l),
                         "'@define NAME VALUE' (the only '@' directive)");
      const std::string rest = trim(l.substr(7));
      const auto sp = rest.find_first_of(" \t");
      const std::string name = rest.substr(0, sp);
      if (name.empty())
        throw InputError(where, "", "", shortText(l),
                         "'@define NAME VALUE': a name after @define");
      if (sp != std::string::npos &&
          rest.find("${" + name + "}", sp) != std::string::npos)
        throw InputError(where, "", "", shortText(l),
                         "'@define NAME VALUE' whose VALUE does not use "
                         "${" +
                             shortText(name) +
                             "} itself (MRPT would keep it as literal text)");
      defines[name] = l.size();
      continue;
    }
    if (l[0] == '[') {
      const auto close = l.find(']');
      if (close == std::string::npos)
        throw InputError(where, "", "", shortText(l),
                         "a section header '[name]'");
      section = lower(trim(l.substr(1, close - 1)));
      if (section.empty())
        throw InputError(where, "", "", shortText(l),
                         "a section name between '[' and ']'");
      const auto [it, fresh] = section_line.emplace(section, here);
      if (!fresh)
        throw InputError(where, shortText(section), "", "",
                         "each section once: [" + shortText(section) +
                             "] is already at line " +
                             std::to_string(it->second) +
                             " (merge the two, MRPT would mix them)");
      continue;
    }
    const auto eq = l.find('=');
    if (eq == std::string::npos)
      throw InputError(where, shortText(section), "", shortText(l),
                       "'key = value', a '[section]' or a comment");
    const std::string key = lower(trim(l.substr(0, eq)));
    if (key.empty())
      throw InputError(where, shortText(section), "", shortText(l),
                       "a key name before '='");
    const auto [it, fresh] =
        key_line.emplace(std::make_pair(section, key), here);
    if (!fresh)
      throw InputError(
          where, shortText(section), shortText(key), trim(l.substr(eq + 1)),
          "each key once per section: " + shortText(key) +
              " is already set at line " + std::to_string(it->second) +
              " (the last would silently win)");
    doc.impl_->order.emplace_back(section, key);
  }
  if (continued > 0)
    throw InputError(source + ":" + std::to_string(lineno), "", "",
                     shortText(trim(joined)),
                     "a value continued with '\\' to end on a later line "
                     "(the file ends)");
  try {
    doc.impl_->cfg.setContent(cleaned);
  } catch (const std::exception& e) {
    throw InputError(failingLine(cleaned, source), "", "", "",
                     std::string("a valid MRPT .ini file (") +
                         shortText(mrptMessage(e.what()), 200) + ")");
  }
  return doc;
}

void IniDocument::applyOverride(const std::string& spec) {
  const auto eq = spec.find('=');
  const std::string lhs = eq == std::string::npos ? spec : spec.substr(0, eq);
  const auto dot = lhs.rfind('.');
  if (eq == std::string::npos || dot == std::string::npos || dot == 0 ||
      dot + 1 == lhs.size())
    throw InputError("--set", "", "", shortText(spec), "SECTION.KEY=VALUE");
  const std::string section = trim(lhs.substr(0, dot));
  const std::string key = trim(lhs.substr(dot + 1));
  if (section.empty() || key.empty())
    throw InputError("--set", "", "", shortText(spec), "SECTION.KEY=VALUE");
  if (invalidUtf8(spec) != std::string::npos)
    throw InputError("--set", "", "", shortText(spec),
                     "SECTION.KEY=VALUE in valid UTF-8");
  for (const char c : spec)
    if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
      throw InputError("--set", "", "", shortText(spec),
                       "SECTION.KEY=VALUE without control characters");
  impl_->cfg.write(section, key, trim(spec.substr(eq + 1)));
  impl_->overridden.insert({lower(section), lower(key)});
}

bool IniDocument::hasSection(const std::string& section) const {
  return impl_->cfg.sectionExists(section);
}

std::vector<std::string> IniDocument::sections() const {
  std::vector<std::string> s;
  impl_->cfg.getAllSections(s);
  return s;
}

std::vector<std::string> IniDocument::keys(const std::string& section) const {
  std::vector<std::string> mrpt_keys;
  impl_->cfg.getAllKeys(section, mrpt_keys);
  const std::string sec = lower(section);
  const auto rank = [&](const std::string& k) {
    const auto& o = impl_->order;
    const auto it =
        std::find(o.begin(), o.end(), std::make_pair(sec, lower(k)));
    return static_cast<std::size_t>(it - o.begin());
  };
  std::stable_sort(mrpt_keys.begin(), mrpt_keys.end(),
                   [&](const std::string& a, const std::string& b) {
                     return rank(a) < rank(b);
                   });
  return mrpt_keys;
}

std::optional<std::string> IniDocument::take(const std::string& section,
                                             const std::string& key) {
  if (!impl_->cfg.keyExists(section, key)) return std::nullopt;
  impl_->consumed.insert({lower(section), lower(key)});
  return trim(impl_->cfg.read_string(section, key, ""));
}

std::string IniDocument::originOf(const std::string& section,
                                  const std::string& key) const {
  return impl_->overridden.count({lower(section), lower(key)}) ? "--set"
                                                               : source_;
}

void IniDocument::markKnown(const std::string& section) {
  impl_->known.insert(lower(section));
}

void IniDocument::checkAllConsumed(
    const std::vector<std::string>& known_sections) const {
  for (const auto& s : sections()) {
    if (!impl_->known.count(lower(s)))
      throw InputError(source_, s, "", "",
                       "a known section: unknown section [" + shortText(s) +
                           "] (known: " + joinOptions(known_sections) + ")");
    std::vector<std::string> keys;
    impl_->cfg.getAllKeys(s, keys);
    for (const auto& k : keys)
      if (!impl_->consumed.count({lower(s), lower(k)}))
        throw InputError(originOf(s, k), s, k,
                         trim(impl_->cfg.read_string(s, k, "")),
                         "a known key of [" + shortText(s) +
                             "]: unknown key (see config/reference.ini)");
  }
}

// -------------------------------------------------------------- IniLoader --

IniLoader::IniLoader(IniDocument& doc, std::string section)
    : doc_(doc), section_(std::move(section)) {}

void IniLoader::fail(const std::string& key, const std::string& value,
                     const std::string& expected) const {
  throw InputError(doc_.originOf(section_, key), section_, key, value,
                   expected);
}

void IniLoader::real(const char* key, double& value, const char* unit,
                     const char*, params::Range range) {
  const auto s = doc_.take(section_, key);
  if (!s) return;
  double v;
  const std::string what = std::string("a number [") + unit + "]";
  if (!parseReal(*s, v)) fail(key, *s, range.describe(what.c_str()));
  if (!range.contains(v)) fail(key, *s, range.describe(what.c_str()));
  value = v;
}

void IniLoader::integer(const char* key, std::int64_t& value, const char* unit,
                        const char*, params::Range range) {
  const auto s = doc_.take(section_, key);
  if (!s) return;
  const std::string what = std::string("an integer [") + unit + "]";
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s->c_str(), &end, 10);
  if (s->empty() || end != s->c_str() + s->size() || errno == ERANGE ||
      !range.contains(static_cast<double>(v)))
    fail(key, *s, range.describe(what.c_str()));
  value = v;
}

void IniLoader::flag(const char* key, bool& value, const char*) {
  const auto s = doc_.take(section_, key);
  if (!s) return;
  const std::string l = lower(*s);
  if (l == "true" || l == "1" || l == "yes" || l == "on")
    value = true;
  else if (l == "false" || l == "0" || l == "no" || l == "off")
    value = false;
  else
    fail(key, *s, "a boolean (true/false, 1/0, yes/no, on/off)");
}

void IniLoader::text(const char* key, std::string& value, const char*) {
  const auto s = doc_.take(section_, key);
  if (s) value = *s;
}

void IniLoader::choice(const char* key, std::string& value,
                       const std::vector<std::string>& options, const char*) {
  const auto s = doc_.take(section_, key);
  if (!s) return;
  if (std::find(options.begin(), options.end(), *s) == options.end())
    fail(key, *s, "one of: " + joinOptions(options));
  value = *s;
}

void IniLoader::realList(const char* key, std::vector<double>& value,
                         const char* unit, const char*) {
  const auto s = doc_.take(section_, key);
  if (!s) return;
  std::vector<double> out;
  for (const auto& tok : splitList(*s)) {
    double v;
    if (!parseReal(tok, v))
      fail(key, *s,
           std::string("a list of numbers [") + unit + "] ('" + tok +
               "' is not a number)");
    out.push_back(v);
  }
  value = std::move(out);
}

void IniLoader::textList(const char* key, std::vector<std::string>& value,
                         const char*) {
  const auto s = doc_.take(section_, key);
  if (s) value = splitList(*s);
}

// -------------------------------------------------------------- IniWriter --

void IniWriter::comment(const std::string& text) {
  std::istringstream is(text);
  std::string l;
  while (std::getline(is, l)) os_ << "// " << l << "\n";
}

void IniWriter::section(const std::string& name, const std::string& doc) {
  os_ << "\n";
  comment(doc);
  os_ << "[" << name << "]\n";
}

void IniWriter::line(const char* key, const std::string& value,
                     const std::string& unit, const std::string& doc) {
  std::string lhs = std::string(key) + " = " + value;
  if (lhs.size() < 32) lhs.resize(32, ' ');
  os_ << lhs << " // " << unit << " [" << value << "] " << doc << "\n";
}

void IniWriter::real(const char* key, double& value, const char* unit,
                     const char* doc, params::Range range) {
  std::string d = doc;
  if (std::isfinite(range.lo) || std::isfinite(range.hi))
    d += "; " + range.describe("valid:");
  line(key, formatReal(value), unit, d);
}

void IniWriter::integer(const char* key, std::int64_t& value, const char* unit,
                        const char* doc, params::Range range) {
  std::string d = doc;
  if (std::isfinite(range.lo) || std::isfinite(range.hi))
    d += "; " + range.describe("valid:");
  line(key, std::to_string(value), unit, d);
}

void IniWriter::flag(const char* key, bool& value, const char* doc) {
  line(key, value ? "true" : "false", "bool", doc);
}

void IniWriter::text(const char* key, std::string& value, const char* doc) {
  line(key, value, "text", doc);
}

void IniWriter::choice(const char* key, std::string& value,
                       const std::vector<std::string>& options,
                       const char* doc) {
  line(key, value, "one of " + joinOptions(options), doc);
}

void IniWriter::realList(const char* key, std::vector<double>& value,
                         const char* unit, const char* doc) {
  std::string s;
  for (size_t i = 0; i < value.size(); ++i)
    s += (i ? " " : "") + formatReal(value[i]);
  line(key, s, std::string("list of ") + unit, doc);
}

void IniWriter::textList(const char* key, std::vector<std::string>& value,
                         const char* doc) {
  std::string s;
  for (size_t i = 0; i < value.size(); ++i) s += (i ? " " : "") + value[i];
  line(key, s, "list of names", doc);
}

}  // namespace formsim::config
