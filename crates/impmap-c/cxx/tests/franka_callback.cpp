// A libfranka-shaped joint-position callback: `std::array<double, 7> (const RobotState&,
// Duration period)` called at 1 kHz, with occasional 2 and 3 ms periods (lost packets) and
// libfranka's first call with a zero period. The controller runs the shipped Panda experiment's
// configuration; the test checks that every period is integrated as given (controller time =
// the sum of the periods), that the returned positions stay within the configured velocity
// limits over each actual period, and that the zero period sends the rest command.
//
// usage: franka_callback REPO_ROOT
#include <impmap.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>

#include "common.hpp"

namespace {

struct RobotState {  // the fields of franka::RobotState the callback reads
  std::array<double, 7> q{}, dq{};
  std::array<double, 6> K_F_ext_hat_K{};  // external wrench, stiffness frame [N, N*m]
};

using JointPositions = std::array<double, 7>;
using Callback = std::function<JointPositions(const RobotState&, double /*period [s]*/)>;

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: franka_callback REPO_ROOT\n");
    return 2;
  }
  const std::string root = argv[1];
  const impmap::Model model = impmap::Model::from_urdf(test::read_file(root + "/robots/panda/panda.urdf"),
                                                       "panda_hand_tcp", impmap::Task::Pose, "",
                                                       {{"panda_finger_joint1", 0.0}, {"panda_finger_joint2", 0.0}});
  impmap::Controller controller(model, test::read_file(root + "/scenarios/panda-experiment.toml"),
                                impmap::Method::Ldmm);
  const std::array<double, 7> q0 = {0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8};
  const std::array<double, 7> vmax = {2.0, 2.0, 2.0, 2.0, 2.5, 2.5, 2.5};

  impmap_controller_output out{};
  CHECK(controller.reset(q0, {}, &out) == IMPMAP_OK);
  impmap_controller_input in{};
  double sum_of_periods = 0.0;
  int rejected = 0;

  // What a libfranka user writes: robot.control(callback) calls this every packet.
  Callback callback = [&](const RobotState& state, double period) -> JointPositions {
    JointPositions cmd;
    if (period > 0.0) {
      std::memcpy(in.wrench, state.K_F_ext_hat_K.data(), sizeof in.wrench);
      std::memcpy(in.q, state.q.data(), sizeof in.q);
      in.has_q = 1;
      in.dt = period;
      if (controller.update(in, out) != IMPMAP_OK) ++rejected;
      sum_of_periods += period;
    }  // the first call has a zero period: send the rest command
    std::memcpy(cmd.data(), out.q_cmd, sizeof in.q);
    return cmd;
  };

  RobotState state;
  state.q = q0;
  JointPositions prev = q0;
  double worst = 0.0, moved = 0.0;
  const int cycles = 20000;
  for (int k = 0; k < cycles; ++k) {
    const double period = k == 0 ? 0.0 : (k % 97 == 0 ? 2e-3 : (k % 331 == 0 ? 3e-3 : 1e-3));
    const double t = sum_of_periods + period;
    // The operator pushes the hand for 3 s, then lets go (sensor axes, bias included).
    const double push = t < 3.0 ? -20.0 * std::min(1.0, t) : 0.0;
    state.K_F_ext_hat_K = {0.8, -1.1 + push, 2.4, 0.03, 0.02, -0.04};
    const JointPositions cmd = callback(state, period);
    if (k == 0) {
      for (int i = 0; i < 7; ++i) CHECK(cmd[i] == q0[i]);
    }
    for (int i = 0; i < 7; ++i) {
      CHECK(std::isfinite(cmd[i]));
      if (period > 0.0) worst = std::max(worst, std::abs(cmd[i] - prev[i]) / (vmax[i] * period));
    }
    for (int i = 0; i < 7; ++i) moved = std::max(moved, std::abs(cmd[i] - q0[i]));
    prev = cmd;
    state.q = cmd;  // the robot follows
  }
  CHECK(rejected == 0);
  CHECK_MSG(std::abs(out.time - sum_of_periods) <= 1e-9, "time %.12f, sum of periods %.12f", out.time, sum_of_periods);
  CHECK_MSG(worst <= 1.0 + 1e-9, "a step used %.6f of the velocity limit over its period", worst);
  CHECK(moved > 1e-3);  // the push moved the arm
  std::printf("franka_callback: %d callbacks, controller time %.6f s, largest step %.3f of the velocity limit\n",
              cycles, out.time, worst);
  return test::finish("franka_callback");
}
