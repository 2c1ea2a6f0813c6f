// The peers' side of bench/peers/run.sh: Pinocchio and MuJoCo on the same URDF and states as brace.
//
//   peers INPUT.txt OUTPUT.json BATCHES CALLS      (BATCHES = 0: the numbers of the check only)
//
// INPUT.txt (written by peers.py from the shared states and brace's model parameters) gives, per
// robot, the URDF, gravity, the motors' reflected inertia J_m (Pinocchio's model.armature,
// MuJoCo's dof_armature), the total viscous damping D + D_m, Baumgarte's frequency, the contact
// (link, point in the link frame, world axis of the plane's normal) and the states
// (q, v, a, tau, tau_c, plane offset). OUTPUT.json gets, per robot and state, the numbers of the
// correctness check, and the median ns per call of every timed operation.
//
// Timing: a warm-up of 5 batches, then BATCHES batches of CALLS calls cycling through the states,
// the median over the batches of the mean ns per call. Inputs and outputs go through compiler
// barriers so nothing is hoisted out of the loop or dropped as dead.

#include "peers.hpp"
#include "peers_contact2.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>


// ---- compiler barriers -----------------------------------------------------------------------

// The memory behind p may be read and written by someone the compiler cannot see.
template <class T>
inline void escape(T *p) {
  asm volatile("" : : "g"(p) : "memory");
}
// An integer the compiler cannot predict.
inline int opaque(int k) {
  asm volatile("" : "+r"(k));
  return k;
}

[[noreturn]] void fail(const std::string &what) {
  std::fprintf(stderr, "peers: %s\n", what.c_str());
  std::exit(1);
}

// ---- input -----------------------------------------------------------------------------------

struct Tokens {
  std::istringstream in;
  explicit Tokens(const std::string &text) : in(text) {}
  std::string word() {
    std::string w;
    if (!(in >> w)) fail("input ended early");
    return w;
  }
  void expect(const char *key) {
    std::string w = word();
    if (w != key) fail(std::string("input: expected '") + key + "', got '" + w + "'");
  }
  double number() {
    std::string w = word();
    char *end = nullptr;
    double x = std::strtod(w.c_str(), &end);
    if (*end != '\0') fail("input: not a number: " + w);
    return x;
  }
  VectorXd vector(int n) {
    VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = number();
    return v;
  }
};

// The whole-run row (run_10s): `steps` RK4 steps of `step` s from rest at `q0` (brace's scenario's
// initial pose); steps = 0: no such row for this robot. Kept out of peers.hpp's Robot so that the
// Pinocchio translation units do not rebuild for it.
struct Run10s {
  int steps = 0;
  double step = 0.0;
  VectorXd q0;
};

// The two-contact row (constrained_2c): a second contact point beside the first, both with their
// plane offsets per state (kept out of peers.hpp for the same reason as Run10s).
struct Contact2 {
  bool on = false;
  std::string link[2];
  Eigen::Vector3d point[2];
  int axis[2] = {2, 2};
  std::vector<std::array<double, 2>> planes;
};

std::vector<Robot> read_input(const char *path, std::vector<Run10s> &runs, std::vector<Contact2> &twos) {
  std::ifstream f(path);
  if (!f) fail(std::string("cannot read ") + path);
  std::stringstream ss;
  ss << f.rdbuf();
  Tokens t(ss.str());
  t.expect("robots");
  int count = (int)t.number();
  std::vector<Robot> robots(count);
  runs.assign(count, Run10s{});
  twos.assign(count, Contact2{});
  for (int ri = 0; ri < count; ++ri) {
    Robot &r = robots[ri];
    t.expect("robot");
    r.name = t.word();
    t.expect("urdf");
    r.urdf = t.word();
    t.expect("nv");
    r.nv = (int)t.number();
    t.expect("gravity");
    for (double &g : r.gravity) g = t.number();
    t.expect("armature");
    r.armature = t.vector(r.nv);
    t.expect("damping");
    r.damping = t.vector(r.nv);
    t.expect("baumgarte");
    r.baumgarte = t.number();
    t.expect("rk4_step");
    r.rk4_step = t.number();
    t.expect("contact");
    r.link = t.word();
    for (int i = 0; i < 3; ++i) r.point[i] = t.number();
    r.axis = (int)t.number();
    t.expect("joints");
    for (int j = 0; j < r.nv; ++j) r.joints.push_back(t.word());
    t.expect("locked");
    int nlocked = (int)t.number();
    for (int j = 0; j < nlocked; ++j) {
      std::string name = t.word();
      r.locked.emplace_back(name, t.number());
    }
    t.expect("mujoco");
    r.mujoco = t.number() != 0.0;
    t.expect("run10s");
    runs[ri].steps = (int)t.number();
    runs[ri].step = t.number();
    if (runs[ri].steps > 0) runs[ri].q0 = t.vector(r.nv);
    t.expect("contact2");
    Contact2 &two = twos[ri];
    two.on = t.number() != 0.0;
    if (two.on) {
      for (int c = 0; c < 2; ++c) {
        two.link[c] = t.word();
        for (int i = 0; i < 3; ++i) two.point[c][i] = t.number();
        two.axis[c] = (int)t.number();
      }
    }
    t.expect("states");
    int ns = (int)t.number();
    r.states.resize(ns);
    for (auto &s : r.states) {
      s.q = t.vector(r.nv);
      s.v = t.vector(r.nv);
      s.a = t.vector(r.nv);
      s.tau = t.vector(r.nv);
      s.tau_c = t.vector(r.nv);
      s.plane = t.number();
      if (two.on) two.planes.push_back({t.number(), t.number()});
    }
  }
  return robots;
}

// ---- timing ----------------------------------------------------------------------------------

// The calling thread's CPU time (ns). Every row is timed on it, not on the wall clock: on the
// loaded 2-core machine a batch of a few milliseconds (Talos's constrained rows, the whole run) is
// preempted whatever the median, and the wall clock counts the other processes' time.
double thread_cpu_ns() {
  timespec t;
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) != 0) fail("clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
  return t.tv_sec * 1e9 + t.tv_nsec;
}

template <class F>
double time_op(int batches, int calls, int count, F &&f) {
  int k = 0;
  for (int c = 0; c < 5 * calls; ++c) {
    f(opaque(k));
    k = (k + 1) % count;
  }
  std::vector<double> per_call;
  per_call.reserve(batches);
  for (int b = 0; b < batches; ++b) {
    double t0 = thread_cpu_ns();
    for (int c = 0; c < calls; ++c) {
      f(opaque(k));
      k = (k + 1) % count;
    }
    per_call.push_back((thread_cpu_ns() - t0) / calls);
  }
  std::sort(per_call.begin(), per_call.end());
  size_t m = per_call.size();
  return m % 2 ? per_call[m / 2] : 0.5 * (per_call[m / 2 - 1] + per_call[m / 2]);
}

// The whole-run row: one call is a whole run, no state cycling (brace's side times its run the same way).
template <class F>
double time_op_cpu(int batches, int calls, F &&f) {
  auto cpu_ns = thread_cpu_ns;
  for (int c = 0; c < 5 * calls; ++c) f(opaque(0));
  std::vector<double> per_call;
  for (int b = 0; b < batches; ++b) {
    double t0 = cpu_ns();
    for (int c = 0; c < calls; ++c) f(opaque(0));
    per_call.push_back((cpu_ns() - t0) / calls);
  }
  std::sort(per_call.begin(), per_call.end());
  size_t m = per_call.size();
  return m % 2 ? per_call[m / 2] : 0.5 * (per_call[m / 2 - 1] + per_call[m / 2]);
}

// ---- output ----------------------------------------------------------------------------------

struct Json {
  std::string s;
  void raw(const std::string &x) { s += x; }
  void num(double x) {
    if (!std::isfinite(x)) fail("non-finite number in the output");
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    s += buf;
  }
  void vec(const VectorXd &v) {
    s += "[";
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (i) s += ",";
      num(v[i]);
    }
    s += "]";
  }
  // Pinocchio's order back to brace's (Robot::perm).
  void vec(const VectorXd &v, const std::vector<int> &perm) {
    VectorXd w(v.size());
    for (size_t k = 0; k < perm.size(); ++k) w[k] = v[perm[k]];
    vec(w);
  }
  void mat(const MatrixXd &m, const std::vector<int> &perm) {
    MatrixXd w(m.rows(), m.cols());
    for (size_t k = 0; k < perm.size(); ++k)
      for (size_t l = 0; l < perm.size(); ++l) w(k, l) = m(perm[k], perm[l]);
    mat(w);
  }
  void mat(const MatrixXd &m) {
    s += "[";
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (i) s += ",";
      vec(m.row(i).transpose());
    }
    s += "]";
  }
};

// ---- the peers -------------------------------------------------------------------------------

struct MuJoCo {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  const Robot &r;

  explicit MuJoCo(const Robot &robot) : r(robot) {
    char err[1000] = "";
    m = mj_loadXML(r.urdf.c_str(), nullptr, err, sizeof err);
    if (!m) fail(r.name + ": MuJoCo cannot load " + r.urdf + ": " + err);
    if (m->nv != r.nv || m->nq != r.nv) fail(r.name + ": MuJoCo's nv differs from brace's");
    for (int i = 0; i < 3; ++i) m->opt.gravity[i] = r.gravity[i];
    for (int i = 0; i < r.nv; ++i) {
      m->dof_armature[i] = r.armature[i];
      m->dof_damping[i] = r.damping[i];
    }
    m->opt.timestep = r.rk4_step;
    m->opt.integrator = mjINT_RK4;
    d = mj_makeData(m);
  }
  ~MuJoCo() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  void set(const State &s, const VectorXd &tau) {
    for (int i = 0; i < r.nv; ++i) {
      d->qpos[i] = s.q[i];
      d->qvel[i] = s.v[i];
      d->qfrc_applied[i] = tau[i];
    }
  }
  void forward(const State &s, const VectorXd &tau) {
    set(s, tau);
    mj_forward(m, d);
  }
  void step(const State &s, const VectorXd &tau) {
    d->time = 0.0;
    set(s, tau);
    mj_step(m, d);
  }
  // The whole run: reset, q = q0 at rest with qfrc_applied = tau held, `steps` RK4 steps of `h`.
  void rollout(const VectorXd &q0, const VectorXd &tau, int steps, double h) {
    mj_resetData(m, d);
    m->opt.timestep = h;
    for (int i = 0; i < r.nv; ++i) {
      d->qpos[i] = q0[i];
      d->qfrc_applied[i] = tau[i];
    }
    for (int k = 0; k < steps; ++k) mj_step(m, d);
  }
};

// ---- per robot -------------------------------------------------------------------------------

void run_robot(Robot &r, const Run10s &run, const Contact2 &two, int batches, int calls, Json &out) {
  Pinocchio p(r);  // from here on r's vectors are in Pinocchio's joint order
  std::unique_ptr<Braced2> b2;
  if (two.on) {
    if (two.planes.size() != r.states.size()) fail(r.name + ": contact2 planes for every state expected");
    b2 = std::make_unique<Braced2>(p, two.link, two.point, two.axis);
  }
  const int n = r.nv, count = (int)r.states.size();
  const std::vector<int> &perm = r.perm;
  std::unique_ptr<MuJoCo> mjp;
  if (r.mujoco) {
    mjp = std::make_unique<MuJoCo>(r);
    // Same joints in the same order on both peers.
    for (int j = 0; j < n; ++j) {
      const char *name = mj_id2name(mjp->m, mjOBJ_JOINT, j);
      if (!name || p.model.names[j + 1] != name)
        fail(r.name + ": joint order differs between Pinocchio and MuJoCo at " + std::to_string(j));
    }
  }

  out.raw("{\"states\":[");
  double bias_diff = 0.0;
  for (int k = 0; k < count; ++k) {
    const State &s = r.states[k];
    if (k) out.raw(",");
    // Pinocchio.
    MatrixXd M = p.crba(s);
    M.triangularView<Eigen::StrictlyLower>() = M.transpose();
    VectorXd nle = p.nle(s);
    VectorXd qdd = p.aba(s);
    VectorXd tau = p.rnea(s);
    VectorXd qdd_c = p.constrained(s);
    double f_n = p.data.lambda_c[0];
    double b_cat = p.bias_acceleration(s, false), b_fk = p.bias_acceleration(s, true);
    bias_diff = std::max(bias_diff, std::abs(b_cat - b_fk) / std::max(std::abs(b_fk), 1e-300));
    out.raw("{\"pinocchio\":{\"mass\":");
    out.mat(M, perm);
    out.raw(",\"nle\":");
    out.vec(nle, perm);
    out.raw(",\"qdd\":");
    out.vec(qdd, perm);
    out.raw(",\"rnea\":");
    out.vec(tau, perm);
    out.raw(",\"qdd_c\":");
    out.vec(qdd_c, perm);
    out.raw(",\"f_n\":");
    out.num(f_n);
    if (b2) {
      out.raw(",\"qdd_c2\":");
      out.vec(b2->solve(s, two.planes[k].data()), perm);
      out.raw(",\"f_n2\":[");
      out.num(p.data.lambda_c[0]);
      out.raw(",");
      out.num(p.data.lambda_c[1]);
      out.raw("]");
    }
    if (!mjp) {
      out.raw("},\"mujoco\":null}");
      continue;
    }
    MuJoCo &mj = *mjp;
    // MuJoCo: M + armature, qfrc_bias, qacc with qfrc_applied = tau and dof_damping.
    mj.forward(s, s.tau);
    MatrixXd Mj(n, n);
    {
      std::vector<mjtNum> dense(n * n);
      mj_fullM(mj.m, mj.d, dense.data());
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) Mj(i, j) = dense[i * n + j];
    }
    if (mj.d->nefc != 0) fail(r.name + ": MuJoCo has active constraints (joint limits?) on state " + std::to_string(k));
    out.raw("},\"mujoco\":{\"mass\":");
    out.mat(Mj, perm);
    out.raw(",\"nle\":");
    out.vec(Eigen::Map<VectorXd>(mj.d->qfrc_bias, n), perm);
    out.raw(",\"qdd\":");
    out.vec(Eigen::Map<VectorXd>(mj.d->qacc, n), perm);
    out.raw("}}");
  }
  out.raw("],\"frame_bias_cat_vs_fk\":");
  out.num(bias_diff);
  // The whole run's torque: MuJoCo's gravity torque at q0 at rest, held for the run (MuJoCo has
  // no motors and no controller here; its cost does not depend on the torque's value).
  VectorXd run_tau;
  if (mjp && run.steps > 0) {
    MuJoCo &mj = *mjp;
    if (run.q0.size() != n) fail(r.name + ": run10s q0 has the wrong size");
    State s0;
    s0.q = run.q0;
    s0.v = VectorXd::Zero(n);
    mj.forward(s0, VectorXd::Zero(n));
    run_tau = Eigen::Map<VectorXd>(mj.d->qfrc_bias, n);
    mj.rollout(run.q0, run_tau, run.steps, run.step);
    if (mj.d->nefc != 0) fail(r.name + ": MuJoCo has active constraints in the whole run");
    out.raw(",\"run_10s\":{\"steps\":");
    out.num(run.steps);
    out.raw(",\"time\":");
    out.num(mj.d->time);
    out.raw(",\"tau\":");
    out.vec(run_tau, perm);
    out.raw(",\"q_end\":");
    out.vec(Eigen::Map<VectorXd>(mj.d->qpos, n), perm);
    out.raw("}");
    mj.m->opt.timestep = r.rk4_step;
  }

  if (batches == 0) {
    out.raw("}");
    return;
  }
  const std::vector<State> &st = r.states;
  auto report = [&](const char *peer, const char *op, double ns) {
    std::fprintf(stderr, "%-9s %12s %-12s %9.1f ns\n", peer, r.name.c_str(), op, ns);
    return ns;
  };
  double t_rnea = report("pinocchio", "rnea", time_op(batches, calls, count, [&](int k) {
    const State *s = &st[k];
    escape(s);
    escape(p.rnea(*s).data());
  }));
  double t_crba = report("pinocchio", "crba", time_op(batches, calls, count, [&](int k) {
    const State *s = &st[k];
    escape(s);
    escape(p.crba(*s).data());
  }));
  double t_aba = report("pinocchio", "aba", time_op(batches, calls, count, [&](int k) {
    const State *s = &st[k];
    escape(s);
    escape(p.aba(*s).data());
  }));
  double t_con = report("pinocchio", "constrained", time_op(batches, calls, count, [&](int k) {
    const State *s = &st[k];
    escape(s);
    escape(p.constrained(*s).data());
    escape(p.data.lambda_c.data());
  }));
  double t_con_fk = report("pinocchio", "constr.+FK", time_op(batches, calls, count, [&](int k) {
    const State *s = &st[k];
    escape(s);
    escape(p.constrained_fk(*s).data());
    escape(p.data.lambda_c.data());
  }));
  double t_con_lit = report("pinocchio", "constr.lit.", time_op(batches, calls, count, [&](int k) {
    const State *s = &st[k];
    escape(s);
    escape(p.constrained_literal(*s).data());
    escape(p.data.lambda_c.data());
  }));
  double t_con2 = 0;
  if (b2) {
    t_con2 = report("pinocchio", "constrained_2c", time_op(batches, calls, count, [&](int k) {
      const State *s = &st[k];
      escape(s);
      escape(b2->solve(*s, two.planes[k].data()).data());
      escape(p.data.lambda_c.data());
    }));
  }
  double t_fwd = 0, t_step = 0, t_run = 0;
  if (mjp) {
    MuJoCo &mj = *mjp;
    t_fwd = report("mujoco", "forward", time_op(batches, calls, count, [&](int k) {
      const State *s = &st[k];
      escape(s);
      mj.forward(*s, s->tau_c);
      escape(mj.d->qacc);
    }));
    t_step = report("mujoco", "step_rk4", time_op(batches, calls, count, [&](int k) {
      const State *s = &st[k];
      escape(s);
      mj.step(*s, s->tau_c);
      escape(mj.d->qpos);
      escape(mj.d->qvel);
    }));
    if (run.steps > 0) {
      // One call is the whole run (~1000 steps): CALLS / 200 runs a batch, at least one.
      t_run = report("mujoco", "run_10s", time_op_cpu(batches, std::max(1, calls / 200), [&](int) {
        const VectorXd *q0 = &run.q0;
        escape(q0);
        mj.rollout(*q0, run_tau, run.steps, run.step);
        escape(mj.d->qpos);
        escape(mj.d->qvel);
      }));
      mj.m->opt.timestep = r.rk4_step;
    }
  }
  out.raw(",\"timings\":{\"pinocchio\":{\"rnea\":");
  out.num(t_rnea);
  out.raw(",\"crba\":");
  out.num(t_crba);
  out.raw(",\"aba\":");
  out.num(t_aba);
  out.raw(",\"constrained\":");
  out.num(t_con);
  if (b2) {
    out.raw(",\"constrained_2c\":");
    out.num(t_con2);
  }
  out.raw("}");
  if (mjp) {
    out.raw(",\"mujoco\":{\"forward\":");
    out.num(t_fwd);
    out.raw(",\"step_rk4\":");
    out.num(t_step);
    if (run.steps > 0) {
      out.raw(",\"run_10s\":");
      out.num(t_run);
    }
    out.raw("}");
  }
  out.raw("},\"extra_timings\":{\"constrained with an explicit forwardKinematics(q, v, 0) for the bias\":");
  out.num(t_con_fk);
  out.raw(",\"constrained as the issue's literal recipe (+ forwardKinematics, forwardDynamics(q, v, ...) reruns computeAllTerms)\":");
  out.num(t_con_lit);
  out.raw("}}");
}

int main(int argc, char **argv) {
  if (argc != 5) fail("usage: peers INPUT.txt OUTPUT.json BATCHES CALLS");
  std::vector<Run10s> runs;
  std::vector<Contact2> twos;
  std::vector<Robot> robots = read_input(argv[1], runs, twos);
  const int batches = std::atoi(argv[3]), calls = std::atoi(argv[4]);
  if (batches < 0 || calls < 1) fail("BATCHES must be >= 0 (0: the numbers of the check only), CALLS positive");
  if (mj_version() != mjVERSION_HEADER) fail("libmujoco.so and mujoco.h versions differ");

  Json out;
  out.raw("{\"versions\":{\"pinocchio\":\"" PINOCCHIO_VERSION "\",\"mujoco\":\"");
  out.raw(mj_versionString());
  out.raw("\",\"eigen\":\"" + std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
          std::to_string(EIGEN_MINOR_VERSION) + "\",\"compiler\":\"g++ " __VERSION__ "\"},\"robots\":{");
  for (size_t i = 0; i < robots.size(); ++i) {
    if (i) out.raw(",");
    out.raw("\"" + robots[i].name + "\":");
    run_robot(robots[i], runs[i], twos[i], batches, calls, out);
  }
  out.raw("}}\n");
  std::ofstream f(argv[2]);
  if (!(f << out.s)) fail(std::string("cannot write ") + argv[2]);
  return 0;
}
