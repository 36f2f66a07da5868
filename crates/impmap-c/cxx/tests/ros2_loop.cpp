// A ros2_control-shaped controller with no ROS: on_configure builds the model from the URDF
// string (as `robot_description` arrives) and the controller from the shipped Panda
// experiment's configuration, on_activate resets from the joint state, and update(time,
// period) runs at 1 kHz with periods jittered in [0.9, 1.1] ms for 10^4 cycles, a
// WrenchStamped-like reading each cycle. Its commands (and tracking torques) must equal, bit
// for bit, those of the Rust controller `impmap experiment` builds from the same file, fed the
// same wrenches and periods (examples/reference_loop.rs).
//
// usage: ros2_loop REPO_ROOT REFERENCE_LOOP WORK_DIR
#include <impmap.hpp>

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cstring>
#include <optional>

#include "common.hpp"

namespace {

constexpr double kKp = 400.0, kKd = 40.0;

struct Wrench {  // geometry_msgs/msg/WrenchStamped's payload: force, torque (sensor frame)
  std::array<double, 3> force{}, torque{};
};

/// The shape of a ros2_control ChainableControllerInterface, with the impmap calls inside.
class AdmittanceController {
 public:
  // on_configure: not real-time; builds everything.
  bool on_configure(const std::string& robot_description, const std::string& params) {
    model_.emplace(impmap::Model::from_urdf(robot_description, "panda_hand_tcp", impmap::Task::Pose, "",
                                            {{"panda_finger_joint1", 0.0}, {"panda_finger_joint2", 0.0}}));
    controller_.emplace(*model_, params, method_);
    return controller_->dof() == 7;
  }
  // on_activate: in the real-time loop; resets from the joint state interfaces.
  impmap_status on_activate(const std::array<double, 7>& q, const std::array<double, 7>& qd) {
    impmap_status s = controller_->reset(q, qd, &out_);
    q_state_ = q;
    qd_state_ = qd;
    return s;
  }
  // update_reference_from_subscribers: the latest wrench from the realtime buffer.
  void update_reference_from_subscribers(const Wrench& w) {
    for (int i = 0; i < 3; ++i) {
      in_.wrench[i] = w.force[i];
      in_.wrench[3 + i] = w.torque[i];
    }
  }
  // update_and_write_commands(time, period): one cycle; writes the command interfaces.
  impmap_status update_and_write_commands(double /*time*/, double period) {
    in_.dt = period;
    std::memcpy(in_.q, q_state_.data(), sizeof in_.q);
    std::memcpy(in_.qd, qd_state_.data(), sizeof in_.qd);
    in_.has_q = 1;
    in_.has_qd = 1;
    const impmap_status s = controller_->update(in_, out_);
    // The hardware follows exactly: next cycle's state interfaces read the command.
    std::memcpy(q_state_.data(), out_.q_cmd, sizeof in_.q);
    std::memcpy(qd_state_.data(), out_.qd_cmd, sizeof in_.qd);
    return s;
  }
  const impmap_controller_output& output() const { return out_; }
  void set_method(impmap::Method m) { method_ = m; }

 private:
  impmap::Method method_ = impmap::Method::Ldmm;
  std::optional<impmap::Model> model_;
  std::optional<impmap::Controller> controller_;
  impmap_controller_input in_{};
  impmap_controller_output out_{};
  std::array<double, 7> q_state_{}, qd_state_{};
};

std::string hex(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  char s[17];
  std::snprintf(s, sizeof s, "%016" PRIx64, b);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: ros2_loop REPO_ROOT REFERENCE_LOOP WORK_DIR\n");
    return 2;
  }
  const std::string root = argv[1], reference = argv[2], work = argv[3];
  const std::string urdf = test::read_file(root + "/robots/panda/panda.urdf");
  const std::string experiment = root + "/scenarios/panda-experiment.toml";
  // The experiment file as is, plus the tracking gains of the torque output.
  const std::string params = test::read_file(experiment) + "\n[controller.tracking]\nstiffness = " +
                             std::to_string(kKp) + "\ndamping = " + std::to_string(kKd) + "\n";
  const std::array<double, 7> q0 = {0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8};
  const std::array<double, 7> zero{};
  const std::array<double, 6> bias = {0.8, -1.1, 2.4, 0.03, 0.02, -0.04};

  const std::pair<impmap::Method, const char*> methods[] = {
      {impmap::Method::Smm, "smm"}, {impmap::Method::Cct, "cct"}, {impmap::Method::Ldmm, "ldmm"}};
  for (const auto& [method, name] : methods) {
    AdmittanceController c;
    c.set_method(method);
    CHECK(c.on_configure(urdf, params));
    CHECK(c.on_activate(q0, zero) == IMPMAP_OK);

    test::Rng rng(20260101);
    std::string inputs, outputs;
    double t = 0.0;
    int held = 0, moving = 0;
    const int cycles = 10000;
    for (int k = 0; k < cycles; ++k) {
      const double period = rng.uniform(0.9e-3, 1.1e-3);
      // An operator's push along the sensor's y axis ramping over 2 s, sensor noise, the bias;
      // one NaN reading and one zero period to exercise the held cycles.
      const double push = -25.0 * std::min(1.0, t / 2.0);
      Wrench w;
      for (int i = 0; i < 3; ++i) {
        w.force[i] = bias[i] + rng.uniform(-0.05, 0.05);
        w.torque[i] = bias[3 + i] + rng.uniform(-0.0025, 0.0025);
      }
      w.force[1] += push;
      w.force[0] += 0.7 * push;
      if (k == 5000) w.force[2] = std::nan("");
      const double dt = k == 7000 ? 0.0 : period;
      c.update_reference_from_subscribers(w);
      const impmap_status s = c.update_and_write_commands(t, dt);
      CHECK(s == IMPMAP_OK || k == 5000 || k == 7000);
      if (k == 5000) CHECK(s == IMPMAP_NON_FINITE);
      if (k == 7000) CHECK(s == IMPMAP_OUT_OF_RANGE);
      const auto& o = c.output();
      held += (o.flags & IMPMAP_FLAG_HELD) != 0;
      moving += o.qd_cmd[0] != 0.0;
      CHECK(o.tau_valid == 1);
      inputs += hex(dt);
      for (int i = 0; i < 3; ++i) inputs += " " + hex(w.force[i]);
      for (int i = 0; i < 3; ++i) inputs += " " + hex(w.torque[i]);
      inputs += "\n";
      for (const double* a : {o.q_cmd, o.qd_cmd, o.qdd_cmd, o.tau})
        for (int i = 0; i < 7; ++i) outputs += hex(a[i]) + " ";
      char bits[8];
      std::snprintf(bits, sizeof bits, "%04x", o.status_bits);
      outputs += std::string(bits) + "\n";
      t += period;
    }
    CHECK(held == 2);
    CHECK(moving > cycles / 2);

    const std::string in_path = work + "/ros2_loop_" + name + "_inputs.txt";
    const std::string out_path = work + "/ros2_loop_" + name + "_reference.txt";
    {
      std::ofstream f(in_path, std::ios::binary);
      f << inputs;
    }
    test::run("'" + reference + "' '" + experiment + "' " + name + " " + std::to_string(kKp) + " " +
              std::to_string(kKd) + " '" + in_path + "' '" + out_path + "'");
    const std::string expected = test::read_file(out_path);
    CHECK_MSG(expected.size() == outputs.size(), "%s: %zu bytes of reference commands, %zu from C", name,
              expected.size(), outputs.size());
    if (expected != outputs) {
      std::size_t line = 1, at = 0;
      while (at < expected.size() && at < outputs.size() && expected[at] == outputs[at]) line += expected[at++] == '\n';
      CHECK_MSG(false, "%s: the C commands differ from the Rust controller's first at cycle %zu", name, line);
    } else {
      std::printf("%s: %d cycles, commands and torques equal the Rust controller's bit for bit\n", name, cycles);
    }
  }
  return test::finish("ros2_loop");
}
