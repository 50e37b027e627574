// The snapshot format (snapshot.h): header, checksum, reading and writing files.
#include <flotsam/real.h>
#include <flotsam/snapshot.h>

#include <cstdio>
#include <fstream>
#include <system_error>

namespace flotsam {

namespace {
constexpr std::array<char, 8> kMagic = {'F', 'L', 'O', 'T', 'S', 'A', 'M', '\0'};
constexpr std::uint32_t kByteOrderMark = 0x01020304u;

struct Header {
  std::array<char, 8> magic;
  std::uint32_t version;
  std::uint32_t realBytes;
  std::uint32_t byteOrder;
  SnapshotKind kind;
  std::uint64_t fingerprint;
  std::uint64_t payloadBytes;
  std::uint64_t checksum;
};
static_assert(sizeof(Header) == 48 && std::is_trivially_copyable_v<Header>);

std::string kindName(const SnapshotKind& k) {
  std::string s;
  for (char c : k) s += (c >= 32 && c < 127) ? c : '?';
  return s;
}
}  // namespace

std::uint64_t fnv1a64(std::span<const std::byte> bytes, std::uint64_t h) {
  for (std::byte b : bytes) {
    h ^= std::uint64_t(b);
    h *= 0x100000001b3ULL;
  }
  return h;
}

void SnapshotWriter::putString(std::string_view text) {
  put(std::uint64_t(text.size()));
  const auto* p = reinterpret_cast<const std::byte*>(text.data());
  m_bytes.insert(m_bytes.end(), p, p + text.size());
}

void SnapshotWriter::putBlob(std::span<const std::byte> blob) {
  put(std::uint64_t(blob.size()));
  m_bytes.insert(m_bytes.end(), blob.begin(), blob.end());
}

SnapshotBytes SnapshotWriter::seal(SnapshotKind kind, std::uint64_t fingerprint) const {
  Header h{};
  h.magic = kMagic;
  h.version = kSnapshotVersion;
  h.realBytes = sizeof(Real);
  h.byteOrder = kByteOrderMark;
  h.kind = kind;
  h.fingerprint = fingerprint;
  h.payloadBytes = m_bytes.size();
  h.checksum = fnv1a64(m_bytes);
  SnapshotBytes out(sizeof(Header) + m_bytes.size());
  std::memcpy(out.data(), &h, sizeof(Header));
  if (!m_bytes.empty()) std::memcpy(out.data() + sizeof(Header), m_bytes.data(), m_bytes.size());
  return out;
}

bool SnapshotReader::take(std::size_t n, const char* what) {
  if (!ok()) return false;
  if (n > m_bytes.size() - m_at) return fail(what, "the data ends early (truncated)");
  m_at += n;
  return true;
}

bool SnapshotReader::fail(const char* what, const std::string& message) {
  if (ok()) m_error = std::string(what) + ": " + message;
  return false;
}

bool SnapshotReader::getString(std::string& text, const char* what) {
  std::uint64_t n = 0;
  if (!get(n, what)) return false;
  if (n > m_bytes.size() - m_at) return fail(what, "the data ends early (truncated)");
  text.assign(reinterpret_cast<const char*>(m_bytes.data() + m_at), std::size_t(n));
  m_at += std::size_t(n);
  return true;
}

bool SnapshotReader::getBlob(std::span<const std::byte>& blob, const char* what) {
  std::uint64_t n = 0;
  if (!get(n, what)) return false;
  if (n > m_bytes.size() - m_at) return fail(what, "the data ends early (truncated)");
  blob = m_bytes.subspan(m_at, std::size_t(n));
  m_at += std::size_t(n);
  return true;
}

Result<std::span<const std::byte>> openSnapshot(std::span<const std::byte> bytes, SnapshotKind kind,
                                                std::uint64_t fingerprint) {
  auto refuse = [](const std::string& why) -> Result<std::span<const std::byte>> {
    return fail(why);
  };
  Header h{};
  if (bytes.size() < sizeof(Header))
    return refuse("truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                  std::to_string(sizeof(Header)) + "-byte header");
  std::memcpy(&h, bytes.data(), sizeof(Header));
  if (h.magic != kMagic) return refuse("not a Flotsam saved state (no FLOTSAM magic)");
  if (h.byteOrder != kByteOrderMark) return refuse("written on a machine of another byte order");
  if (h.version != kSnapshotVersion)
    return refuse("format version " + std::to_string(h.version) + ", this build reads version " +
                  std::to_string(kSnapshotVersion));
  if (h.realBytes != sizeof(Real)) {
    const auto name = [](std::uint32_t n) {
      return n == 4 ? std::string("float") : n == 8 ? std::string("double") : std::to_string(n);
    };
    return refuse("saved by a " + name(h.realBytes) + " build, this build's precision is " +
                  kPrecisionName);
  }
  if (h.kind != kind)
    return refuse("holds \"" + kindName(h.kind) + "\", expected \"" + kindName(kind) + "\"");
  if (h.fingerprint != fingerprint) {
    char text[96];
    std::snprintf(text, sizeof text, "fingerprint %016llx, expected %016llx",
                  static_cast<unsigned long long>(h.fingerprint),
                  static_cast<unsigned long long>(fingerprint));
    return refuse(std::string("saved for another scene or build (") + text + ")");
  }
  const std::span<const std::byte> payload = bytes.subspan(sizeof(Header));
  if (payload.size() < h.payloadBytes)
    return refuse("truncated: " + std::to_string(payload.size()) + " of " +
                  std::to_string(h.payloadBytes) + " payload bytes");
  if (payload.size() > h.payloadBytes)
    return refuse(std::to_string(payload.size() - h.payloadBytes) +
                  " bytes past the end of the payload");
  if (fnv1a64(payload) != h.checksum) return refuse("corrupt: the checksum does not match");
  return payload;
}

Result<void> writeSnapshotFile(const std::filesystem::path& path,
                               std::span<const std::byte> bytes) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) return fail(tmp.string() + ": cannot be created");
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const bool flushed = std::fflush(f) == 0;
    const bool closed = std::fclose(f) == 0;
    if (!written || !flushed || !closed) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return fail(tmp.string() + ": could not be written (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return fail(path.string() + ": could not be renamed into place");
  }
  return {};
}

Result<SnapshotBytes> readSnapshotFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot be read");
  SnapshotBytes bytes;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    const auto* p = reinterpret_cast<const std::byte*>(buffer);
    bytes.insert(bytes.end(), p, p + in.gcount());
  }
  if (in.bad()) return fail("cannot be read");
  return bytes;
}

}  // namespace flotsam
