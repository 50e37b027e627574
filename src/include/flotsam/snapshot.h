#pragma once
/// @file snapshot.h
/// The byte format of saved states (FluidWorld::save, FluidCoupling::save,
/// the command line's checkpoint.bin): a header, then a payload of values
/// in the machine's own byte order.
///
/// Header (48 bytes): the magic "FLOTSAM\0"; the format version
/// (kSnapshotVersion); the size of flotsam::Real in bytes (4 float, 8
/// double); a byte-order mark; a four-letter kind ("FLUD", "CPLG", ...); a
/// fingerprint chosen by the caller (a hash of the build and the scene, or
/// 0); the payload's size and its FNV-1a 64 checksum. openSnapshot refuses,
/// with a message saying which, another magic, version, precision, byte
/// order, kind or fingerprint, a buffer shorter than its header says, and a
/// payload whose checksum differs. Values are read back with the types they
/// were written with: the format is for resuming a run on the same build,
/// not for exchange.

#include <flotsam/real.h>
#include <flotsam/result.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace flotsam {

/// Version of the format; a change of layout bumps it.
inline constexpr std::uint32_t kSnapshotVersion = 5;

/// Bytes of a saved state.
using SnapshotBytes = std::vector<std::byte>;

/// Four letters naming what a snapshot holds.
using SnapshotKind = std::array<char, 4>;

/// FNV-1a 64 of `bytes` continuing from `h` (start: kFnvOffset), e.g. for a
/// fingerprint of a scene's text.
inline constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
[[nodiscard]] std::uint64_t fnv1a64(std::span<const std::byte> bytes, std::uint64_t h = kFnvOffset);

/// Whether a T is saved as its bytes: trivially copyable types, and Eigen's
/// fixed-size matrices and quaternions (bitwise copyable, though their
/// copy constructors are user-provided) and Aabb. Specialise for more.
template <class T>
struct SnapshotBitwise : std::bool_constant<std::is_trivially_copyable_v<T>> {};
template <class S, int R, int C, int O, int MR, int MC>
struct SnapshotBitwise<Eigen::Matrix<S, R, C, O, MR, MC>>
    : std::bool_constant<(R > 0 && C > 0 && std::is_arithmetic_v<S>)> {};
template <class S>
struct SnapshotBitwise<Eigen::Quaternion<S>> : std::is_arithmetic<S> {};
template <>
struct SnapshotBitwise<Aabb> : std::true_type {};

/// Appends values to a payload. Trivially copyable values are written as
/// their bytes, vectors as a count and their elements.
class SnapshotWriter {
 public:
  template <class T>
  void put(const T& value) {
    static_assert(SnapshotBitwise<T>::value);
    const auto* p = static_cast<const std::byte*>(static_cast<const void*>(&value));
    m_bytes.insert(m_bytes.end(), p, p + sizeof(T));
  }
  /// A field of a struct: as put, but a bool as one byte and a std::size_t
  /// as 64 bits, so that a payload is the same on every platform.
  template <class T>
  void putField(const T& value) {
    if constexpr (std::is_same_v<T, bool>)
      put(std::uint8_t(value ? 1 : 0));
    else if constexpr (std::is_same_v<T, std::size_t> && !std::is_same_v<T, std::uint64_t>)
      put(std::uint64_t(value));
    else
      put(value);
  }
  template <class T>
  void putVector(const std::vector<T>& values) {
    static_assert(SnapshotBitwise<T>::value);
    put(std::uint64_t(values.size()));
    const auto* p = static_cast<const std::byte*>(static_cast<const void*>(values.data()));
    m_bytes.insert(m_bytes.end(), p, p + values.size() * sizeof(T));
  }
  void putString(std::string_view text);
  /// A whole snapshot (e.g. one made by FluidWorld::save) inside this one.
  void putBlob(std::span<const std::byte> blob);

  /// The payload with its header in front.
  [[nodiscard]] SnapshotBytes seal(SnapshotKind kind, std::uint64_t fingerprint) const;
  [[nodiscard]] const SnapshotBytes& payload() const { return m_bytes; }

 private:
  SnapshotBytes m_bytes;
};

/// Reads a payload back. A read past the end, or a count larger than what
/// is left, fails the reader (ok() false, error() saying where) and leaves
/// the value as it was; every later read fails too.
class SnapshotReader {
 public:
  explicit SnapshotReader(std::span<const std::byte> payload) : m_bytes(payload) {}

  template <class T>
  bool get(T& value, const char* what) {
    static_assert(SnapshotBitwise<T>::value);
    if (!take(sizeof(T), what)) return false;
    std::memcpy(static_cast<void*>(&value), m_bytes.data() + m_at - sizeof(T), sizeof(T));
    return true;
  }
  /// A field putField wrote; a bool byte other than 0 or 1 fails.
  template <class T>
  bool getField(T& value, const char* what) {
    if constexpr (std::is_same_v<T, bool>) {
      std::uint8_t b = 0;
      if (!get(b, what)) return false;
      if (b > 1) return fail(what, "not a boolean");
      value = b == 1;
      return true;
    } else if constexpr (std::is_same_v<T, std::size_t> && !std::is_same_v<T, std::uint64_t>) {
      std::uint64_t n = 0;
      if (!get(n, what)) return false;
      value = std::size_t(n);
      return true;
    } else {
      return get(value, what);
    }
  }
  template <class T>
  bool getVector(std::vector<T>& values, const char* what) {
    static_assert(SnapshotBitwise<T>::value);
    std::uint64_t n = 0;
    if (!get(n, what)) return false;
    if (n > (m_bytes.size() - m_at) / sizeof(T)) return fail(what, "count past the end");
    const std::size_t bytes = std::size_t(n) * sizeof(T);
    if (!take(bytes, what)) return false;
    values.resize(std::size_t(n));
    if (bytes > 0)
      std::memcpy(static_cast<void*>(values.data()), m_bytes.data() + m_at - bytes, bytes);
    return true;
  }
  bool getString(std::string& text, const char* what);
  bool getBlob(std::span<const std::byte>& blob, const char* what);

  [[nodiscard]] bool ok() const { return m_error.empty(); }
  [[nodiscard]] bool atEnd() const { return m_at == m_bytes.size(); }
  [[nodiscard]] const std::string& error() const { return m_error; }
  /// Fails the reader with `message` (e.g. a value out of range).
  bool fail(const char* what, const std::string& message);

 private:
  bool take(std::size_t n, const char* what);
  std::span<const std::byte> m_bytes;
  std::size_t m_at = 0;
  std::string m_error;
};

/// The payload of snapshot `bytes` when its header is whole and matches
/// `kind` and `fingerprint` and its checksum holds; the reason otherwise.
[[nodiscard]] Result<std::span<const std::byte>> openSnapshot(std::span<const std::byte> bytes,
                                                              SnapshotKind kind,
                                                              std::uint64_t fingerprint);

/// Writes `bytes` to `path` through a temporary file beside it
/// (`path` + ".tmp"), flushed and renamed over `path`: a reader finds the
/// old file or the new one, whole. The reason (naming the file) on failure.
[[nodiscard]] Result<void> writeSnapshotFile(const std::filesystem::path& path,
                                             std::span<const std::byte> bytes);
/// The bytes of `path`; "cannot be read" when it cannot be read.
[[nodiscard]] Result<SnapshotBytes> readSnapshotFile(const std::filesystem::path& path);

}  // namespace flotsam
