// Bad input gives its status code and a clear message, and nothing crashes or aborts: NULL
// pointers, an N that does not match, NaN wrenches, dt <= 0 and absurd dt, a malformed URDF
// string, an unknown tip, non-PD gains, a malformed or mistyped configuration; the C++ wrapper
// turns the building calls' statuses into typed exceptions.
//
// usage: bad_input REPO_ROOT
#include <impmap.hpp>

#include <array>
#include <cmath>
#include <cstring>
#include <string>

#include "common.hpp"

namespace {

bool has(const char* text, const char* part) { return std::strstr(text, part) != nullptr; }

template <class E, class F>
bool throws(F f, const char* part) {
  try {
    f();
  } catch (const E& e) {
    if (!has(e.what(), part)) std::fprintf(stderr, "message `%s` lacks `%s`\n", e.what(), part);
    return has(e.what(), part);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wrong exception: %s\n", e.what());
    return false;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: bad_input REPO_ROOT\n");
    return 2;
  }
  const std::string root = argv[1];
  const std::string urdf = test::read_file(root + "/robots/panda/panda.urdf");
  const std::string experiment = test::read_file(root + "/scenarios/panda-experiment.toml");
  const char* locked_names[] = {"panda_finger_joint1", "panda_finger_joint2"};
  const double locked_values[] = {0.0, 0.0};
  char err[1024];

  // Building a model: NULL, malformed, unknown tip, unknown task.
  impmap_model* model = reinterpret_cast<impmap_model*>(0x1);
  CHECK(impmap_model_from_urdf(nullptr, nullptr, "tip", nullptr, nullptr, 0, IMPMAP_TASK_POSE, &model, err,
                               sizeof err) == IMPMAP_NULL_ARG);
  CHECK(model == nullptr);
  CHECK(has(err, "`urdf_xml` is NULL"));
  CHECK(impmap_model_from_urdf("<robot name=\"r\"><link name=\"a\"></robot>", nullptr, "a", nullptr, nullptr, 0,
                               IMPMAP_TASK_POSE, &model, err, sizeof err) == IMPMAP_PARSE);
  CHECK_MSG(has(err, "robot_description") && has(err, "not a valid URDF"), "%s", err);
  CHECK(impmap_model_from_urdf(urdf.c_str(), nullptr, "no_such_link", locked_names, locked_values, 2,
                               IMPMAP_TASK_POSE, &model, err, sizeof err) == IMPMAP_PARSE);
  CHECK_MSG(has(err, "no_such_link"), "%s", err);
  CHECK(impmap_model_from_urdf(urdf.c_str(), nullptr, "panda_hand_tcp", locked_names, nullptr, 2, IMPMAP_TASK_POSE,
                               &model, err, sizeof err) == IMPMAP_NULL_ARG);
  CHECK(impmap_model_from_urdf(urdf.c_str(), nullptr, "panda_hand_tcp", locked_names, locked_values, 2, 7, &model,
                               err, sizeof err) == IMPMAP_OUT_OF_RANGE);
  CHECK_MSG(has(err, "`task` is 7"), "%s", err);
  const double nan = std::nan("");
  const double bad_lock[] = {nan, 0.0};
  CHECK(impmap_model_from_urdf(urdf.c_str(), nullptr, "panda_hand_tcp", locked_names, bad_lock, 2, IMPMAP_TASK_POSE,
                               &model, err, sizeof err) == IMPMAP_NON_FINITE);
  CHECK_MSG(has(err, "locked_values[0]") && has(err, "panda_finger_joint1"), "%s", err);
  // A short buffer holds the start of the message, NUL-terminated; NULL buffers are allowed.
  char small[8];
  std::memset(small, 'x', sizeof small);
  CHECK(impmap_model_from_urdf(nullptr, nullptr, "tip", nullptr, nullptr, 0, IMPMAP_TASK_POSE, &model, small,
                               sizeof small) == IMPMAP_NULL_ARG);
  CHECK(small[7] == '\0' && std::strlen(small) == 7);
  CHECK(impmap_model_from_urdf(nullptr, nullptr, "tip", nullptr, nullptr, 0, IMPMAP_TASK_POSE, &model, nullptr, 0) ==
        IMPMAP_NULL_ARG);
  CHECK(impmap_model_from_urdf(urdf.c_str(), nullptr, "panda_hand_tcp", locked_names, locked_values, 2,
                               IMPMAP_TASK_POSE, nullptr, err, sizeof err) == IMPMAP_NULL_ARG);

  // The C++ wrapper: typed exceptions.
  CHECK(throws<impmap::ParseError>([&] { impmap::Model::from_urdf("<robot", "tip"); }, "not a valid URDF"));
  CHECK(throws<impmap::ParseError>([&] { impmap::Model::from_urdf(urdf, "nowhere"); }, "nowhere"));
  CHECK(throws<impmap::OutOfRangeError>([&] { impmap::Model::planar(0.4, -0.3); }, "link_lengths"));

  CHECK(impmap_model_from_urdf(urdf.c_str(), nullptr, "panda_hand_tcp", locked_names, locked_values, 2,
                               IMPMAP_TASK_POSE, &model, err, sizeof err) == IMPMAP_OK);
  CHECK(impmap_model_dof(model) == 7 && impmap_model_task_dim(model) == 6);

  // Kinematics and mappings: NULL, NaN, sizes through the wrapper.
  const std::array<double, 7> q = {0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8};
  std::array<double, 3> p{};
  std::array<double, 42> J{};
  CHECK(impmap_kinematics(nullptr, q.data(), nullptr, nullptr, p.data(), nullptr, nullptr, nullptr, nullptr) ==
        IMPMAP_NULL_ARG);
  CHECK(impmap_kinematics(model, nullptr, nullptr, nullptr, p.data(), nullptr, nullptr, nullptr, nullptr) ==
        IMPMAP_NULL_ARG);
  std::array<double, 7> qnan = q;
  qnan[3] = nan;
  CHECK(impmap_kinematics(model, qnan.data(), nullptr, nullptr, p.data(), nullptr, nullptr, nullptr, nullptr) ==
        IMPMAP_NON_FINITE);
  const std::array<double, 6> wnan = {0, nan, 0, 0, 0, 0};
  CHECK(impmap_kinematics(model, q.data(), nullptr, wnan.data(), p.data(), nullptr, nullptr, nullptr, nullptr) ==
        IMPMAP_NON_FINITE);
  const impmap::Model m7 = impmap::Model::from_urdf(urdf, "panda_hand_tcp", impmap::Task::Pose, "",
                                                    {{"panda_finger_joint1", 0.0}, {"panda_finger_joint2", 0.0}});
  const std::array<double, 6> q6 = {0.1, -0.4, 0.2, -2.0, 0.1, 1.7};
  CHECK(m7.kinematics(q6, {}, {}, p, {}) == IMPMAP_DIMENSION);
  std::array<double, 36> J6{};
  CHECK(m7.kinematics(q, {}, {}, p, {}, J6) == IMPMAP_DIMENSION);
  CHECK(m7.kinematics(q, {}, {}, p, {}, J) == IMPMAP_OK);
  std::array<double, 36> I6{};
  for (int i = 0; i < 6; ++i) I6[i * 7] = 1.0;
  std::array<double, 49> Mt{};
  CHECK(impmap_map_to_joint(model, 9, q.data(), nullptr, nullptr, I6.data(), I6.data(), I6.data(), nullptr, nullptr,
                            nullptr, Mt.data(), nullptr, nullptr) == IMPMAP_OUT_OF_RANGE);
  CHECK(impmap_map_to_joint(model, IMPMAP_SMM, q.data(), nullptr, nullptr, I6.data(), nullptr, I6.data(), nullptr,
                            nullptr, nullptr, Mt.data(), nullptr, nullptr) == IMPMAP_NULL_ARG);
  std::array<double, 49> I7{};
  for (int i = 0; i < 7; ++i) I7[i * 8] = 1.0;
  CHECK(impmap_map_to_joint(model, IMPMAP_SMM, q.data(), nullptr, nullptr, I6.data(), I6.data(), I6.data(), I7.data(),
                            nullptr, nullptr, Mt.data(), nullptr, nullptr) == IMPMAP_NULL_ARG);

  // Gains: not positive definite, not symmetric, wrong dimension.
  impmap_gains* gains = nullptr;
  std::array<double, 36> neg = I6;
  neg[0] = -1.0;
  CHECK(impmap_gains_new(6, neg.data(), I6.data(), I6.data(), &gains, err, sizeof err) == IMPMAP_GAIN);
  CHECK_MSG(has(err, "mass") && has(err, "positive definite"), "%s", err);
  std::array<double, 36> skew = I6;
  skew[1] = 0.5;
  CHECK(impmap_gains_new(6, I6.data(), I6.data(), skew.data(), &gains, err, sizeof err) == IMPMAP_GAIN);
  CHECK_MSG(has(err, "stiffness") && has(err, "not symmetric"), "%s", err);
  CHECK(impmap_gains_new(4, I6.data(), I6.data(), I6.data(), &gains, err, sizeof err) == IMPMAP_DIMENSION);
  CHECK(throws<impmap::GainError>([&] { impmap::Gains g(6, I6, neg, I6); }, "damping"));

  // The controller's configuration: each refusal names its key and line.
  impmap_controller* ctl = nullptr;
  CHECK(impmap_controller_new(model, "[gains\n", IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_PARSE);
  CHECK_MSG(has(err, "line 1"), "%s", err);
  std::string cfg = experiment;
  cfg.replace(cfg.find("stiffness = [300.0"), 18, "stiffness = [-300.0");
  CHECK(impmap_controller_new(model, cfg.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_GAIN);
  CHECK_MSG(has(err, "gains.stiffness") && has(err, "line 43"), "%s", err);
  cfg = experiment;
  cfg.replace(cfg.find("substeps = 1"), 12, "substep = 1");
  CHECK(impmap_controller_new(model, cfg.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_PARSE);
  CHECK_MSG(has(err, "unknown field `substep`"), "%s", err);
  cfg = experiment;
  cfg.replace(cfg.find("cutoff_hz = 20.0"), 16, "cutoff_hz = -20.0");
  CHECK(impmap_controller_new(model, cfg.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_OUT_OF_RANGE);
  CHECK_MSG(has(err, "controller.sensor.cutoff_hz"), "%s", err);
  cfg = experiment;
  cfg.replace(cfg.find("joints = [0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]"), 46, "joints = [0.1, -0.4, 0.2]");
  CHECK(impmap_controller_new(model, cfg.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_DIMENSION);
  CHECK_MSG(has(err, "equilibrium.joints") && has(err, "expected 7"), "%s", err);
  cfg = experiment;
  const std::string methods = "methods = [\"smm\", \"cct\", \"ldmm\"]";
  cfg.replace(cfg.find(methods), methods.size(), "methods = [\"smm\"]");
  CHECK(impmap_controller_new(model, cfg.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_OUT_OF_RANGE);
  CHECK_MSG(has(err, "controller.methods"), "%s", err);
  cfg = experiment.substr(0, experiment.find("[nullspace]"));
  CHECK(impmap_controller_new(model, cfg.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_PARSE);
  CHECK_MSG(has(err, "[nullspace]") && has(err, "redundant"), "%s", err);
  CHECK(impmap_controller_new(model, experiment.c_str(), 5, &ctl, err, sizeof err) == IMPMAP_OUT_OF_RANGE);
  CHECK(impmap_controller_new(nullptr, experiment.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_NULL_ARG);
  CHECK(ctl == nullptr);

  // The controller's real-time calls.
  CHECK(impmap_controller_new(model, experiment.c_str(), IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_OK);
  impmap_controller_output out{};
  impmap_controller_input in{};
  CHECK(impmap_controller_reset(ctl, q.data(), nullptr, 6, &out) == IMPMAP_DIMENSION);
  CHECK(impmap_controller_reset(ctl, nullptr, nullptr, 7, &out) == IMPMAP_NULL_ARG);
  CHECK(impmap_controller_reset(ctl, qnan.data(), nullptr, 7, &out) == IMPMAP_NON_FINITE);
  std::array<double, 7> far = q;
  far[0] += 0.5;
  CHECK(impmap_controller_reset(ctl, far.data(), nullptr, 7, &out) == IMPMAP_OUT_OF_RANGE);
  CHECK(impmap_controller_reset(ctl, q.data(), nullptr, 7, &out) == IMPMAP_OK);
  CHECK(impmap_controller_update(nullptr, &in, &out) == IMPMAP_NULL_ARG);
  CHECK(impmap_controller_update(ctl, nullptr, &out) == IMPMAP_NULL_ARG);
  CHECK(impmap_controller_update(ctl, &in, nullptr) == IMPMAP_NULL_ARG);
  const double bias[6] = {0.8, -1.1, 2.4, 0.03, 0.02, -0.04};
  std::memcpy(in.wrench, bias, sizeof bias);
  in.wrench[1] -= 20.0;
  in.dt = 1e-3;
  for (int k = 0; k < 200; ++k) CHECK(impmap_controller_update(ctl, &in, &out) == IMPMAP_OK);
  CHECK(out.qd_cmd[0] != 0.0);
  const double time_before = out.time;
  const struct {
    double dt, w;
    impmap_status want;
  } cases[] = {{1e-3, nan, IMPMAP_NON_FINITE}, {0.0, 0.0, IMPMAP_OUT_OF_RANGE}, {-1e-3, 0.0, IMPMAP_OUT_OF_RANGE},
               {1e6, 0.0, IMPMAP_OUT_OF_RANGE}, {nan, 0.0, IMPMAP_NON_FINITE},   {1e-3, 1e3, IMPMAP_OUT_OF_RANGE}};
  for (const auto& c : cases) {
    impmap_controller_input bad = in;
    bad.dt = c.dt;
    bad.wrench[1] += c.w;
    const impmap_status s = impmap_controller_update(ctl, &bad, &out);
    CHECK_MSG(s == c.want, "dt %g, wrench %g: status %d (%s)", c.dt, c.w, int(s), impmap_status_message(s));
    CHECK(out.flags & IMPMAP_FLAG_HELD);
    for (int i = 0; i < 7; ++i) CHECK(std::isfinite(out.q_cmd[i]) && std::isfinite(out.qd_cmd[i]));
  }
  CHECK(out.time < time_before + 3.5e-3);  // rejected periods do not advance the clock
  in.has_q = 1;
  std::memcpy(in.q, qnan.data(), sizeof in.q);
  CHECK(impmap_controller_update(ctl, &in, &out) == IMPMAP_NON_FINITE);
  in.has_q = 0;
  CHECK(impmap_controller_update(ctl, &in, &out) == IMPMAP_OK);
  // Gains of another task dimension.
  const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  CHECK(impmap_gains_new(3, I3, I3, I3, &gains, err, sizeof err) == IMPMAP_OK);
  CHECK(impmap_controller_set_gains(ctl, gains) == IMPMAP_DIMENSION);
  CHECK(impmap_controller_set_gains(ctl, nullptr) == IMPMAP_NULL_ARG);
  impmap_gains_free(gains);
  CHECK(std::strcmp(impmap_status_message(IMPMAP_GAIN), "a gain matrix is not symmetric positive (semi-)definite") == 0);
  CHECK(std::strcmp(impmap_status_message(impmap_status(99)), "unknown status") == 0);

  // Freeing NULL does nothing.
  impmap_controller_free(nullptr);
  impmap_model_free(nullptr);
  impmap_gains_free(nullptr);
  impmap_controller_free(ctl);
  impmap_model_free(model);
  return test::finish("bad_input");
}
