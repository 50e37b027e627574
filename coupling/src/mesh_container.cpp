// Container checks of mesh files before assimp reads them (mesh_container.h).
#include "mesh_container.h"

#include <cstring>
#include <optional>
#include <vector>

namespace flotsam::coupling {

namespace {

std::uint32_t readU32le(std::string_view b, std::size_t at) {
  const auto* p = reinterpret_cast<const unsigned char*>(b.data() + at);
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

std::string bytesText(std::uint64_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }

// ---- binary glTF ----------------------------------------------------------

std::string checkGlb(std::string_view b) {
  const std::size_t size = b.size();
  if (size < 12) return "binary glTF: the file ends inside its 12-byte header";
  const std::uint32_t version = readU32le(b, 4);
  const std::uint64_t length = readU32le(b, 8);
  if (length > size)
    return "binary glTF: the header declares " + bytesText(length) + " but the file holds " +
           bytesText(size);
  if (version == 1) {
    // KHR_binary_glTF: magic, version, length, contentLength, contentFormat.
    if (length < 20) return "binary glTF 1: the header declares a length below its own 20 bytes";
    const std::uint64_t content = readU32le(b, 12);
    if (content > length - 20)
      return "binary glTF 1: the scene content declares " + bytesText(content) + " but " +
             bytesText(length - 20) + " follow the header";
    return {};
  }
  if (version != 2) return {};  // assimp refuses other versions itself
  // Chunks: length, type, data, each padded to 4 bytes.
  std::size_t at = 12;
  for (int chunk = 0; at + 8 <= length; ++chunk) {
    const std::uint64_t chunkLength = readU32le(b, at);
    const std::uint32_t type = readU32le(b, at + 4);
    const std::uint64_t left = length - at - 8;
    if (chunkLength > left) {
      const char* name = type == 0x4E4F534Au ? " (JSON)" : type == 0x004E4942u ? " (BIN)" : "";
      return "binary glTF: chunk " + std::to_string(chunk) + name + " declares " +
             bytesText(chunkLength) + " but " + bytesText(left) + " follow its header";
    }
    at += 8 + std::size_t(chunkLength);
    at = (at + 3) & ~std::size_t(3);
  }
  return {};
}

// ---- PLY ------------------------------------------------------------------

struct PlyProperty {
  int size = 0;       // bytes of a scalar, or of a list's items
  int countSize = 0;  // bytes of a list's count; 0 for a scalar
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

int plyTypeSize(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::optional<std::uint64_t> parseCount(std::string_view s) {
  if (s.empty() || s.size() > 19) return std::nullopt;
  std::uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + std::uint64_t(c - '0');
  }
  return v;
}

bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// Walks the body of a binary PLY; an element that runs past the end is the problem.
std::string walkBinaryPly(std::string_view body, const std::vector<PlyElement>& elements,
                          bool bigEndian) {
  std::size_t at = 0;
  const auto readCount = [&](int size) -> std::uint64_t {
    std::uint64_t v = 0;
    for (int k = 0; k < size; ++k) {
      const auto byte = std::uint64_t(static_cast<unsigned char>(body[at + std::size_t(k)]));
      v |= bigEndian ? byte << (8 * (size - 1 - k)) : byte << (8 * k);
    }
    return v;  // a negative signed count reads as a huge one, and is refused as such
  };
  for (const PlyElement& e : elements) {
    for (std::uint64_t n = 0; n < e.count; ++n) {
      for (const PlyProperty& p : e.properties) {
        const std::size_t need = std::size_t(p.countSize == 0 ? p.size : p.countSize);
        if (need > body.size() - at)
          return "PLY: the header declares " + std::to_string(e.count) + " \"" + e.name +
                 "\" elements but the file ends after " + std::to_string(n);
        if (p.countSize == 0) {
          at += need;
          continue;
        }
        const std::uint64_t items = readCount(p.countSize);
        at += need;
        if (items > (body.size() - at) / std::size_t(p.size))
          return "PLY: a list of element \"" + e.name + "\" declares " + std::to_string(items) +
                 " items but " + bytesText(body.size() - at) + " remain";
        at += std::size_t(items) * std::size_t(p.size);
      }
    }
  }
  return {};
}

// Walks the body of an ASCII PLY token by token.
std::string walkAsciiPly(std::string_view body, const std::vector<PlyElement>& elements) {
  std::size_t at = 0;
  const auto next = [&]() -> std::optional<std::string_view> {
    while (at < body.size() && isSpace(body[at])) ++at;
    if (at == body.size()) return std::nullopt;
    const std::size_t start = at;
    while (at < body.size() && !isSpace(body[at])) ++at;
    return body.substr(start, at - start);
  };
  for (const PlyElement& e : elements) {
    for (std::uint64_t n = 0; n < e.count; ++n) {
      for (const PlyProperty& p : e.properties) {
        const auto token = next();
        if (!token)
          return "PLY: the header declares " + std::to_string(e.count) + " \"" + e.name +
                 "\" elements but the file ends after " + std::to_string(n);
        if (p.countSize == 0) continue;
        const auto items = parseCount(*token);
        if (!items)
          return "PLY: a list of element \"" + e.name + "\" has the length \"" +
                 std::string(token->substr(0, 32)) + "\", not a count";
        // Every item takes at least a digit and a separator.
        if (*items > (body.size() - at + 1) / 2)
          return "PLY: a list of element \"" + e.name + "\" declares " + std::to_string(*items) +
                 " items but " + bytesText(body.size() - at) + " remain";
        for (std::uint64_t k = 0; k < *items; ++k)
          if (!next())
            return "PLY: a list of element \"" + e.name + "\" declares " + std::to_string(*items) +
                   " items but the file ends after " + std::to_string(k);
      }
    }
  }
  return {};
}

std::string checkPly(std::string_view b) {
  enum class Format { Unknown, Ascii, BinaryLittle, BinaryBig } format = Format::Unknown;
  std::vector<PlyElement> elements;
  std::size_t at = 0;
  bool ended = false;
  while (at < b.size()) {
    std::size_t eol = b.find('\n', at);
    if (eol == std::string_view::npos) eol = b.size();
    const std::vector<std::string_view> w = words(b.substr(at, eol - at));
    at = eol + (eol < b.size() ? 1 : 0);
    if (w.empty()) continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "format" && w.size() >= 2) {
      if (w[1] == "ascii")
        format = Format::Ascii;
      else if (w[1] == "binary_little_endian")
        format = Format::BinaryLittle;
      else if (w[1] == "binary_big_endian")
        format = Format::BinaryBig;
      else
        return "PLY: unknown format \"" + std::string(w[1].substr(0, 32)) + "\"";
    } else if (w[0] == "element") {
      if (w.size() < 3) return "PLY: an \"element\" line without a name and a count";
      const auto count = parseCount(w[2]);
      if (!count)
        return "PLY: element \"" + std::string(w[1].substr(0, 32)) + "\" has the count \"" +
               std::string(w[2].substr(0, 32)) + "\", not a number of elements";
      elements.push_back({std::string(w[1].substr(0, 32)), *count, {}});
    } else if (w[0] == "property") {
      if (elements.empty()) return "PLY: a \"property\" line before any \"element\"";
      PlyProperty p;
      if (w.size() >= 2 && w[1] == "list") {
        if (w.size() < 4) return "PLY: a \"property list\" line without its two types";
        p.countSize = plyTypeSize(w[2]);
        p.size = plyTypeSize(w[3]);
        if (p.countSize == 0 || p.size == 0)
          return "PLY: unknown property type in \"property list " +
                 std::string(w[2].substr(0, 16)) + " " + std::string(w[3].substr(0, 16)) + "\"";
        if (p.countSize == 8) return "PLY: a list whose length is a floating-point number";
      } else {
        if (w.size() < 2) return "PLY: a \"property\" line without a type";
        p.size = plyTypeSize(w[1]);
        if (p.size == 0)
          return "PLY: unknown property type \"" + std::string(w[1].substr(0, 32)) + "\"";
      }
      elements.back().properties.push_back(p);
    }
    // "ply", "comment", "obj_info" and anything else assimp skips.
  }
  // assimp 5.2 loops for ever on a header without its end.
  if (!ended) return "PLY: the header has no \"end_header\" line";
  if (format == Format::Unknown) return "PLY: the header has no \"format\" line";
  const std::string_view body = b.substr(at);
  // An element of no properties takes no bytes, yet assimp makes an object
  // for each: a count beyond the body's size is a lie whatever the layout.
  for (const PlyElement& e : elements)
    if (e.count > body.size())
      return "PLY: the header declares " + std::to_string(e.count) + " \"" + e.name +
             "\" elements but the body holds " + bytesText(body.size());
  return format == Format::Ascii ? walkAsciiPly(body, elements)
                                 : walkBinaryPly(body, elements, format == Format::BinaryBig);
}

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

}  // namespace

std::string checkMeshContainer(std::string_view bytes) {
  if (startsWith(bytes, "glTF")) return checkGlb(bytes);
  // assimp takes any file starting "ply" as PLY, whatever follows on the line.
  if (startsWith(bytes, "ply")) return checkPly(bytes);
  return {};
}

}  // namespace flotsam::coupling
