#pragma once
/// @file provenance.hpp
/// What made a result file: the program version and the run record written beside the CSV by
/// `tcpfinger simulate -o OUT.csv` (OUT.config.toml: the resolved config, the command, the
/// version). Every figure, animation and report records it.

#include <filesystem>
#include <string>

namespace tcpfinger {

struct Provenance {
  std::string result;       ///< the result CSV as named by the user (or "<stdout>")
  std::string record_path;  ///< the run record's path (set even when it is absent)
  bool has_record = false;  ///< false: no run record next to the CSV
  std::string config_text;  ///< the run record's text (empty when absent)
  std::string version;      ///< the version of this program (tcpfinger::kVersion)

  /// One line: "tcpfinger 0.1.0 | result r.csv | config r.config.toml" or, without a run
  /// record, "... | config not recorded (r.config.toml absent)".
  std::string Line() const;
  /// Several lines for metadata: the line above, then the config text (or the note).
  std::string Full() const;
};

/// The provenance of `csv`: reads csv's run record (csv with the extension .config.toml).
Provenance LoadProvenance(const std::filesystem::path& csv);

/// The provenance of an in-memory result with its run record text (simulate --plot).
Provenance MakeProvenance(const std::string& result, const std::string& record_path,
                          const std::string& record_text);

/// Adds text chunks to a PNG file (tEXt "Software", iTXt "Comment" with Full()). Throws
/// InputError if the file is not a PNG.
void StampPng(const std::filesystem::path& png, const Provenance& p);
/// Adds <metadata> with Full() after an SVG file's <svg ...> start tag.
void StampSvg(const std::filesystem::path& svg, const Provenance& p);

/// Width and height from a PNG's IHDR chunk; throws InputError if it is not a PNG.
std::pair<int, int> PngSize(const std::string& png_bytes);

/// Small text helpers shared by the outputs (XmlEscape: the private src/io/text.hpp).
std::string Base64(const std::string& bytes);
std::string ReadTextFile(const std::filesystem::path& p);

}  // namespace tcpfinger
