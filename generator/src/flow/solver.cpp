// Fixed-step flow integration and classifier-free guidance (solver.h).
#include "umf/generator/flow/solver.h"

#include <cassert>

#include "umf/motion/error.h"

namespace umf::flow {

Solver parse_solver(const std::string& name, const std::string& where) {
  if (name == "euler") return Solver::kEuler;
  if (name == "rk4") return Solver::kRk4;
  fail(where, "unknown solver '" + name + "' (expected euler or rk4)");
}

const char* solver_name(Solver solver) { return solver == Solver::kEuler ? "euler" : "rk4"; }

namespace {

// out = x + h * v
void step_from(const std::vector<float>& x, const std::vector<float>& v, double h,
               std::vector<float>& out) {
  out.resize(x.size());
  const float hf = static_cast<float>(h);
  for (size_t i = 0; i < x.size(); ++i) out[i] = x[i] + hf * v[i];
}

}  // namespace

std::vector<float> integrate(std::vector<float> x, double t0, double t1, int steps, Solver solver,
                             const VelocityField& field) {
  assert(steps >= 1);
  const double h = (t1 - t0) / steps;
  std::vector<float> k1, k2, k3, k4, probe;
  for (int i = 0; i < steps; ++i) {
    const double t = t0 + i * h;
    field(x, t, k1);
    assert(k1.size() == x.size());
    if (solver == Solver::kEuler) {
      step_from(x, k1, h, x);
      continue;
    }
    step_from(x, k1, h / 2, probe);
    field(probe, t + h / 2, k2);
    step_from(x, k2, h / 2, probe);
    field(probe, t + h / 2, k3);
    step_from(x, k3, h, probe);
    field(probe, t + h, k4);
    const float w = static_cast<float>(h / 6);
    for (size_t j = 0; j < x.size(); ++j) x[j] += w * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
  }
  return x;
}

void guided_velocity(const std::vector<float>& v_cond, const std::vector<float>& v_uncond,
                     float w, std::vector<float>& out) {
  assert(v_cond.size() == v_uncond.size());
  out.resize(v_cond.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = v_uncond[i] + w * (v_cond[i] - v_uncond[i]);
}

}  // namespace umf::flow
