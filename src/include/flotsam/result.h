#pragma once
/// @file result.h
/// The one convention for a fallible call: it returns a `[[nodiscard]]`
/// Result<T> holding either its value or an Error, the message that says why
/// it failed (as Jolt's `Result.h`; `std::expected` once the toolchain has
/// it). The message names the field, the value, the rule and the unit, e.g.
/// `bodies[1].shape.half_extents[1] = -0.1: must be > 0 m`.
///
///     Result<TriangleMesh> mesh = loadMesh(path, scale);
///     if (!mesh) return fail(path + ": " + mesh.error());
///     use(*mesh);
///
/// Result<T> reads like std::optional<T> (`if (r)`, `*r`, `r->`,
/// `r.value()`), so code written against an optional keeps working; where it
/// failed, `error()` says why. Result<void> is the result of a call that
/// returns nothing but may fail. A call that finds several problems at once
/// (a scene's validation) joins them into one message or keeps a list of
/// its own (flotsam::cli::SceneResult).
///
/// Reading the value of a failed result, or the error of a successful one,
/// throws std::bad_variant_access: a bug of the caller, never undefined.

#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace flotsam {

/// Why a fallible call failed.
struct Error {
  std::string message;  ///< names the field, the value, the rule and the unit
};

/// The error of a failed call: `return fail("density = -3: must be > 0 kg/m³");`.
[[nodiscard]] inline Error fail(std::string message) { return Error{std::move(message)}; }

/// A value of type T, or the Error that kept a call from making one.
template <class T>
class [[nodiscard]] Result {
  static_assert(!std::is_reference_v<T> && !std::is_same_v<std::remove_cv_t<T>, Error>,
                "Result<T> holds a value: T is neither a reference nor an Error");

 public:
  /// A success holding `value` (anything T is constructible from).
  template <class U = T>
  requires(std::is_constructible_v<T, U&&> && !std::is_same_v<std::remove_cvref_t<U>, Error> &&
           !std::is_same_v<std::remove_cvref_t<U>, Result>) Result(U&& value)
      : m_state(std::in_place_index<0>, std::forward<U>(value)) {}
  /// A failure.
  Result(Error error) : m_state(std::in_place_index<1>, std::move(error)) {}

  /// True when the call succeeded and a value is held.
  [[nodiscard]] bool ok() const noexcept { return m_state.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  /// The value; throws std::bad_variant_access when !ok().
  [[nodiscard]] T& value() & { return std::get<0>(m_state); }
  [[nodiscard]] const T& value() const& { return std::get<0>(m_state); }
  [[nodiscard]] T&& value() && { return std::get<0>(std::move(m_state)); }
  [[nodiscard]] T& operator*() & { return value(); }
  [[nodiscard]] const T& operator*() const& { return value(); }
  [[nodiscard]] T&& operator*() && { return std::move(*this).value(); }
  [[nodiscard]] T* operator->() { return &value(); }
  [[nodiscard]] const T* operator->() const { return &value(); }
  /// The value, or `fallback` when the call failed.
  template <class U>
  [[nodiscard]] T valueOr(U&& fallback) const& {
    return ok() ? value() : T(std::forward<U>(fallback));
  }
  /// As above, moving the value out (a move-only T: `std::move(r).valueOr(nullptr)`).
  template <class U>
  [[nodiscard]] T valueOr(U&& fallback) && {
    return ok() ? T(std::get<0>(std::move(m_state))) : T(std::forward<U>(fallback));
  }

  /// Why the call failed; throws std::bad_variant_access when ok().
  [[nodiscard]] const std::string& error() const { return std::get<1>(m_state).message; }

  /// The value as an optional (empty on failure), for code that keeps one.
  [[nodiscard]] std::optional<T> take() && {
    if (!ok()) return std::nullopt;
    return std::optional<T>(std::get<0>(std::move(m_state)));
  }

 private:
  std::variant<T, Error> m_state;
};

/// The result of a call that returns nothing but may fail.
template <>
class [[nodiscard]] Result<void> {
 public:
  /// A success.
  Result() = default;
  /// A failure.
  Result(Error error) : m_error(std::move(error)) {}

  [[nodiscard]] bool ok() const noexcept { return !m_error.has_value(); }
  explicit operator bool() const noexcept { return ok(); }
  /// Why the call failed; throws std::bad_variant_access when ok().
  [[nodiscard]] const std::string& error() const {
    if (!m_error) throw std::bad_variant_access();
    return m_error->message;
  }

 private:
  std::optional<Error> m_error;
};

}  // namespace flotsam
