#pragma once
// A byte archive for checkpoints: the same `io(...)` calls write the state (ArchiveOut) and
// read it back (ArchiveIn), so save and restore cannot drift apart. Values are stored bitwise
// (native byte order); a checkpoint is restored only by the solver build that wrote it.
#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "core/types.hpp"

namespace dem {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ArchiveOut {
 public:
  static constexpr bool kLoading = false;
  const std::string& bytes() const { return buf_; }

  template <class T>
  void io(const T& v) {
    static_assert(std::is_standard_layout_v<T>, "bitwise values only");
    raw(&v, sizeof(T));
  }
  void io(const std::string& s) {
    io(std::uint64_t(s.size()));
    raw(s.data(), s.size());
  }
  template <class T>
  void io(const std::vector<T>& v) {
    io(std::uint64_t(v.size()));
    if constexpr (std::is_same_v<T, std::string> || is_vector<T>::value) {
      for (const auto& x : v) io(x);
    } else {
      static_assert(std::is_standard_layout_v<T>, "bitwise values only");
      raw(v.data(), v.size() * sizeof(T));
    }
  }
  template <class V>
  void io(const std::map<std::string, V>& m) {
    io(std::uint64_t(m.size()));
    for (const auto& [k, v] : m) {
      io(k);
      io(v);
    }
  }

 private:
  template <class T>
  struct is_vector : std::false_type {};
  template <class T>
  struct is_vector<std::vector<T>> : std::true_type {};
  void raw(const void* p, std::size_t n) { buf_.append(static_cast<const char*>(p), n); }
  std::string buf_;
};

class ArchiveIn {
 public:
  static constexpr bool kLoading = true;
  explicit ArchiveIn(const std::string& bytes) : buf_(bytes) {}
  bool done() const { return pos_ == buf_.size(); }

  template <class T>
  void io(T& v) {
    static_assert(std::is_standard_layout_v<T>, "bitwise values only");
    raw(&v, sizeof(T));
  }
  void io(std::string& s) {
    s.resize(count(1));
    raw(s.data(), s.size());
  }
  template <class T>
  void io(std::vector<T>& v) {
    if constexpr (std::is_same_v<T, std::string> || is_vector<T>::value) {
      v.resize(count(sizeof(std::uint64_t)));
      for (auto& x : v) io(x);
    } else {
      static_assert(std::is_standard_layout_v<T>, "bitwise values only");
      v.resize(count(sizeof(T)));
      raw(v.data(), v.size() * sizeof(T));
    }
  }
  template <class V>
  void io(std::map<std::string, V>& m) {
    const std::uint64_t n = count(1);
    m.clear();
    for (std::uint64_t k = 0; k < n; ++k) {
      std::string key;
      V val{};
      io(key);
      io(val);
      m.emplace(std::move(key), std::move(val));
    }
  }

 private:
  template <class T>
  struct is_vector : std::false_type {};
  template <class T>
  struct is_vector<std::vector<T>> : std::true_type {};
  /// An element count, refused if the rest of the archive cannot hold that many.
  std::size_t count(std::size_t min_bytes_each) {
    std::uint64_t n = 0;
    raw(&n, sizeof n);
    if (min_bytes_each > 0 && n > (buf_.size() - pos_) / min_bytes_each)
      throw CheckpointError("checkpoint state is inconsistent (a length beyond its end)");
    return static_cast<std::size_t>(n);
  }
  void raw(void* p, std::size_t n) {
    if (n > buf_.size() - pos_) throw CheckpointError("checkpoint state ends early (truncated)");
    std::memcpy(p, buf_.data() + pos_, n);
    pos_ += n;
  }
  const std::string& buf_;
  std::size_t pos_ = 0;
};

}  // namespace dem
