#include "tcpfinger/output/provenance.hpp"

#include <fmt/format.h>

#include <array>
#include <cstdint>
#include <fstream>
#include <sstream>

#include "../io/text.hpp"
#include "tcpfinger/errors.hpp"
#include "tcpfinger/io/csv.hpp"
#include "tcpfinger/io/files.hpp"
#include "tcpfinger/version.hpp"

namespace tcpfinger {

namespace {

constexpr char kPngSignature[] = "\x89PNG\r\n\x1a\n";

std::uint32_t Crc32(const std::string& bytes) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFU;
  for (unsigned char b : bytes) c = table[(c ^ b) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

void PutU32(std::string& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<char>((v >> s) & 0xFFU));
}

std::uint32_t GetU32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
  return v;
}

std::string PngChunk(const std::string& type, const std::string& data) {
  std::string out;
  PutU32(out, static_cast<std::uint32_t>(data.size()));
  out += type + data;
  PutU32(out, Crc32(type + data));
  return out;
}

void CheckPng(const std::string& bytes, const std::string& what) {
  if (bytes.size() < 33 || bytes.compare(0, 8, std::string(kPngSignature, 8)) != 0 ||
      bytes.compare(12, 4, "IHDR") != 0)
    throw InputError(fmt::format("{}: not a PNG file", what));
}

}  // namespace

std::string Provenance::Line() const {
  std::string s = fmt::format("tcpfinger {} | result {}", version, result);
  if (has_record)
    s += fmt::format(" | config {}", record_path);
  else
    s += fmt::format(" | config not recorded ({} absent)", record_path);
  return s;
}

std::string Provenance::Full() const {
  std::string s = Line() + "\n";
  if (has_record)
    s += "\n" + config_text;
  else
    s += "No run record was found next to the result, so the config that made it is unknown.\n";
  return s;
}

std::string ReadTextFile(const std::filesystem::path& p) { return ReadInputFile(p, "file"); }

Provenance LoadProvenance(const std::filesystem::path& csv) {
  Provenance p;
  p.version = kVersion;
  p.result = csv.string();
  const std::filesystem::path rec = RunRecordPath(csv);
  p.record_path = rec.string();
  std::error_code ec;
  if (std::filesystem::is_regular_file(rec, ec)) {
    p.has_record = true;
    p.config_text = ReadTextFile(rec);
  }
  return p;
}

Provenance MakeProvenance(const std::string& result, const std::string& record_path,
                          const std::string& record_text) {
  Provenance p;
  p.version = kVersion;
  p.result = result;
  p.record_path = record_path;
  p.has_record = true;
  p.config_text = record_text;
  return p;
}

std::pair<int, int> PngSize(const std::string& bytes) {
  CheckPng(bytes, "PngSize");
  return {static_cast<int>(GetU32(bytes, 16)), static_cast<int>(GetU32(bytes, 20))};
}

void StampPng(const std::filesystem::path& png, const Provenance& p) {
  std::string bytes = ReadTextFile(png);
  CheckPng(bytes, png.string());
  const std::size_t after_ihdr = 8 + 12 + GetU32(bytes, 8);
  std::string chunks = PngChunk("tEXt", std::string("Software") + '\0' + "tcpfinger " + p.version);
  std::string itxt = std::string("Comment") + '\0' + '\0' + '\0' + '\0' + '\0' + p.Full();
  chunks += PngChunk("iTXt", itxt);
  bytes.insert(after_ihdr, chunks);
  WriteFileAtomic(png, bytes);
}

void StampSvg(const std::filesystem::path& svg, const Provenance& p) {
  std::string text = ReadTextFile(svg);
  const std::size_t open = text.find("<svg");
  const std::size_t end = open == std::string::npos ? open : text.find('>', open);
  if (end == std::string::npos) throw InputError(fmt::format("{}: not an SVG file", svg.string()));
  const std::string meta =
      fmt::format("\n<metadata id=\"tcpfinger-provenance\">{}</metadata>\n", XmlEscape(p.Full()));
  text.insert(end + 1, meta);
  WriteFileAtomic(svg, text);
}

std::string Base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  const auto at = [&](std::size_t j) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[j]));
  };
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (at(i) << 16) | (at(i + 1) << 8) | at(i + 2);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += k[(v >> 6) & 63];
    out += k[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const std::uint32_t v = at(i) << 16;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const std::uint32_t v = (at(i) << 16) | (at(i + 1) << 8);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += k[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

}  // namespace tcpfinger
