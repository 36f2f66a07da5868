// What the C++ tests share: checks that report and count, file reading, a
// deterministic random stream, and the numbers of a JSON array read back exactly.
#ifndef IMPMAP_TEST_COMMON_HPP
#define IMPMAP_TEST_COMMON_HPP

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace test {

inline int& failures() {
  static int n = 0;
  return n;
}

#define CHECK(cond)                                                                  \
  do {                                                                               \
    if (!(cond)) {                                                                   \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      ++test::failures();                                                            \
    }                                                                                \
  } while (0)

#define CHECK_MSG(cond, ...)                                               \
  do {                                                                     \
    if (!(cond)) {                                                         \
      std::fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                   \
      std::fprintf(stderr, "\n");                                          \
      ++test::failures();                                                  \
    }                                                                      \
  } while (0)

/// The process's exit code: 0 when every check passed.
inline int finish(const char* name) {
  if (failures() == 0) {
    std::printf("%s: all checks passed\n", name);
    return 0;
  }
  std::fprintf(stderr, "%s: %d check(s) failed\n", name, failures());
  return 1;
}

inline std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// splitmix64: the same stream on every machine.
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * (double(next() >> 11) * 0x1.0p-53); }
};

/// The numbers of the JSON value after `"key":` (searched from `from`), in document order
/// (a matrix row by row); strtod reads serde_json's shortest round-trip digits exactly.
inline std::vector<double> json_numbers(const std::string& s, const std::string& key, std::size_t from = 0) {
  const std::string needle = "\"" + key + "\":";
  std::size_t at = s.find(needle, from);
  if (at == std::string::npos) throw std::runtime_error("no key " + key + " in the JSON output");
  at += needle.size();
  std::vector<double> out;
  int depth = 0;
  const char* p = s.c_str() + at;
  while (*p) {
    if (*p == '[') {
      ++depth;
      ++p;
    } else if (*p == ']') {
      --depth;
      ++p;
      if (depth == 0) break;
    } else if (*p == '-' || (*p >= '0' && *p <= '9')) {
      char* end = nullptr;
      out.push_back(std::strtod(p, &end));
      p = end;
      if (depth == 0) break;
    } else {
      ++p;
    }
  }
  return out;
}

/// The standard output of a shell command (throws when it fails).
inline std::string run(const std::string& cmd) {
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) throw std::runtime_error("cannot run " + cmd);
  std::string out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  const int rc = pclose(f);
  if (rc != 0) throw std::runtime_error("`" + cmd + "` failed with status " + std::to_string(rc));
  return out;
}

}  // namespace test

#endif
