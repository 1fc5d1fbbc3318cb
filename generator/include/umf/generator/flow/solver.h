// Integrating a flow dx/dt = v(x, t) from t0 to t1 in fixed steps (Euler or classical RK4), and
// classifier-free guidance (../shared/docs/UMF-method.md, sections 2 and 3).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace umf::flow {

enum class Solver { kEuler, kRk4 };

// "euler" or "rk4"; anything else throws umf::Error naming `where` and the value.
Solver parse_solver(const std::string& name, const std::string& where);
const char* solver_name(Solver solver);

// v(x, t) -> out (same size as x; out is resized by the caller's field if needed).
using VelocityField = std::function<void(const std::vector<float>& x, double t,
                                         std::vector<float>& out)>;

// x after `steps` equal steps from t0 to t1 (steps >= 1). Euler evaluates the field once per
// step, RK4 four times.
std::vector<float> integrate(std::vector<float> x, double t0, double t1, int steps, Solver solver,
                             const VelocityField& field);

// Classifier-free guidance: v = v_uncond + w (v_cond - v_uncond), written into out.
void guided_velocity(const std::vector<float>& v_cond, const std::vector<float>& v_uncond,
                     float w, std::vector<float>& out);

}  // namespace umf::flow
