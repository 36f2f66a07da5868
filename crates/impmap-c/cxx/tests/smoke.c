/* C11 smoke test: the planar FUM SCARA arm through the plain C interface, against closed forms
 * (spec §4: x = l1 c1 + l2 c12, y = l1 s1 + l2 s12), and its admittance controller. */
#include <impmap.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

static int failures = 0;
#define CHECK(cond)                                                             \
  do {                                                                          \
    if (!(cond)) {                                                              \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                               \
    }                                                                           \
  } while (0)

static int close_to(double a, double b, double tol) { return fabs(a - b) <= tol; }

int main(void) {
  char err[512];
  impmap_model* model = NULL;
  CHECK(impmap_model_fum_scara(&model, err, sizeof err) == IMPMAP_OK);
  CHECK(err[0] == '\0');
  CHECK(impmap_model_dof(model) == 2);
  CHECK(impmap_model_task_dim(model) == 2);
  CHECK(strcmp(impmap_model_joint_name(model, 1), "joint2") == 0);
  CHECK(impmap_model_joint_name(model, 2) == NULL);

  const double l1 = 0.4, l2 = 0.3;
  const double q[2] = {0.3, 1.1}, qd[2] = {0.5, -0.2};
  double p[3], R[9], J[4], Jd[4];
  CHECK(impmap_kinematics(model, q, qd, NULL, p, R, J, Jd, NULL) == IMPMAP_OK);
  const double c1 = cos(q[0]), s1 = sin(q[0]), c12 = cos(q[0] + q[1]), s12 = sin(q[0] + q[1]);
  CHECK(close_to(p[0], l1 * c1 + l2 * c12, 1e-15));
  CHECK(close_to(p[1], l1 * s1 + l2 * s12, 1e-15));
  CHECK(p[2] == 0.0);
  /* Column-major 2x2: J = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]]. */
  CHECK(close_to(J[0], -l1 * s1 - l2 * s12, 1e-15));
  CHECK(close_to(J[1], l1 * c1 + l2 * c12, 1e-15));
  CHECK(close_to(J[2], -l2 * s12, 1e-15));
  CHECK(close_to(J[3], l2 * c12, 1e-15));
  /* R turns about z by q1 + q2. */
  CHECK(close_to(R[0], c12, 1e-15) && close_to(R[1], s12, 1e-15) && close_to(R[3], -s12, 1e-15));

  /* SMM's stiffness J^T K J with K = diag(100, 200). */
  const double Mx[4] = {10, 0, 0, 10}, Dx[4] = {100, 0, 0, 100}, Kx[4] = {100, 0, 0, 200};
  double Mt[4], Dt[4], Kt[4];
  CHECK(impmap_map_to_joint(model, IMPMAP_SMM, q, qd, NULL, Mx, Dx, Kx, NULL, NULL, NULL, Mt, Dt, Kt) == IMPMAP_OK);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      const double want = J[0 + 2 * r] * 100 * J[0 + 2 * c] + J[1 + 2 * r] * 200 * J[1 + 2 * c];
      CHECK(close_to(Kt[r + 2 * c], want, 1e-12));
    }

  /* The paper's controller (Table 2 gains), pushed along -y: the command moves along -y only. */
  const char* config =
      "[gains]\nmass = [25.0, 25.0]\ndamping = [125.0, 125.0]\nstiffness = [50.0, 50.0]\n"
      "[equilibrium]\nunit = \"deg\"\njoints = [0.0, 90.0]\n"
      "[controller]\nmethods = [\"ldmm\"]\n[controller.sensor]\nkeep_axes = [false, true]\n";
  impmap_controller* ctl = NULL;
  CHECK(impmap_controller_new(model, config, IMPMAP_LDMM, &ctl, err, sizeof err) == IMPMAP_OK);
  impmap_controller_output out;
  memset(&out, 0, sizeof out);
  const double q0[2] = {0.0, 1.5707963267948966};
  CHECK(impmap_controller_reset(ctl, q0, NULL, 2, &out) == IMPMAP_OK);
  CHECK(close_to(out.x_cmd[0], 0.4, 1e-12) && close_to(out.x_cmd[1], 0.3, 1e-12));
  impmap_controller_input in;
  memset(&in, 0, sizeof in);
  in.wrench[0] = 0.3;
  in.wrench[1] = -10.0;
  in.dt = 1e-3;
  for (int k = 0; k < 1000; ++k) CHECK(impmap_controller_update(ctl, &in, &out) == IMPMAP_OK);
  CHECK(out.x_cmd[1] < 0.3 - 0.05);
  CHECK(close_to(out.x_cmd[0], 0.4, 1e-9));
  CHECK(close_to(out.time, 1.0, 1e-9));
  CHECK(out.n == 2 && out.m == 2);

  impmap_controller_free(ctl);
  impmap_model_free(model);
  if (failures) {
    fprintf(stderr, "c_smoke: %d check(s) failed\n", failures);
    return 1;
  }
  printf("c_smoke: all checks passed\n");
  return 0;
}
