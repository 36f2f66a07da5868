// 0 allocations (malloc, calloc, realloc, free, aligned forms) in reset, update, set_gains,
// impmap_kinematics and impmap_map_to_joint over 10^5 cycles of the Panda pose task with null
// space (the shipped experiment's configuration), counted by the interposer of
// counting_malloc.c. Built without sanitizers (they replace malloc) and linked statically.
//
// usage: no_alloc REPO_ROOT
#include <impmap.hpp>

#include <array>
#include <cstring>

#include "common.hpp"

extern "C" {
extern volatile int impmap_test_counting;
extern volatile long impmap_test_allocations;
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: no_alloc REPO_ROOT\n");
    return 2;
  }
  const std::string root = argv[1];
  const impmap::Model model = impmap::Model::from_urdf(test::read_file(root + "/robots/panda/panda.urdf"),
                                                       "panda_hand_tcp", impmap::Task::Pose, "",
                                                       {{"panda_finger_joint1", 0.0}, {"panda_finger_joint2", 0.0}});
  const std::string cfg = test::read_file(root + "/scenarios/panda-experiment.toml") +
                          "\n[controller.tracking]\nstiffness = 400.0\ndamping = 40.0\n";
  impmap::Controller controller(model, cfg, impmap::Method::Ldmm);
  std::array<double, 36> m{}, d{}, k{}, m2{}, d2{}, k2{};
  for (int i = 0; i < 6; ++i) {
    m[i * 7] = i < 3 ? 5.0 : 0.05;
    d[i * 7] = i < 3 ? 80.0 : 1.0;
    k[i * 7] = i < 3 ? 300.0 : 10.0;
    m2[i * 7] = 2 * m[i * 7];
    d2[i * 7] = 2 * d[i * 7];
    k2[i * 7] = 2 * k[i * 7];
  }
  const impmap::Gains soft(6, m, d, k), stiff(6, m2, d2, k2);
  std::array<double, 49> mn{}, dn{}, kn{};
  for (int i = 0; i < 7; ++i) {
    mn[i * 8] = 0.2;
    dn[i * 8] = 4.0;
    kn[i * 8] = 10.0;
  }
  const std::array<double, 7> q0 = {0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8};
  const std::array<double, 7> zero{};
  impmap_controller_input in{};
  impmap_controller_output out{};
  std::array<double, 3> p{};
  std::array<double, 9> R{};
  std::array<double, 42> J{}, Jd{}, Kq{};
  std::array<double, 49> Kg{}, Mt{}, Dt{}, Kt{};
  const double bias[6] = {0.8, -1.1, 2.4, 0.03, 0.02, -0.04};
  test::Rng rng(7);

  // The interposer sees the library's allocations: building gains allocates.
  impmap_test_allocations = 0;
  impmap_test_counting = 1;
  { impmap::Gains probe(6, m, d, k); }
  impmap_test_counting = 0;
  const long building = impmap_test_allocations;
  CHECK_MSG(building > 0, "building gains counted %ld allocations", building);

  long ok = 0;
  impmap_test_allocations = 0;
  impmap_test_counting = 1;
  for (int c = 0; c < 100000; ++c) {
    if (c % 2000 == 0) ok += controller.reset(q0, zero, &out) == IMPMAP_OK;
    if (c % 500 == 250) ok += controller.set_gains((c / 500) % 2 ? stiff : soft) == IMPMAP_OK;
    std::memcpy(in.wrench, bias, sizeof bias);
    in.wrench[1] += -20.0 + rng.uniform(-0.1, 0.1);
    in.dt = rng.uniform(0.9e-3, 1.1e-3);
    std::memcpy(in.q, out.q_cmd, sizeof in.q);
    std::memcpy(in.qd, out.qd_cmd, sizeof in.qd);
    in.has_q = in.has_qd = 1;
    ok += controller.update(in, out) == IMPMAP_OK;
    const double* q = out.q_cmd;
    ok += impmap_kinematics(model.get(), q, out.qd_cmd, out.force, p.data(), R.data(), J.data(), Jd.data(),
                            Kg.data()) == IMPMAP_OK;
    ok += impmap_map_to_joint(model.get(), (c % 3), q, out.qd_cmd, out.force, m.data(), d.data(), k.data(), mn.data(),
                              dn.data(), kn.data(), Mt.data(), Dt.data(), c % 3 == 2 ? Kq.data() : Kt.data()) ==
          IMPMAP_OK;
  }
  impmap_test_counting = 0;
  const long cycles = impmap_test_allocations;
  CHECK_MSG(cycles == 0, "%ld allocations in 10^5 cycles", cycles);
  CHECK_MSG(ok == 50 + 200 + 3 * 100000, "%ld calls succeeded", ok);
  std::printf("no_alloc: %ld allocations while building gains, %ld in 10^5 cycles of reset/update/set_gains/"
              "kinematics/map_to_joint\n",
              building, cycles);
  return test::finish("no_alloc");
}
