// impmap_kinematics agrees with `impmap kinematics --json`, and impmap_map_to_joint with
// `impmap map --urdf ... --json`, on the shipped UR5 and Panda at random states, to 1e-12
// (relative to max(1, |value|)); the map also for the UR5's position task.
//
// usage: cli_agreement REPO_ROOT IMPMAP_BIN
#include <impmap.hpp>

#include <array>
#include <utility>
#include <cmath>
#include <vector>

#include "common.hpp"

namespace {

std::string list(const std::vector<double>& v) {
  std::string s;
  char b[40];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(b, sizeof b, "%s%.17g", i ? "," : "", v[i]);
    s += b;
  }
  return s;
}

double worst = 0.0;
int compared = 0;

/// `c` (rows x cols, column-major) against `json` (row-major) to 1e-12.
void same(const char* what, const std::vector<double>& c, const std::vector<double>& json, std::size_t rows,
          std::size_t cols) {
  CHECK_MSG(c.size() == rows * cols && json.size() == rows * cols, "%s: %zu and %zu values, expected %zu", what,
            c.size(), json.size(), rows * cols);
  if (c.size() != rows * cols || json.size() != rows * cols) return;
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t k = 0; k < cols; ++k) {
      const double a = c[r + k * rows], b = json[r * cols + k];
      const double e = std::abs(a - b) / std::max(1.0, std::abs(b));
      worst = std::max(worst, e);
      ++compared;
      CHECK_MSG(e <= 1e-12, "%s[%zu][%zu]: C %.17g, command line %.17g", what, r, k, a, b);
    }
}

struct Arm {
  std::string file, tip, lock_flags;
  std::vector<std::pair<std::string, double>> locked;
  // Where each joint's random position is drawn [rad]: inside its URDF limits, which
  // `impmap kinematics` and `impmap map` enforce.
  std::vector<std::pair<double, double>> range;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: cli_agreement REPO_ROOT IMPMAP_BIN\n");
    return 2;
  }
  const std::string root = argv[1], bin = argv[2];
  const Arm arms[] = {
      {root + "/robots/ur5/ur5.urdf", "tool0", "", {}, std::vector<std::pair<double, double>>(6, {-1.5, 1.5})},
      {root + "/robots/panda/panda.urdf", "panda_hand_tcp",
       " --lock panda_finger_joint1=0 --lock panda_finger_joint2=0",
       {{"panda_finger_joint1", 0.0}, {"panda_finger_joint2", 0.0}},
       {{-1.5, 1.5}, {-1.5, 1.5}, {-1.5, 1.5}, {-3.0, -0.1}, {-1.5, 1.5}, {0.1, 3.6}, {-1.5, 1.5}}},
  };
  test::Rng rng(12345);
  for (const Arm& arm : arms) {
    const std::string urdf = test::read_file(arm.file);
    for (impmap::Task task : {impmap::Task::Pose, impmap::Task::Position}) {
      const impmap::Model model = impmap::Model::from_urdf(urdf, arm.tip, task, "", arm.locked);
      const std::size_t n = model.dof(), m = model.task_dim();
      for (int s = 0; s < 3; ++s) {
        std::vector<double> q(n), qd(n), w(6);
        for (std::size_t i = 0; i < n; ++i) q[i] = rng.uniform(arm.range[i].first, arm.range[i].second);
        for (auto& x : qd) x = rng.uniform(-1.0, 1.0);
        for (auto& x : w) x = rng.uniform(-10.0, 10.0);
        const std::string state = " --urdf '" + arm.file + "' --tip " + arm.tip + arm.lock_flags + " --q " + list(q) +
                                  " --qd " + list(qd);
        std::vector<double> wm(w.begin(), w.begin() + m);
        if (task == impmap::Task::Pose) {
          // Kinematics (the command prints the 6-D task).
          std::vector<double> p(3), R(9), J(6 * n), Jd(6 * n), Kg(n * n);
          CHECK(model.kinematics(q, qd, w, p, R, J, Jd, Kg) == IMPMAP_OK);
          const std::string js = test::run("'" + bin + "' kinematics" + state + " --wrench " + list(w) + " --json");
          same("p", p, test::json_numbers(js, "p"), 3, 1);
          same("R", R, test::json_numbers(js, "R"), 3, 3);
          same("J", J, test::json_numbers(js, "J"), 6, n);
          same("J_dot", Jd, test::json_numbers(js, "J_dot"), 6, n);
          same("K_g", Kg, test::json_numbers(js, "K_g"), n, n);
        }
        // Every method's joint impedance, from full symmetric positive definite gains.
        std::vector<double> Mx(m * m), Dx(m * m), Kx(m * m);
        for (std::size_t r = 0; r < m; ++r)
          for (std::size_t c = 0; c < m; ++c) {
            const double off = r == c ? 0.0 : 0.1 * rng.uniform(-1.0, 1.0);
            Mx[r + c * m] = Mx[c + r * m] = r == c ? rng.uniform(1.0, 5.0) : off;
            Dx[r + c * m] = Dx[c + r * m] = r == c ? rng.uniform(20.0, 80.0) : 10 * off;
            Kx[r + c * m] = Kx[c + r * m] = r == c ? rng.uniform(100.0, 900.0) : 100 * off;
          }
        const std::string js = test::run("'" + bin + "' map" + state + " --wrench " + list(wm) + " --task " +
                                         (task == impmap::Task::Pose ? "pose" : "position") + " --mass " + list(Mx) +
                                         " --damping " + list(Dx) + " --stiffness " + list(Kx) + " --json");
        const std::size_t models = js.find("\"models\"");
        for (auto [method, label] : {std::pair{impmap::Method::Smm, "\"SMM\""}, std::pair{impmap::Method::Cct, "\"CCT\""},
                                     std::pair{impmap::Method::Ldmm, "\"LDMM\""}}) {
          const std::size_t kc = method == impmap::Method::Ldmm ? m : n;
          std::vector<double> Mt(n * n), Dt(n * n), Kt(n * kc);
          CHECK(model.map_to_joint(method, q, qd, wm, Mx, Dx, Kx, {}, {}, {}, Mt, Dt, Kt) == IMPMAP_OK);
          const std::size_t at = js.find(label, models);
          same("M_theta", Mt, test::json_numbers(js, "mass", at), n, n);
          same("D_theta", Dt, test::json_numbers(js, "damping", at), n, n);
          same("K_theta", Kt, test::json_numbers(js, "stiffness", at), n, kc);
        }
      }
    }
  }
  std::printf("cli_agreement: %d values compared, largest relative difference %.3e\n", compared, worst);
  CHECK(compared > 1000);
  return test::finish("cli_agreement");
}
