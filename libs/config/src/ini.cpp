#include "formsim/config/ini.h"

#include <mrpt/config/CConfigFileMemory.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formsim/core/error.h"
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

IniDocument IniDocument::fromFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path, "", "", "",
                     "a readable .ini file (this is a directory)");
  std::ifstream f(path, std::ios::binary);
  if (!f)
    throw InputError(path, "", "", "", "a readable .ini file (cannot open it)");
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad())
    throw InputError(path, "", "", "", "a readable .ini file (read failed)");
  return fromString(ss.str(), path);
}

IniDocument IniDocument::fromString(const std::string& text,
                                    const std::string& source) {
  IniDocument doc;
  doc.source_ = source;
  // Reject lines that are neither blank, comment, directive, section nor
  // key = value: MRPT would silently ignore them.
  // Whole-line comments are blanked before MRPT sees the text (MRPT would
  // read a '//' line containing '=' as a key); line numbers are kept.
  // A value may go on over several lines, each but the last ending in '\'
  // (as in MRPT's own configs): they are joined into one line here, and
  // blank lines keep the line numbers of what follows.
  std::istringstream is(text);
  std::string raw, cleaned, joined, section;
  int lineno = 0, continued = 0;
  while (std::getline(is, raw)) {
    ++lineno;
    std::string l = trim(raw);
    if (continued > 0 || (!l.empty() && l.back() == '\\')) {
      const bool more = !l.empty() && l.back() == '\\';
      joined += ' ' + (more ? l.substr(0, l.size() - 1) : l);
      ++continued;
      if (more) continue;
      l = trim(joined);
      raw = l;
      joined.clear();
    }
    const bool is_comment =
        !l.empty() && (l[0] == '#' || l[0] == ';' || l.rfind("//", 0) == 0);
    cleaned += is_comment ? std::string() : stripTrailingComment(raw);
    cleaned += '\n';
    for (; continued > 1; --continued) cleaned += '\n';
    continued = 0;
    if (l.empty() || is_comment || l[0] == '@') continue;
    if (l[0] == '[') {
      if (l.find(']') == std::string::npos)
        throw InputError(source + ":" + std::to_string(lineno), "", "", l,
                         "a section header '[name]'");
      section = lower(trim(l.substr(1, l.find(']') - 1)));
      continue;
    }
    if (l.find('=') == std::string::npos)
      throw InputError(source + ":" + std::to_string(lineno), "", "", l,
                       "'key = value', a '[section]' or a comment");
    doc.impl_->order.emplace_back(section,
                                  lower(trim(l.substr(0, l.find('=')))));
  }
  if (continued > 0)
    throw InputError(source + ":" + std::to_string(lineno), "", "",
                     trim(joined),
                     "a value continued with '\\' to end on a later line "
                     "(the file ends)");
  try {
    doc.impl_->cfg.setContent(cleaned);
  } catch (const std::exception& e) {
    throw InputError(source, "", "", "",
                     std::string("a valid MRPT .ini file (") + e.what() + ")");
  }
  return doc;
}

void IniDocument::applyOverride(const std::string& spec) {
  const auto eq = spec.find('=');
  const std::string lhs = eq == std::string::npos ? spec : spec.substr(0, eq);
  const auto dot = lhs.rfind('.');
  if (eq == std::string::npos || dot == std::string::npos || dot == 0 ||
      dot + 1 == lhs.size())
    throw InputError("--set", "", "", spec, "SECTION.KEY=VALUE");
  const std::string section = trim(lhs.substr(0, dot));
  const std::string key = trim(lhs.substr(dot + 1));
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
                       "a known section: unknown section [" + s +
                           "] (known: " + joinOptions(known_sections) + ")");
    std::vector<std::string> keys;
    impl_->cfg.getAllKeys(s, keys);
    for (const auto& k : keys)
      if (!impl_->consumed.count({lower(s), lower(k)}))
        throw InputError(originOf(s, k), s, k,
                         trim(impl_->cfg.read_string(s, k, "")),
                         "a known key of [" + s +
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
