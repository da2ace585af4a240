// formsim config: strict, typed loading of MRPT-style .ini files.
//
// Parsing is MRPT's (mrpt::config::CConfigFileMemory): sections, `//`
// comments, `@define`, `${var}` and `$eval{...}` work as in every MRPT app.
// On top of it formsim is strict: every key must be consumed by some Params
// description, every section must be known, values must parse completely
// and lie in range. Errors are InputError naming file, section, key, value
// and what was expected. MRPT treats section and key names
// case-insensitively; so does formsim.
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "formsim/core/params.h"

namespace formsim::config {

/// Largest config file read (a scenario, study or world .ini).
inline constexpr std::size_t kMaxConfigBytes = std::size_t{16} << 20;

/// The bytes of `path`, which must be a regular file of at most
/// kMaxConfigBytes: checked with stat() before opening (a device such as
/// /dev/zero or a FIFO is rejected without reading it) and opened without
/// blocking. Throws InputError(path, ...) saying what is wrong.
std::string readConfigText(const std::string& path);

/// An .ini document plus the record of which keys were consumed.
class IniDocument {
 public:
  /// Reads `path` (readConfigText()); throws InputError if it cannot be
  /// read.
  static IniDocument fromFile(const std::string& path);
  /// Parses `text`; `source` names it in error messages. Stricter than
  /// MRPT: InputError naming the source and line for a NUL byte, invalid
  /// UTF-8, a lone CR line ending (LF and CRLF are fine), a duplicate
  /// section or key within a section (naming both lines), a line that is
  /// not blank, a comment, '[section]', 'key = value' or '@define NAME
  /// VALUE', an empty key or a nameless @define; $eval{...} must be plain
  /// arithmetic (no repeat/while/for loops, at most 1000 characters and 32
  /// nesting levels) and ${name} expansions total at most 64 MiB.
  static IniDocument fromString(const std::string& text,
                                const std::string& source);

  IniDocument(IniDocument&&) noexcept;
  IniDocument& operator=(IniDocument&&) noexcept;
  ~IniDocument();

  /// Applies "SECTION.KEY=VALUE" (the section may itself contain dots; the
  /// key is what follows the last dot). Throws InputError on bad syntax.
  void applyOverride(const std::string& spec);

  const std::string& source() const { return source_; }
  bool hasSection(const std::string& section) const;
  /// Section names present in the document (lower-cased by MRPT).
  std::vector<std::string> sections() const;
  /// Keys of `section`, in the order they first appear in the text (keys
  /// only added by overrides come last). For sections whose keys are free
  /// (e.g. a sweep's grid); does not mark them consumed.
  std::vector<std::string> keys(const std::string& section) const;

  /// The raw value, or nullopt if absent. Marks the key consumed.
  std::optional<std::string> take(const std::string& section,
                                  const std::string& key);
  /// Where a key's value came from: the file, or "--set" for an override.
  std::string originOf(const std::string& section,
                       const std::string& key) const;

  /// Declares a section as known even if none of its keys was taken.
  void markKnown(const std::string& section);
  /// Throws InputError for the first unknown section or unconsumed key.
  /// `known_sections` lists what the program understands (for the message).
  void checkAllConsumed(const std::vector<std::string>& known_sections) const;

 private:
  IniDocument();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string source_;
};

/// Loads a Params struct from one section of a document.
class IniLoader final : public params::Visitor {
 public:
  IniLoader(IniDocument& doc, std::string section);
  void real(const char* key, double& value, const char* unit, const char* doc,
            params::Range range) override;
  void integer(const char* key, std::int64_t& value, const char* unit,
               const char* doc, params::Range range) override;
  void flag(const char* key, bool& value, const char* doc) override;
  void text(const char* key, std::string& value, const char* doc) override;
  void choice(const char* key, std::string& value,
              const std::vector<std::string>& options,
              const char* doc) override;
  void realList(const char* key, std::vector<double>& value, const char* unit,
                const char* doc) override;
  void textList(const char* key, std::vector<std::string>& value,
                const char* doc) override;

  /// Throws InputError for this section and `key` with the value seen.
  [[noreturn]] void fail(const std::string& key, const std::string& value,
                         const std::string& expected) const;

 private:
  IniDocument& doc_;
  std::string section_;
};

/// Load `p` (anything with visit(params::Visitor&)) from `section`.
template <class P>
void load(IniDocument& doc, const std::string& section, P& p) {
  doc.markKnown(section);
  IniLoader loader(doc, section);
  p.visit(loader);
}

/// Writes sections as a reference config: every key with its default value
/// and a `// unit [default] doc` comment, in MRPT's style.
class IniWriter final : public params::Visitor {
 public:
  explicit IniWriter(std::ostream& os) : os_(os) {}
  /// Starts a section, with a comment block above it.
  void section(const std::string& name, const std::string& doc);
  /// A free comment line (e.g. a file header).
  void comment(const std::string& text);

  void real(const char* key, double& value, const char* unit, const char* doc,
            params::Range range) override;
  void integer(const char* key, std::int64_t& value, const char* unit,
               const char* doc, params::Range range) override;
  void flag(const char* key, bool& value, const char* doc) override;
  void text(const char* key, std::string& value, const char* doc) override;
  void choice(const char* key, std::string& value,
              const std::vector<std::string>& options,
              const char* doc) override;
  void realList(const char* key, std::vector<double>& value, const char* unit,
                const char* doc) override;
  void textList(const char* key, std::vector<std::string>& value,
                const char* doc) override;

 private:
  void line(const char* key, const std::string& value, const std::string& unit,
            const std::string& doc);
  std::ostream& os_;
};

/// Shortest decimal text that reads back as exactly `v`.
std::string formatReal(double v);

/// `s` in lower case (ASCII): how MRPT compares section and key names.
std::string lower(std::string s);

/// `s` without leading and trailing whitespace.
std::string trim(const std::string& s);

/// Strict number parsing: the whole of `s` (surrounding whitespace allowed)
/// must be one finite number. Returns false, leaving `out`, otherwise.
bool parseReal(const std::string& s, double& out);

}  // namespace formsim::config
