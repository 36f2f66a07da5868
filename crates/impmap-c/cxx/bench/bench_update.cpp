// The Panda pose-task update with null space (the shipped experiment's configuration, LDMM),
// called from C++ through impmap.hpp: 10^6 updates, each timed with steady_clock; prints the
// median, p99, p99.9 and the maximum [us], and the clock's own cost.
//
// usage: bench_update REPO_ROOT [UPDATES]
#include <impmap.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

static std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_update REPO_ROOT [UPDATES]\n");
    return 2;
  }
  const std::string root = argv[1];
  const long updates = argc > 2 ? std::atol(argv[2]) : 1000000;
  const impmap::Model model = impmap::Model::from_urdf(read_file(root + "/robots/panda/panda.urdf"), "panda_hand_tcp",
                                                       impmap::Task::Pose, "",
                                                       {{"panda_finger_joint1", 0.0}, {"panda_finger_joint2", 0.0}});
  impmap::Controller c(model, read_file(root + "/scenarios/panda-experiment.toml"), impmap::Method::Ldmm);
  impmap_controller_input in{};
  impmap_controller_output out{};
  const double bias[6] = {0.8, -1.1, 2.4, 0.03, 0.02, -0.04};
  std::memcpy(in.wrench, bias, sizeof bias);
  in.dt = 1e-3;
  std::vector<double> ns(updates);
  using clock = std::chrono::steady_clock;
  long held = 0;
  for (long k = 0; k < updates; ++k) {
    // A push that ramps over 2 s, is held, released at 4 s: the arm moves and returns.
    const double t = (k % 8000) * 1e-3;
    in.wrench[1] = bias[1] + (t < 4.0 ? -25.0 * std::min(1.0, t / 2.0) : 0.0);
    if (k % 8000 == 0) c.reset(std::array<double, 7>{0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8});
    const auto t0 = clock::now();
    const impmap_status s = c.update(in, out);
    const auto t1 = clock::now();
    held += s != IMPMAP_OK;
    ns[k] = std::chrono::duration<double, std::nano>(t1 - t0).count();
  }
  // The cost of the two clock reads alone.
  std::vector<double> empty(100000);
  for (auto& e : empty) {
    const auto t0 = clock::now();
    const auto t1 = clock::now();
    e = std::chrono::duration<double, std::nano>(t1 - t0).count();
  }
  auto pct = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))] / 1e3;
  };
  std::printf("updates %ld (held %ld)\n", updates, held);
  std::printf("median_us %.3f\np99_us %.3f\np999_us %.3f\nmax_us %.3f\nclock_median_us %.3f\n", pct(ns, 0.5),
              pct(ns, 0.99), pct(ns, 0.999), pct(ns, 1.0), pct(empty, 0.5));
  return held == 0 ? 0 : 1;
}
