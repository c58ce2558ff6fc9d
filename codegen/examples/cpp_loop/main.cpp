// main.cpp -- a C++17 client of the installed fxt-nn controller library (fxtsym export-c).
//
// The paper's 1 kHz loop (Section IV) against this program's own model of the two-link arm:
// per sample t_k = k DT the library gives the planner's x_d and the sensed bound k_c
// (fxtsym_fxt_nn_scenario_inputs) and the F/T sensor's f_e (fxtsym_fxt_nn_scenario_force),
// fxtsym_fxt_nn_step_update computes tau and advances the controller state to t_k + DT, and the arm
// below moves by one classical RK4 step over the sample with tau held and f_e evaluated at the
// stage times (the scheme of `fxtsym simulate`). The arm is written from the paper, not taken
// from the library: M(q) and G(q) of Section IV, C(q, dq) from the Christoffel symbols of M, the
// disturbance F of Section IV and the human torque J^T f_e of (eq1).
//
// --admittance library (default): the controller's own update of its admittance error
//   e = [x_r - x_d; dx_r - dx_d] (exact zero-order hold of (eq10), f_e held over the sample): the
//   deployment loop.
// --admittance rk4: (eq10) integrated here by the same RK4 step as the arm (f_e at the stage times)
//   and written into the state's e after each update: the scheme of `fxtsym simulate`, which this
//   mode reproduces to round-off.
//
// Output (stdout): one "key value..." line each, numbers with %.17g; "rmse" is the per-axis RMSE of
// x - x_r over the samples t_0 .. t_N. --trajectory FILE writes every --every-th sample as
//   t q1 q2 dq1 dq2 x1 x2 x_r1 x_r2 tau1 tau2 fe1 fe2
// Exit code 0: ran, every status OK; 1: some sample's status was an error (counted in not_ok, the
// first one reported on stderr) or the trajectory file could not be written; 2: bad option.
#include <array>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fxtsym_fxt_nn.h"

namespace {

constexpr std::size_t N = FXTSYM_FXT_NN_N;
constexpr std::size_t M = FXTSYM_FXT_NN_M;
static_assert(N == 2 && M == 2, "this client models the two-link arm of Section IV");
using Vec2 = std::array<double, 2>;

// ------------------------------------------------------------------------- the arm (Section IV)

// Table I; g is not printed in the paper (9.81 m/s^2 assumed, as fxtsym does)
constexpr double kM1 = 1.5, kM2 = 1.0, kL1 = 0.3, kL2 = 0.3, kG = 9.81;
constexpr Vec2 kQ0 = {0.5236, 2.0944};  // q(0) of Table I [rad], dq(0) = 0

// (eq10) of Table I, per task axis: k_m e'' + k_b e' + k_k e = f_e
constexpr double kKm = 20.0, kKb = 20.0, kKk = 100.0;

Vec2 forward_kinematics(const Vec2 &q)
{
  return {kL1 * std::cos(q[0]) + kL2 * std::cos(q[0] + q[1]), kL1 * std::sin(q[0]) + kL2 * std::sin(q[0] + q[1])};
}

// ddq of (eq1): M ddq + C dq + G + F = tau + J^T f_e
Vec2 joint_acceleration(const Vec2 &q, const Vec2 &dq, const Vec2 &tau, const Vec2 &fe)
{
  const double c1 = std::cos(q[0]), s1 = std::sin(q[0]), c2 = std::cos(q[1]), s2 = std::sin(q[1]);
  const double c12 = std::cos(q[0] + q[1]), s12 = std::sin(q[0] + q[1]);
  const double a = kM2 * kL1 * kL2;
  const double Mq[2][2] = {{(kM1 + kM2) * kL1 * kL1 + kM2 * kL2 * kL2 + 2 * a * c2, kM2 * kL2 * kL2 + a * c2},
                           {kM2 * kL2 * kL2 + a * c2, kM2 * kL2 * kL2}};
  // dM/dq_k (M depends on q2 only); C_ij = sum_k Gamma_ijk dq_k with the Christoffel symbols
  // Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2, the C that makes dM/dt - 2C skew
  const double dM[2][2][2] = {{{0, 0}, {0, 0}}, {{-2 * a * s2, -a * s2}, {-a * s2, 0}}};  // dM[k][i][j]
  double C[2][2] = {{0, 0}, {0, 0}};
  for (std::size_t i = 0; i < 2; ++i)
    for (std::size_t j = 0; j < 2; ++j)
      for (std::size_t k = 0; k < 2; ++k)
        C[i][j] += 0.5 * (dM[k][i][j] + dM[j][i][k] - dM[i][j][k]) * dq[k];
  const double G[2] = {(kM1 + kM2) * kL1 * kG * c1 + kM2 * kL2 * kG * c12, kM2 * kL2 * kG * c12};
  const double f = 4 * c1 * s2 + 6 * c1 * c1 - 2;  // Section IV's disturbance F = [f, -f]
  const double F[2] = {f, -f};
  const double J[2][2] = {{-kL1 * s1 - kL2 * s12, -kL2 * s12}, {kL1 * c1 + kL2 * c12, kL2 * c12}};
  double rhs[2];
  for (std::size_t i = 0; i < 2; ++i)
    rhs[i] = tau[i] + J[0][i] * fe[0] + J[1][i] * fe[1] - C[i][0] * dq[0] - C[i][1] * dq[1] - G[i] - F[i];
  const double det = Mq[0][0] * Mq[1][1] - Mq[0][1] * Mq[1][0];  // M is positive definite
  return {(Mq[1][1] * rhs[0] - Mq[0][1] * rhs[1]) / det, (Mq[0][0] * rhs[1] - Mq[1][0] * rhs[0]) / det};
}

// y = [q, dq, e, de]: the arm, and (eq10) in the admittance error (used in --admittance rk4 only)
using State = std::array<double, 2 * N + 2 * M>;

State rate(const State &y, const Vec2 &tau, const Vec2 &fe)
{
  const Vec2 ddq = joint_acceleration({y[0], y[1]}, {y[2], y[3]}, tau, fe);
  State r{};
  r[0] = y[2];
  r[1] = y[3];
  r[2] = ddq[0];
  r[3] = ddq[1];
  for (std::size_t i = 0; i < M; ++i) {
    r[4 + i] = y[6 + i];
    r[6 + i] = (fe[i] - kKb * y[6 + i] - kKk * y[4 + i]) / kKm;
  }
  return r;
}

Vec2 human_force(double t)
{
  Vec2 fe{};
  fxtsym_fxt_nn_scenario_force(t, fe.data());
  return fe;
}

// one classical RK4 step over [t, t + h], tau held, f_e at the stage times t, t + h/2, t + h
State rk4_step(double t, double h, const State &y, const Vec2 &tau)
{
  auto axpy = [](const State &a, double s, const State &b) {
    State r{};
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = a[i] + s * b[i];
    return r;
  };
  const Vec2 fe0 = human_force(t), fe_half = human_force(t + h / 2), fe1 = human_force(t + h);
  const State k1 = rate(y, tau, fe0);
  const State k2 = rate(axpy(y, h / 2, k1), tau, fe_half);
  const State k3 = rate(axpy(y, h / 2, k2), tau, fe_half);
  const State k4 = rate(axpy(y, h, k3), tau, fe1);
  State out{};
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = y[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return out;
}

// ------------------------------------------------------------------------- options

struct Options {
  double t_final = 60.0;    // [s], a positive multiple of DT
  bool rk4 = false;         // --admittance rk4
  std::string trajectory;   // empty: none
  long every = 1;           // trajectory row every this many samples
};

[[noreturn]] void usage_error(const std::string &msg)
{
  std::fprintf(stderr, "cpp_loop: %s (see cpp_loop --help)\n", msg.c_str());
  std::exit(2);
}

void print_help()
{
  std::printf("usage: cpp_loop [--t-final S] [--admittance library|rk4] [--trajectory FILE] [--every N]\n"
              "  --t-final S        duration [s], a positive multiple of DT = %g s (default 60)\n"
              "  --admittance MODE  library: the controller's update of e (default); rk4: (eq10) by the\n"
              "                     arm's RK4 step, as `fxtsym simulate`\n"
              "  --trajectory FILE  write t q dq x x_r tau fe every --every samples\n"
              "  --every N          trajectory decimation, an integer >= 1 (default 1)\n",
              FXTSYM_FXT_NN_DT);
}

Options parse_options(int argc, char **argv)
{
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string opt = argv[i];
    if (opt == "-h" || opt == "--help") {
      print_help();
      std::exit(0);
    }
    if (opt != "--t-final" && opt != "--admittance" && opt != "--trajectory" && opt != "--every")
      usage_error("unknown option " + opt);
    if (i + 1 >= argc) usage_error(opt + " needs a value");
    const std::string val = argv[++i];
    char *end = nullptr;
    errno = 0;
    if (opt == "--t-final") {
      o.t_final = std::strtod(val.c_str(), &end);
      const double n = std::round(o.t_final / FXTSYM_FXT_NN_DT);
      if (val.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(o.t_final) || o.t_final <= 0 ||
          std::fabs(n * FXTSYM_FXT_NN_DT - o.t_final) > 1e-9 * o.t_final || n > 1e9) {
        char dt[32];
        std::snprintf(dt, sizeof dt, "%g", FXTSYM_FXT_NN_DT);
        usage_error("--t-final must be a positive multiple of DT = " + std::string(dt) +
                    " s (at most 1e9 samples), got '" + val + "'");
      }
    } else if (opt == "--admittance") {
      if (val != "library" && val != "rk4")
        usage_error("--admittance must be 'library' or 'rk4', got '" + val + "'");
      o.rk4 = val == "rk4";
    } else if (opt == "--trajectory") {
      if (val.empty()) usage_error("--trajectory needs a file name");
      o.trajectory = val;
    } else {
      o.every = std::strtol(val.c_str(), &end, 10);
      if (val.empty() || *end != '\0' || errno == ERANGE || o.every < 1)
        usage_error("--every must be an integer >= 1, got '" + val + "'");
    }
  }
  return o;
}

void print_row(std::FILE *f, const char *key, const double *v, std::size_t n)
{
  std::fprintf(f, "%s", key);
  for (std::size_t i = 0; i < n; ++i) std::fprintf(f, " %.17g", v[i]);
  std::fputc('\n', f);
}

}  // namespace

int main(int argc, char **argv)
{
  const Options opt = parse_options(argc, argv);
  // the trajectory goes to FILE.part, renamed to FILE only when complete (never a half-written file)
  const std::string part = opt.trajectory + ".part";
  std::FILE *traj = nullptr;
  if (!opt.trajectory.empty()) {
    traj = std::fopen(part.c_str(), "w");
    if (traj == nullptr) usage_error("--trajectory: cannot write " + part);
    std::fprintf(traj, "# t q1 q2 dq1 dq2 x1 x2 x_r1 x_r2 tau1 tau2 fe1 fe2 (SI; tau applied over [t, t + DT))\n");
  }

  fxtsym_fxt_nn_state s;
  fxtsym_fxt_nn_inputs in;
  fxtsym_fxt_nn_init(&s);  // e = 0 (x_r(0) = x_d(0)), W = 0, origin = fk(q(0)) so that x(0) = 0
  State y{};
  y[0] = kQ0[0];
  y[1] = kQ0[1];
  const long n_samples = std::lround(opt.t_final / FXTSYM_FXT_NN_DT);
  Vec2 sq_err{};
  long not_ok = 0;
  double t = 0.0;
  Vec2 x{}, tau{}, fe{};
  for (long k = 0; k <= n_samples; ++k) {
    t = static_cast<double>(k) * FXTSYM_FXT_NN_DT;
    const Vec2 q = {y[0], y[1]}, dq = {y[2], y[3]};
    fxtsym_fxt_nn_scenario_inputs(t, &in);
    fe = human_force(t);
    const Vec2 p = forward_kinematics(q);
    Vec2 x_r{};
    for (std::size_t i = 0; i < M; ++i) {
      x[i] = p[i] - s.origin[i];
      x_r[i] = in.x_d[i] + s.e[i];
      sq_err[i] += (x[i] - x_r[i]) * (x[i] - x_r[i]);
    }
    int st;
    if (k < n_samples) {
      // (eq10) from the state before the update: the rk4 mode replaces the library's new e below
      for (std::size_t i = 0; i < 2 * M; ++i) y[2 * N + i] = s.e[i];
      st = fxtsym_fxt_nn_step_update(t, FXTSYM_FXT_NN_DT, q.data(), dq.data(), fe.data(), &in, &s, tau.data());
    } else {  // the last sample: its torque only (logged like `fxtsym simulate` does)
      st = fxtsym_fxt_nn_step(t, q.data(), dq.data(), fe.data(), &in, &s, tau.data());
    }
    if (st != FXTSYM_FXT_NN_OK && st != FXTSYM_FXT_NN_SATURATED) {
      if (not_ok++ == 0)
        std::fprintf(stderr, "cpp_loop: t = %.17g s: status %d (%s); tau = 0 applied\n", t, st,
                     fxtsym_fxt_nn_status_string(st));
    }
    if (traj != nullptr && k % opt.every == 0) {
      const double row[13] = {t, q[0], q[1], dq[0], dq[1], x[0], x[1], x_r[0], x_r[1], tau[0], tau[1], fe[0], fe[1]};
      std::fprintf(traj, "%.17g", row[0]);
      for (int i = 1; i < 13; ++i) std::fprintf(traj, " %.17g", row[i]);
      std::fputc('\n', traj);
    }
    if (k == n_samples) break;
    y = rk4_step(t, FXTSYM_FXT_NN_DT, y, tau);
    if (opt.rk4)
      for (std::size_t i = 0; i < 2 * M; ++i) s.e[i] = y[2 * N + i];
  }

  int rc = not_ok > 0 ? 1 : 0;
  if (traj != nullptr) {
    const bool ok = std::ferror(traj) == 0;
    if (std::fclose(traj) != 0 || !ok || std::rename(part.c_str(), opt.trajectory.c_str()) != 0) {
      std::fprintf(stderr, "cpp_loop: --trajectory: could not write %s\n", opt.trajectory.c_str());
      std::remove(part.c_str());
      rc = 1;
    }
  }
  const double n_rows = static_cast<double>(n_samples + 1);
  const double rmse[M] = {std::sqrt(sq_err[0] / n_rows), std::sqrt(sq_err[1] / n_rows)};
  std::printf("# fxt-nn (%s) against cpp_loop's two-link arm, %ld samples of DT = %g s\n",
              opt.rk4 ? "admittance rk4" : "admittance library", n_samples + 1, FXTSYM_FXT_NN_DT);
  std::printf("admittance %s\n", opt.rk4 ? "rk4" : "library");
  print_row(stdout, "rmse", rmse, M);  // x - x_r per axis [m]
  print_row(stdout, "final_t", &t, 1);
  print_row(stdout, "final_q", y.data(), N);
  print_row(stdout, "final_dq", y.data() + N, N);
  print_row(stdout, "final_x", x.data(), M);
  print_row(stdout, "final_e", s.e, 2 * M);
  std::printf("not_ok %ld\n", not_ok);
  return rc;
}
