// Single-person in-place actions: a shared frame builder (standing base, pelvis and spine,
// arms by angles or IK, planted or lifted feet by leg and foot IK) and one control function per
// action that says, at time t, how far the body departs from the neutral standing pose.
#include "umf/generator/corpus/actions.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "pose_control.h"
#include "umf/generator/corpus/captions.h"
#include "umf/motion/error.h"

namespace umf::corpus {

using namespace ctl;  // the shared frame builder

namespace {

// ---- the actions ----------------------------------------------------------------------------

struct ActionDef {
  const char* name;
  bool sided;
  ActionParams (*sample)(nn::Rng&);
  std::string (*caption)(const ActionParams&);
  double (*duration)(const ActionParams&, double hf);  // seconds at height factor hf
  void (*control)(const Ctx&, double, Ctl&);
  // travelling actions: the placement of the frame at time t (nullptr: the start placement
  // throughout) and the end placement (nullptr: the frame placement at the end)
  Placement (*frame_placement)(const Ctx&, const Placement&, double t);
  Placement (*end_placement)(const Ctx&, const Placement&);
};

// limb, repetitions in [reps_lo, reps_hi], tempo 0.75..1.3, amplitude 0.65..1, hold 0..0.5 s

ActionParams base_sample(const char* name, nn::Rng& rng, bool sided, bool both_allowed, int reps_lo,
                         int reps_hi) {
  ActionParams p;
  p.action = name;
  if (sided)
    p.limb = static_cast<Limb>(rng.below(both_allowed ? 3 : 2));
  else
    p.limb = Limb::kBoth;
  p.repetitions = uni_int(rng, reps_lo, reps_hi);
  p.tempo = uni(rng, 0.75, 1.3);
  p.amplitude = uni(rng, 0.65, 1.0);
  p.hold_s = uni(rng, 0.0, 0.5);
  return p;
}

std::string limb_words(Limb limb, const char* singular, const char* plural) {
  const std::string owner = "{the|their}";
  if (limb == Limb::kBoth) return "{both " + std::string(plural) + "|" + owner + " " + plural + "}";
  return owner + (limb == Limb::kLeft ? " left " : " right ") + singular;
}

std::string times_words(int n) {
  if (n == 1) return "{ once|}";
  if (n == 2) return "{ twice| two times}";
  return " " + std::string(count_word(n)) + " times";
}

// ---- wave: the arm raised, swinging side to side
double wave_duration(const ActionParams& p, double) {
  return 2.0 * 0.6 / p.tempo + p.repetitions * 0.55 / p.tempo + p.hold_s;
}
void wave_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double up = 0.6 / p.tempo, period = 0.55 / p.tempo;
  const double r = pulse(t, 0.0, up, c.duration_s - 2.0 * up, up);
  const double osc = r * std::sin(2.0 * kPi * (t - up) / period);
  for (int s : limb_sides(p.limb)) {
    d.arm[s].shoulder = scaled(deg(110.0 + 40.0 * p.amplitude, 22.0), r) + deg(0.0, 16.0 * osc);
    d.arm[s].elbow = scaled(deg(25.0), r) + deg(12.0 * osc);
  }
  d.neck = scaled(deg(-4.0), r);
}
ActionParams wave_sample(nn::Rng& rng) { return base_sample("wave", rng, true, true, 2, 5); }
std::string wave_caption(const ActionParams& p) {
  return "{waves|waves hello|waves goodbye} with " + limb_words(p.limb, "hand", "hands");
}

// ---- raise arms: overhead (variant 0) or out to the sides (variant 1)
double raise_duration(const ActionParams& p, double) {
  return p.repetitions * (2.0 * 0.8 / p.tempo + p.hold_s + 0.1);
}
void raise_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double cycle = c.duration_s / p.repetitions, move = 0.8 / p.tempo;
  const double u = std::fmod(t, cycle);
  const double r = pulse(u, 0.05, move, cycle - 2.0 * move - 0.1, move);
  for (int s : limb_sides(p.limb)) {
    if (p.variant == 0)
      d.arm[s].shoulder = scaled(deg(135.0 + 35.0 * p.amplitude, 8.0), r);
    else
      d.arm[s].shoulder = scaled(deg(5.0, 50.0 + 25.0 * p.amplitude), r);
    d.arm[s].elbow = scaled(deg(-8.0), r);
  }
}
ActionParams raise_sample(nn::Rng& rng) {
  ActionParams p = base_sample("raise_arms", rng, true, true, 1, 2);
  p.variant = static_cast<int>(rng.below(2));
  p.hold_s = uni(rng, 0.3, 1.2);
  return p;
}
std::string raise_caption(const ActionParams& p) {
  const std::string arms = limb_words(p.limb, "arm", "arms");
  // one arm goes out to the side, both arms to the sides
  const std::string sides = p.limb == Limb::kBoth ? "sides" : "side";
  const std::string where = p.variant == 0
                                ? "{ over their head| above their head| up|}"
                                : "{ out to the " + sides + "| to the " + sides + "| sideways}";
  return "{raises|lifts|puts up} " + arms + where;
}

// ---- clap: both hands meet in front of the chest
double clap_duration(const ActionParams& p, double) {
  return 2.0 * 0.5 + p.repetitions * 0.45 / p.tempo;
}
void clap_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double r = pulse(t, 0.0, 0.5, c.duration_s - 1.0, 0.5);
  const double period = 0.45 / p.tempo;
  const double closed = 0.5 * (1.0 - std::cos(2.0 * kPi * std::max(0.0, t - 0.5) / period));
  for (int s = 0; s < 2; ++s) {
    const Vector3d& sh = c.shoulder_H[s];
    const double gap = c.hf * (0.035 + 0.14 * p.amplitude * (1.0 - closed * r));
    d.arm[s].ik_w = r;
    d.arm[s].wrist_H = Vector3d(sh.x() + 0.36 * c.hf, side_sign(s) * gap, sh.z() - 0.22 * c.hf);
    d.arm[s].pole_H = Vector3d(-0.2, 0.8, -1.0);
  }
}
ActionParams clap_sample(nn::Rng& rng) { return base_sample("clap", rng, false, false, 2, 6); }
std::string clap_caption(const ActionParams& p) {
  return "{claps|claps their hands|claps hands}{" + times_words(p.repetitions) + "|}";
}

// ---- punch: hands up in guard, jabs straight ahead or hooks across
double punch_duration(const ActionParams& p, double) {
  return 2.0 * 0.5 + p.repetitions * 0.7 / p.tempo + 0.1;
}
void punch_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double guard = pulse(t, 0.0, 0.5, c.duration_s - 1.0, 0.5);
  const double period = 0.7 / p.tempo;
  const int k = std::clamp(static_cast<int>(std::floor((t - 0.5) / period)), 0, p.repetitions - 1);
  const double strike =
      pulse(t - 0.5 - k * period, 0.0, 0.42 * period, 0.08 * period, 0.45 * period);
  const int hitter = p.limb == Limb::kBoth ? (k % 2 == 0 ? 1 : 0) : limb_side(p.limb);
  for (int s = 0; s < 2; ++s) {
    const Vector3d& sh = c.shoulder_H[s];
    const Vector3d g(sh.x() + 0.24 * c.hf, side_sign(s) * 0.13 * c.hf, sh.z() - 0.1 * c.hf);
    Vector3d target = g;
    if (s == hitter) {
      const double reach = 0.93 * c.arm_m * p.amplitude;
      if (p.variant == 0) {
        const Vector3d jab(sh.x() + reach, sh.y() * 0.55, sh.z() - 0.03 * c.hf);
        target = g + strike * (jab - g);
      } else {
        const Vector3d hook(sh.x() + 0.6 * reach, 0.0, sh.z() - 0.05 * c.hf);
        target = g + strike * (hook - g) +
                 std::sin(kPi * strike) * Vector3d(0.05, side_sign(s) * 0.12, 0.0) * c.hf;
      }
      d.spine.twist_rad += -side_sign(s) * strike * 22.0 * kDeg;
    }
    d.arm[s].ik_w = guard;
    d.arm[s].wrist_H = target;
    d.arm[s].pole_H =
        s == hitter && p.variant == 1 ? Vector3d(-0.3, 1.0, -0.45) : Vector3d(-0.2, 0.5, -1.0);
  }
}
ActionParams punch_sample(nn::Rng& rng) {
  ActionParams p = base_sample("punch", rng, true, true, 1, 4);
  p.variant = static_cast<int>(rng.below(2));
  return p;
}
std::string punch_caption(const ActionParams& p) {
  const std::string hand = limb_words(p.limb, "hand", "hands");
  const std::string verb = p.variant == 0 ? "{throws a jab|jabs|punches forward|punches}"
                                          : "{throws a hook|punches|throws a punch}";
  return verb + " with " + hand;
}

// ---- squat, crouch and bow: the pelvis moves, the feet stay planted
double squat_duration(const ActionParams& p, double) {
  return p.repetitions * (2.0 * 0.8 / p.tempo + p.hold_s);
}
void squat_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double cycle = c.duration_s / p.repetitions, move = 0.8 / p.tempo;
  const double q = pulse(std::fmod(t, cycle), 0.0, move, cycle - 2.0 * move, move);
  d.pelvis_H = q * c.hf * Vector3d(-0.1, 0.0, -(0.2 + 0.14 * p.amplitude));
  d.pelvis = scaled(deg(22.0), q);
  d.spine = scaled(deg(12.0), q);
  d.neck = scaled(deg(-18.0), q);
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = scaled(deg(80.0, 0.0), q);
    d.leg[s].knee_out = 0.3 * q;
  }
}
ActionParams squat_sample(nn::Rng& rng) { return base_sample("squat", rng, false, false, 1, 4); }
std::string squat_caption(const ActionParams& p) {
  if (p.repetitions == 1) return "{squats|does a squat|squats down and stands back up}";
  return "{squats|does squats|does " + std::string(count_word(p.repetitions)) + " squats}";
}

double crouch_duration(const ActionParams& p, double) {
  return 2.0 * 1.0 / p.tempo + p.hold_s + 0.8;
}
void crouch_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double move = 1.0 / p.tempo;
  const double q = pulse(t, 0.0, move, c.duration_s - 2.0 * move, move);
  d.pelvis_H = q * c.hf * Vector3d(-0.14, 0.0, -(0.28 + 0.1 * p.amplitude));
  d.pelvis = scaled(deg(30.0), q);
  d.spine = scaled(deg(30.0), q);
  d.neck = scaled(deg(-30.0), q);
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = scaled(deg(45.0, 5.0), q);
    d.arm[s].elbow = scaled(deg(30.0), q);
    d.leg[s].knee_out = 0.4 * q;
  }
}
ActionParams crouch_sample(nn::Rng& rng) {
  ActionParams p = base_sample("crouch", rng, false, false, 1, 1);
  p.hold_s = uni(rng, 0.5, 2.0);
  return p;
}
std::string crouch_caption(const ActionParams&) {
  return "{crouches|crouches down|crouches low} {and stands back up|and then stands up|}";
}

double bow_duration(const ActionParams& p, double) { return 2.0 * 0.9 / p.tempo + p.hold_s; }
void bow_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double move = 0.9 / p.tempo;
  const double q = pulse(t, 0.0, move, c.duration_s - 2.0 * move, move);
  const double angle = (35.0 + 35.0 * p.amplitude) * q;
  d.pelvis_H = Vector3d(-0.1 * c.hf * angle / 70.0, 0.0, 0.0);
  d.pelvis = deg(0.45 * angle);
  d.spine = deg(0.55 * angle);
  d.neck = deg(0.1 * angle);
  for (int s = 0; s < 2; ++s) d.arm[s].shoulder = deg(0.85 * angle);
}
ActionParams bow_sample(nn::Rng& rng) { return base_sample("bow", rng, false, false, 1, 1); }
std::string bow_caption(const ActionParams& p) {
  return p.amplitude > 0.85 ? "{bows deeply|takes a deep bow|bows low}"
                            : "{bows|takes a bow|bows politely}";
}

// ---- jump up and hop on one leg: crouch, push off, flight, landing on the same spot
double jump_duration(const ActionParams& p, double hf) {
  double t = 0.1;
  const double apex = (0.1 + 0.12 * p.amplitude) * hf;
  for (int k = 0; k < p.repetitions; ++k) t = jump_plan(t, apex, kJumpDepth * hf, p.tempo).end();
  return t + 0.1;
}
void jump_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double apex = (0.1 + 0.12 * p.amplitude) * c.hf;
  double t0 = 0.1;
  JumpState st;
  double back = 0.0, up = 0.0, lean = 0.0;
  for (int k = 0; k < p.repetitions; ++k) {
    const JumpPlan j = jump_plan(t0, apex, kJumpDepth * c.hf, p.tempo);
    if (t < j.end()) {
      st = jump_state(j, t);
      const double air = j.t0 + j.crouch_s + j.push_s;
      // arms: back while crouching, forward and up through the flight (slow swings)
      back = pulse(t, j.t0, j.crouch_s, 0.0, j.push_s + 0.3 * j.flight_s);
      up = pulse(t, air - j.push_s, j.push_s + 0.5 * j.flight_s, 0.0,
                 0.5 * j.flight_s + j.absorb_s + j.rise_s);
      // trunk lean: smooth profiles through the crouch and the landing (not tied to the pelvis
      // height, whose acceleration jumps at take-off and landing)
      const double land = air + j.flight_s;
      lean = pulse(t, j.t0, j.crouch_s, 0.0, j.push_s + 0.2 * j.flight_s) +
             pulse(t, land - 0.3 * j.flight_s, 0.3 * j.flight_s + j.absorb_s, 0.0, j.rise_s);
      break;
    }
    t0 = j.end();
  }
  d.pelvis_H = Vector3d(-0.05 * c.hf * lean, 0.0, st.pelvis_dz);
  d.pelvis = scaled(deg(14.0), lean);
  d.spine = scaled(deg(10.0), lean);
  d.neck = scaled(deg(-12.0), lean);
  const double tuck_m = (0.06 + 0.1 * p.amplitude) * c.hf;  // feet drawn up at the apex
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = deg(-20.0 * back + 40.0 * up);
    d.arm[s].elbow = deg(10.0 * back + 15.0 * up);
    d.leg[s].lift_H = Vector3d(0.0, 0.0, st.flight + tuck_m * st.tuck);
    d.leg[s].heel_rad = heel_pitch(*c.ch, s, st.heel_m);
    d.leg[s].knee_out = 0.2 * lean;
  }
}
ActionParams jump_sample(nn::Rng& rng) { return base_sample("jump", rng, false, false, 1, 3); }
std::string jump_caption(const ActionParams& p) {
  return "{jumps|jumps up|jumps in place|hops up}" + times_words(p.repetitions);
}

// ---- kick: the weight shifts onto the other foot, the knee lifts, the leg snaps out and back
double kick_duration(const ActionParams& p, double) {
  return 2.0 * 0.5 / p.tempo + p.repetitions * (1.5 / p.tempo + p.hold_s);
}
void kick_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const int k = limb_side(p.limb), st = 1 - k;
  const double shift_s = 0.5 / p.tempo, cycle = 1.5 / p.tempo + p.hold_s;
  const double shift = pulse(t, 0.0, shift_s, c.duration_s - 2.0 * shift_s, shift_s);
  double lift = 0.0, ext = 0.0;
  for (int r = 0; r < p.repetitions; ++r) {
    const double u = t - shift_s - r * cycle;
    const double m = cycle - p.hold_s;  // the kick without its hold
    lift += pulse(u, 0.0, 0.35 * m, 0.3 * m + p.hold_s, 0.35 * m);
    ext += pulse(u, 0.3 * m, 0.15 * m, 0.1 * m + p.hold_s, 0.2 * m);
  }
  d.pelvis_H = Vector3d(0.0, side_sign(st) * 0.8 * c.half_width * shift, -0.02 * c.hf * shift);
  d.spine = deg(-8.0 * lift);
  d.leg[k].hip = deg(lift * 60.0 * p.amplitude + ext * 18.0 * p.amplitude);
  d.leg[k].knee = deg(lift * 75.0 - ext * 68.0);
  d.leg[k].ankle = deg(-22.0 * ext);
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = deg(10.0 * lift, 22.0 * lift);
    d.arm[s].elbow = deg(40.0 * lift);
  }
}
ActionParams kick_sample(nn::Rng& rng) {
  ActionParams p = base_sample("kick", rng, true, false, 1, 2);
  p.hold_s = uni(rng, 0.0, 0.2);
  return p;
}
std::string kick_caption(const ActionParams& p) {
  return "{kicks|kicks forward|does a front kick} with " + limb_words(p.limb, "leg", "legs") +
         times_words(p.repetitions);
}

// ---- hop on one leg: the other leg is lifted behind, small jumps on the same spot
constexpr double kHopDepth = 0.08;  // metres at height factor 1
double hop_apex(const ActionParams& p) { return 0.05 + 0.05 * p.amplitude; }
double hop_duration(const ActionParams& p, double hf) {
  double t = 0.6 / p.tempo;
  for (int k = 0; k < p.repetitions; ++k)
    t = jump_plan(t, hop_apex(p) * hf, kHopDepth * hf, p.tempo * 1.5).end();
  return t + 0.6 / p.tempo;
}
void hop_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const int st = limb_side(p.limb), fr = 1 - st;  // stance and free leg
  const double lift_s = 0.6 / p.tempo;
  const double r = pulse(t, 0.0, lift_s, c.duration_s - 2.0 * lift_s, lift_s);
  JumpState js;
  double t0 = lift_s;
  for (int k = 0; k < p.repetitions; ++k) {
    const JumpPlan j = jump_plan(t0, hop_apex(p) * c.hf, kHopDepth * c.hf, p.tempo * 1.5);
    if (t < j.end()) {
      js = jump_state(j, t);
      break;
    }
    t0 = j.end();
  }
  d.pelvis_H = Vector3d(0.0, side_sign(st) * 0.85 * c.half_width * r, js.pelvis_dz);
  d.pelvis = deg(6.0 * r);
  // the free foot rises first (IK), then the knee bends: no scuff along the floor
  d.leg[fr].hip = deg(15.0 * r * r);
  d.leg[fr].knee = deg(75.0 * r * r);
  d.leg[st].heel_rad = heel_pitch(*c.ch, st, js.heel_m);
  for (int s = 0; s < 2; ++s) {
    d.leg[s].lift_H =
        Vector3d(0.0, 0.0, js.flight + 0.03 * c.hf * js.tuck + (s == fr ? 0.05 * c.hf * r : 0.0));
    d.arm[s].shoulder = deg(15.0 * r, 18.0 * r);
    d.arm[s].elbow = deg(45.0 * r);
  }
}
ActionParams hop_sample(nn::Rng& rng) { return base_sample("hop", rng, true, false, 2, 5); }
std::string hop_caption(const ActionParams& p) {
  return "{hops|hops in place|hops up and down} on " + limb_words(p.limb, "foot", "feet") +
         times_words(p.repetitions);
}

// ---- lunge: one foot steps forward, the body sinks, then the foot steps back
double lunge_duration(const ActionParams& p, double) { return 4.0 * 0.7 / p.tempo + p.hold_s; }
void lunge_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const int f = limb_side(p.limb), rear = 1 - f;
  const double m = 0.7 / p.tempo, step = (0.4 + 0.2 * p.amplitude) * c.hf;
  // the stepping foot: out over [0, m], back over [3m + hold, 4m + hold]
  const auto swing = [&](double u, double& forward, double& rise) {
    forward = s5((u - 0.2) / 0.6);
    rise = s5(u / 0.25) * s5((1.0 - u) / 0.25);
  };
  double forward = 0.0, rise = 0.0;
  const double back_t0 = 3.0 * m + p.hold_s;
  if (t < m)
    swing(t / m, forward, rise);
  else if (t < back_t0)
    forward = 1.0;
  else {
    swing((t - back_t0) / m, forward, rise);
    forward = 1.0 - forward;
  }
  const double q = pulse(t, m, m, p.hold_s, m);
  const double unload =
      pulse(t, 0.0, 0.5 * m, 0.0, 0.5 * m) + pulse(t, back_t0, 0.5 * m, 0.0, 0.5 * m);
  d.leg[f].lift_H = Vector3d(step * forward, 0.0, 0.07 * c.hf * rise);
  d.leg[rear].heel_rad = 25.0 * kDeg * q;
  d.pelvis_H = Vector3d(0.45 * step * (forward > 0.0 ? forward : 0.0) * (0.3 + 0.7 * q),
                        side_sign(rear) * 0.35 * c.half_width * unload,
                        -(0.16 + 0.12 * p.amplitude) * c.hf * q);
  d.pelvis = deg(-3.0 * q);
  for (int s = 0; s < 2; ++s) d.arm[s].elbow = deg(20.0 * q);
}
ActionParams lunge_sample(nn::Rng& rng) { return base_sample("lunge", rng, true, false, 1, 1); }
std::string lunge_caption(const ActionParams& p) {
  return "{lunges forward|does a lunge|steps into a lunge} with " +
         limb_words(p.limb, "leg", "legs");
}

// ---- stretch: arms overhead, leaning from side to side
double stretch_duration(const ActionParams& p, double) {
  return 2.0 * 0.8 / p.tempo + p.repetitions * 2.0 / p.tempo + p.hold_s;
}
void stretch_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double m = 0.8 / p.tempo, period = 2.0 / p.tempo;
  const double r = pulse(t, 0.0, m, c.duration_s - 2.0 * m, m);
  const double bend = r * std::sin(2.0 * kPi * (t - m) / period);
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = deg(165.0 * r, 12.0 * r);
    d.arm[s].elbow = deg(-5.0 * r);
  }
  d.spine = deg(-4.0 * r, 45.0 * p.amplitude * bend);
  d.neck = deg(-5.0 * r, 10.0 * bend);
  d.pelvis_H = Vector3d(0.0, -0.03 * c.hf * bend, 0.0);
}
ActionParams stretch_sample(nn::Rng& rng) {
  return base_sample("stretch", rng, false, false, 1, 2);
}
std::string stretch_caption(const ActionParams&) {
  return "{stretches|stretches their arms|stretches their arms over their head}{ and leans from "
         "side to side| and bends to each side|}";
}

// ---- dance sway: the weight shifts from foot to foot with a bounce, arms bent
double sway_duration(const ActionParams& p, double) {
  return 2.0 * 0.5 + p.repetitions * 1.2 / p.tempo;
}
void sway_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double period = 1.2 / p.tempo;
  const double r = pulse(t, 0.0, 0.5, c.duration_s - 1.0, 0.5);
  const double phase = 2.0 * kPi * (t - 0.5) / period;
  const double osc = r * std::sin(phase);
  const double bounce = r * 0.5 * (1.0 - std::cos(2.0 * phase));
  d.pelvis_H = c.hf * Vector3d(0.0, 0.06 * p.amplitude * osc, -0.03 * bounce);
  d.pelvis = deg(0.0, 4.0 * osc);
  d.spine = deg(3.0 * r, -8.0 * osc, 6.0 * osc);
  d.neck = deg(0.0, 5.0 * osc);
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = deg(30.0 * r + 12.0 * side_sign(s) * osc, 18.0 * r);
    d.arm[s].elbow = deg(70.0 * r);
    d.leg[s].knee_out = 0.1 * r;
  }
}
ActionParams sway_sample(nn::Rng& rng) {
  return base_sample("dance_sway", rng, false, false, 2, 5);
}
std::string sway_caption(const ActionParams&) {
  return "{sways|dances|sways from side to side|dances in place|sways to the music}";
}

// ---- throw overhand: wind up, throw, follow through (piecewise smoothstep keys)
double keyed(double t, const std::vector<double>& times, const std::vector<double>& values) {
  if (t <= times.front()) return values.front();
  for (size_t i = 1; i < times.size(); ++i)
    if (t < times[i])
      return values[i - 1] +
             (values[i] - values[i - 1]) * s5((t - times[i - 1]) / (times[i] - times[i - 1]));
  return values.back();
}
double throw_duration(const ActionParams& p, double) {
  return (0.7 + 0.3 + 0.3 + 0.9) / p.tempo + p.hold_s;
}
void throw_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const int s = limb_side(p.limb), o = 1 - s;
  const double a = p.amplitude, sg = side_sign(s);
  const double t1 = 0.7 / p.tempo + p.hold_s, t2 = t1 + 0.3 / p.tempo, t3 = t2 + 0.3 / p.tempo;
  const std::vector<double> ts = {0.0, 0.7 / p.tempo, t1, t2, t3, c.duration_s};
  const auto key = [&](double k1, double k2, double k3) {
    return keyed(t, ts, {0.0, k1, k1, k2, k3, 0.0});
  };
  d.arm[s].shoulder =
      deg(key(-10.0, 115.0 * a, 60.0), key(75.0, 40.0, 20.0), key(-55.0, 5.0, 25.0));
  d.arm[s].elbow = deg(key(95.0, 10.0, 30.0));
  d.arm[o].shoulder = deg(key(40.0, 20.0, 0.0), key(10.0, 5.0, 5.0));
  d.arm[o].elbow = deg(key(40.0, 50.0, 30.0));
  d.spine = deg(key(-8.0, 15.0, 22.0), 0.0, sg * key(22.0 * a, -15.0 * a, -25.0 * a));
  d.pelvis = deg(0.0, 0.0, sg * key(8.0, -5.0, -8.0));
  d.pelvis_H = c.hf * Vector3d(key(-0.03, 0.02, 0.03), 0.0, key(-0.01, -0.02, -0.02));
}
ActionParams throw_sample(nn::Rng& rng) {
  ActionParams p = base_sample("throw", rng, true, false, 1, 1);
  p.hold_s = uni(rng, 0.0, 0.3);
  return p;
}
std::string throw_caption(const ActionParams& p) {
  return "{throws a ball|throws something|throws overhand|makes a throwing motion} with " +
         limb_words(p.limb, "hand", "hands");
}

// ---- pick up from the floor: knees and hips bend, the hand reaches the floor, stand up
double pickup_duration(const ActionParams& p, double) {
  return 2.0 * 1.0 / p.tempo + 0.3 + p.hold_s;
}
void pickup_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double m = 1.0 / p.tempo;
  const double q = pulse(t, 0.0, m, c.duration_s - 2.0 * m, m);
  d.pelvis_H = q * c.hf * Vector3d(-0.12, 0.0, -0.44);
  d.pelvis = deg(40.0 * q);
  d.spine = deg(55.0 * q);
  d.neck = deg(-12.0 * q);
  for (int s = 0; s < 2; ++s) {
    d.leg[s].knee_out = 0.35 * q;
    d.arm[s].shoulder = deg(30.0 * q);
  }
  for (int s : limb_sides(p.limb)) {
    d.arm[s].ik_w = q;
    // beside the foot, just in front of the toes
    d.arm[s].wrist_H = c.hf * Vector3d(c.toe_H[s].x() / c.hf + 0.06, side_sign(s) * 0.2, 0.1);
    d.arm[s].pole_H = Vector3d(-1.0, 0.3, 0.2);
  }
}
ActionParams pickup_sample(nn::Rng& rng) { return base_sample("pick_up", rng, true, true, 1, 1); }
std::string pickup_caption(const ActionParams& p) {
  return "{picks something up from the floor|picks up an object from the ground|bends down to pick "
         "something up} with " +
         limb_words(p.limb, "hand", "hands");
}

// ---- sit down on the ground and stand up: squat, sit back onto the floor with the knees up, stay,
// and come back up the same way; the feet stay flat where they started
double sit_duration(const ActionParams& p, double) { return 2.0 * 1.9 / p.tempo + p.hold_s; }
void sit_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const double t1 = 1.0 / p.tempo, t2 = 1.9 / p.tempo, t3 = t2 + p.hold_s, t4 = t3 + 0.9 / p.tempo;
  const std::vector<double> ts = {0.0, t1, t2, t3, t4, c.duration_s};
  const auto key = [&](double squat, double seated) {
    return keyed(t, ts, {0.0, squat, seated, seated, squat, 0.0});
  };
  const double hf = c.hf;
  d.pelvis_H = Vector3d(hf * key(-0.15, -0.66), 0.0,
                        key(0.5 * hf - c.pelvis_z, kSitPelvisZ * hf - c.pelvis_z));
  d.pelvis = deg(key(30.0, -28.0));
  d.spine = deg(key(15.0, 34.0));
  d.neck = deg(key(-15.0, -4.0));
  for (int s = 0; s < 2; ++s) {
    d.leg[s].knee_out = key(0.2, 0.05);
    d.arm[s].shoulder = deg(key(60.0, 40.0), key(0.0, 8.0));
    d.arm[s].elbow = deg(key(20.0, 35.0));
  }
}
ActionParams sit_sample(nn::Rng& rng) {
  ActionParams p = base_sample("sit_down", rng, false, false, 1, 1);
  p.tempo = uni(rng, 0.75, 1.1);
  p.hold_s = uni(rng, 0.5, 2.5);
  return p;
}
std::string sit_caption(const ActionParams&) {
  return "{sits down on the ground|sits down on the floor|sits on the ground} {and stands back "
         "up|and then gets up|and gets back up}";
}

// ---- jump forward: both feet, crouch and arm swing, push-off forward, flight, landing on the new
// spot (the feet move only in flight; the pelvis moves from late crouch to the recovery with the
// flight's constant speed in between)
// longer jumps fly higher (and longer: the feet travel in flight only)
double jump_fwd_apex(const ActionParams& p, double hf) {
  return (0.06 + 0.06 * p.amplitude + 0.08 * p.distance_m) * hf;
}
struct ForwardPlan {
  JumpPlan j;
  double pre_s = 0.0, post_s = 0.0;  // pelvis travel before take-off and after landing, seconds
  double v = 0.0;                    // horizontal speed in flight, m/s
  double take_off() const { return j.t0 + j.crouch_s + j.push_s; }
  double landing() const { return take_off() + j.flight_s; }
};
ForwardPlan forward_plan(const ActionParams& p, double hf, double t0) {
  ForwardPlan f;
  f.j = jump_plan(t0, jump_fwd_apex(p, hf), kJumpDepth * hf, p.tempo);
  f.pre_s = f.j.push_s + 0.4 * f.j.crouch_s;
  f.post_s = f.j.absorb_s + 0.6 * f.j.rise_s;
  // pre and post move as far as constant acceleration would: v pre / 2, v post / 2
  f.v = p.distance_m / (f.j.flight_s + 0.5 * (f.pre_s + f.post_s));
  return f;
}
// quintic from (0, 0 velocity, 0 acceleration) at u = 0 to (d, velocity v, 0 acceleration) at
// u = T, evaluated at u (clamped)
double quintic_to(double u, double T, double d, double v) {
  u = std::clamp(u, 0.0, T);
  const double x = u / T, vt = v * T;
  // p(x) = a3 x^3 + a4 x^4 + a5 x^5 with p(1) = d, p'(1) = vT, p''(1) = 0
  const double a3 = 10.0 * d - 4.0 * vt, a4 = -15.0 * d + 7.0 * vt, a5 = 6.0 * d - 3.0 * vt;
  return x * x * x * (a3 + x * (a4 + x * a5));
}
// forward pelvis and feet offsets of one jump at time t (metres along the heading)
void forward_offsets(const ForwardPlan& f, double D, double t, double& pelvis_x, double& feet_x) {
  const double t_off = f.take_off(), t_land = f.landing();
  const double pre = 0.5 * f.v * f.pre_s, post = 0.5 * f.v * f.post_s;
  if (t < t_off) {
    pelvis_x = quintic_to(t - (t_off - f.pre_s), f.pre_s, pre, f.v);
  } else if (t < t_land) {
    pelvis_x = pre + f.v * (t - t_off);
  } else {
    // mirror of the run-up: from the end backwards
    pelvis_x = D - quintic_to(t_land + f.post_s - t, f.post_s, post, f.v);
  }
  feet_x = D * s5((t - t_off) / f.j.flight_s);
}
double jump_fwd_duration(const ActionParams& p, double hf) {
  double t = 0.1;
  for (int k = 0; k < p.repetitions; ++k) t = forward_plan(p, hf, t).j.end();
  return t + 0.1;
}
void jump_fwd_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  double t0 = 0.1, done = 0.0;
  JumpState st;
  double back = 0.0, up = 0.0, lean = 0.0, pelvis_x = 0.0, feet_x = 0.0;
  for (int k = 0; k < p.repetitions; ++k) {
    const ForwardPlan f = forward_plan(p, c.hf, t0);
    const JumpPlan& j = f.j;
    if (t < j.end() || k == p.repetitions - 1) {
      st = jump_state(j, t);
      forward_offsets(f, p.distance_m, t, pelvis_x, feet_x);
      const double air = f.take_off();
      // arms: back in the crouch, forward and up through push-off and flight (slow swings)
      back = pulse(t, j.t0, j.crouch_s, 0.0, j.push_s + 0.5 * j.flight_s);
      up = pulse(t, j.t0 + 0.6 * j.crouch_s, 0.4 * j.crouch_s + j.push_s + 0.6 * j.flight_s, 0.0,
                 0.4 * j.flight_s + j.absorb_s + j.rise_s);
      const double land = air + j.flight_s;
      lean = pulse(t, j.t0, j.crouch_s, 0.3 * j.push_s, 0.7 * j.push_s + 0.6 * j.flight_s) +
             pulse(t, land - 0.4 * j.flight_s, 0.4 * j.flight_s + j.absorb_s, 0.0, j.rise_s);
      break;
    }
    t0 = j.end();
    done += p.distance_m;
  }
  d.pelvis_H = Vector3d(done + pelvis_x - 0.06 * c.hf * lean, 0.0, st.pelvis_dz);
  d.pelvis = scaled(deg(22.0), lean);
  d.spine = scaled(deg(14.0), lean);
  d.neck = scaled(deg(-18.0), lean);
  const double tuck_m = (0.05 + 0.08 * p.amplitude) * c.hf;
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = deg(-25.0 * back + 55.0 * up);
    d.arm[s].elbow = deg(15.0 * back + 20.0 * up);
    d.leg[s].lift_H = Vector3d(done + feet_x, 0.0, st.flight + tuck_m * st.tuck);
    d.leg[s].heel_rad = heel_pitch(*c.ch, s, st.heel_m);
    d.leg[s].knee_out = 0.2 * lean;
  }
}
ActionParams jump_fwd_sample(nn::Rng& rng) {
  ActionParams p = base_sample("jump_forward", rng, false, false, 1, 2);
  p.distance_m = uni(rng, 0.3, 1.0);
  return p;
}
std::string jump_fwd_caption(const ActionParams& p) {
  const std::string far = p.distance_m > 0.75 ? "{ far|}" : "";
  return "{jumps" + far + " forward|leaps" + far + " forward|jumps ahead|hops forward with both "
         "feet|jumps forward with both feet}" + times_words(p.repetitions);
}
Placement jump_fwd_end(const Ctx& c, const Placement& pl) {
  const double D = c.p.distance_m * c.p.repetitions;
  Placement end = pl;
  end.p_W += D * Eigen::Vector2d(std::cos(pl.heading_rad), std::sin(pl.heading_rad));
  return end;
}

// ---- spin: the weight goes onto the ball of the foot on the turning side (left foot turning
// left), the other foot lifts, the body pivots about that toe joint through a full or half turn
// (the toe stays exactly in place, the foot turns with the body), and the free foot comes down
// at its standing spot of the new facing
double spin_turn_s(const ActionParams& p) { return (p.variant == 0 ? 1.5 : 1.0) / p.tempo; }
double spin_shift_s(const ActionParams& p) { return 0.55 / p.tempo; }
double spin_duration(const ActionParams& p, double) {
  return 2.0 * spin_shift_s(p) + spin_turn_s(p) + p.hold_s + 0.1;
}
double spin_angle(const ActionParams& p) {
  return (p.limb == Limb::kLeft ? 1.0 : -1.0) * (p.variant == 0 ? 2.0 : 1.0) * kPi;
}
Placement spin_placement(const Ctx& c, const Placement& pl, double t) {
  const ActionParams& p = c.p;
  const int pivot = limb_side(p.limb);
  const double turn = spin_angle(p) * ramp(t, spin_shift_s(p) + 0.5 * p.hold_s, spin_turn_s(p));
  // the pivot toe, fixed in W; the placement turns about it
  const Vector3d o_W(pl.p_W.x(), pl.p_W.y(), 0.0);
  const Vector3d toe_W = o_W + heading_rotation(pl.heading_rad) * c.toe_H[pivot];
  Placement out;
  out.heading_rad = pl.heading_rad + turn;
  const Vector3d o = toe_W - heading_rotation(out.heading_rad) * c.toe_H[pivot];
  out.p_W = Eigen::Vector2d(o.x(), o.y());
  return out;
}
void spin_control(const Ctx& c, double t, Ctl& d) {
  const ActionParams& p = c.p;
  const int pv = limb_side(p.limb), fr = 1 - pv;  // pivot and free foot
  const double m = spin_shift_s(p);
  const double r = pulse(t, 0.0, m, c.duration_s - 2.0 * m - 0.1, m);
  const double spin = pulse(t, 0.6 * m, 0.8 * m, spin_turn_s(p) + p.hold_s - 0.2 * m, 0.8 * m);
  d.pelvis_H = Vector3d(0.02 * c.hf * r, side_sign(pv) * 0.85 * c.half_width * r, 0.015 * c.hf * r);
  d.pelvis = deg(3.0 * r);
  d.spine = deg(4.0 * r);
  d.neck = deg(-3.0 * r);
  d.leg[pv].heel_rad = 16.0 * kDeg * r;  // on the ball of the foot
  d.leg[fr].lift_H = Vector3d(0.0, 0.0, 0.09 * c.hf * r);
  d.leg[fr].hip = deg(12.0 * r * r);
  d.leg[fr].knee = deg(45.0 * r * r);
  // arms drawn in in front of the chest while turning
  for (int s = 0; s < 2; ++s) {
    d.arm[s].shoulder = deg(45.0 * spin + 10.0 * r, 15.0 * r);
    d.arm[s].elbow = deg(85.0 * spin + 15.0 * r);
  }
}
ActionParams spin_sample(nn::Rng& rng) {
  ActionParams p = base_sample("spin", rng, true, false, 1, 1);
  p.variant = static_cast<int>(rng.below(2));
  p.tempo = uni(rng, 0.8, 1.25);
  p.hold_s = 0.0;
  return p;
}
std::string spin_caption(const ActionParams& p) {
  const std::string side = p.limb == Limb::kLeft ? "left" : "right";
  if (p.variant == 0)
    return "{spins around to the " + side + "|does a full turn to the " + side +
           "|turns all the way around to the " + side + "|spins in a full circle to the " + side +
           "|pivots on the " + side + " foot and does a full turn}";
  return "{turns around to the " + side + "|does a half turn to the " + side +
         "|spins half way around to the " + side + "|pivots on the " + side +
         " foot to face the other way}";
}

// ---- the registry ---------------------------------------------------------------------------

const std::vector<ActionDef>& action_defs() {
  static const std::vector<ActionDef> defs = {
      {"wave", true, wave_sample, wave_caption, wave_duration, wave_control, nullptr, nullptr},
      {"raise_arms", true, raise_sample, raise_caption, raise_duration, raise_control,
       nullptr, nullptr},
      {"clap", false, clap_sample, clap_caption, clap_duration, clap_control, nullptr, nullptr},
      {"punch", true, punch_sample, punch_caption, punch_duration, punch_control, nullptr, nullptr},
      {"squat", false, squat_sample, squat_caption, squat_duration, squat_control,
       nullptr, nullptr},
      {"crouch", false, crouch_sample, crouch_caption, crouch_duration, crouch_control,
       nullptr, nullptr},
      {"bow", false, bow_sample, bow_caption, bow_duration, bow_control, nullptr, nullptr},
      {"jump", false, jump_sample, jump_caption, jump_duration, jump_control, nullptr, nullptr},
      {"kick", true, kick_sample, kick_caption, kick_duration, kick_control, nullptr, nullptr},
      {"hop", true, hop_sample, hop_caption, hop_duration, hop_control, nullptr, nullptr},
      {"lunge", true, lunge_sample, lunge_caption, lunge_duration, lunge_control, nullptr, nullptr},
      {"stretch", false, stretch_sample, stretch_caption, stretch_duration, stretch_control,
       nullptr, nullptr},
      {"dance_sway", false, sway_sample, sway_caption, sway_duration, sway_control,
       nullptr, nullptr},
      {"throw", true, throw_sample, throw_caption, throw_duration, throw_control, nullptr, nullptr},
      {"pick_up", true, pickup_sample, pickup_caption, pickup_duration, pickup_control,
       nullptr, nullptr},
      {"sit_down", false, sit_sample, sit_caption, sit_duration, sit_control, nullptr, nullptr},
      {"jump_forward", false, jump_fwd_sample, jump_fwd_caption, jump_fwd_duration,
       jump_fwd_control, nullptr, jump_fwd_end},
      {"spin", true, spin_sample, spin_caption, spin_duration, spin_control, spin_placement,
       nullptr},
  };
  return defs;
}

const ActionDef& action_def(std::string_view name) {
  for (const ActionDef& def : action_defs())
    if (name == def.name) return def;
  fail("actions", "unknown action '" + std::string(name) + "'");
}

// the ranges the actions are tuned and tested for (see actions.h)
void validate(const ActionParams& p) {
  if (!(p.tempo >= 0.7 && p.tempo <= 1.4)) fail("actions", "tempo out of range [0.7, 1.4]");
  if (!(p.amplitude >= 0.5 && p.amplitude <= 1.0))
    fail("actions", "amplitude out of range [0.5, 1]");
  if (!(p.hold_s >= 0.0 && p.hold_s <= 3.0)) fail("actions", "hold_s out of range [0, 3]");
  if (p.repetitions < 1 || p.repetitions > 6) fail("actions", "repetitions out of range [1, 6]");
  if (p.variant < 0 || p.variant > 1) fail("actions", "variant out of range [0, 1]");
  if (p.action == "jump_forward" && !(p.distance_m >= 0.3 && p.distance_m <= 1.0))
    fail("actions", "jump_forward distance_m out of range [0.3, 1]");
  if (p.action == "jump_forward" && p.repetitions > 2)
    fail("actions", "jump_forward repetitions out of range [1, 2]");
}

Ctx make_ctx(const Character& ch, const ActionParams& p, const ActionDef& def) {
  return ctx_make(ch, p, def.duration(p, ch.height_factor));
}

std::vector<Pose> generate_def(const ActionDef& def, const Character& ch, const ActionParams& p,
                               const Placement& pl, nn::Rng& rng) {
  validate(p);
  Ctx c = make_ctx(ch, p, def);
  c.style = uni(rng, -1.0, 1.0);
  const int64_t frames = static_cast<int64_t>(std::ceil(c.duration_s * kActionFps)) + 1;
  c.duration_s = static_cast<double>(frames - 1) / kActionFps;
  std::vector<Pose> poses;
  poses.reserve(frames);
  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / kActionFps;
    Ctl d;
    def.control(c, t, d);
    poses.push_back(build_pose(c, def.frame_placement ? def.frame_placement(c, pl, t) : pl, d));
  }
  return poses;
}

Placement end_placement_def(const ActionDef& def, const Character& ch, const ActionParams& p,
                            const Placement& pl) {
  if (!def.frame_placement && !def.end_placement) return pl;
  Ctx c = make_ctx(ch, p, def);
  const int64_t frames = static_cast<int64_t>(std::ceil(c.duration_s * kActionFps)) + 1;
  c.duration_s = static_cast<double>(frames - 1) / kActionFps;
  return def.end_placement ? def.end_placement(c, pl) : def.frame_placement(c, pl, c.duration_s);
}

// The action's template with, now and then, a tempo word where the tempo is far from 1 (the
// samplers draw 0.75..1.3).
std::string caption_with_tempo(const ActionDef& def, const ActionParams& p) {
  const std::string verbs = def.caption(p);
  if (p.tempo >= 1.22) return verbs + "{ quickly| fast|}";
  if (p.tempo <= 0.82) return verbs + "{ slowly|}";
  return verbs;
}

const char* limb_name(Limb limb) {
  return limb == Limb::kLeft ? "left" : limb == Limb::kRight ? "right" : "both";
}

}  // namespace

const std::vector<ActionInfo>& single_actions() {
  static const std::vector<ActionInfo> infos = [] {
    std::vector<ActionInfo> out;
    for (const ActionDef& def : action_defs()) {
      ActionInfo info;
      info.name = def.name;
      info.sided = def.sided;
      info.sample_params = def.sample;
      const ActionDef* d = &def;
      info.caption = [d](const ActionParams& p) { return caption_with_tempo(*d, p); };
      info.generate = [d](const Character& ch, const ActionParams& p, const Placement& pl,
                          nn::Rng& rng) { return generate_def(*d, ch, p, pl, rng); };
      info.travels = def.frame_placement != nullptr || def.end_placement != nullptr;
      info.end_placement = [d](const Character& ch, const ActionParams& p, const Placement& pl) {
        return end_placement_def(*d, ch, p, pl);
      };
      out.push_back(std::move(info));
    }
    return out;
  }();
  return infos;
}

const ActionInfo& single_action(std::string_view name) {
  for (const ActionInfo& info : single_actions())
    if (name == info.name) return info;
  fail("actions", "unknown action '" + std::string(name) + "'");
}

std::vector<Pose> action_generate(const Character& character, const ActionParams& params,
                                  const Placement& placement, nn::Rng& rng) {
  return generate_def(action_def(params.action), character, params, placement, rng);
}

std::string action_caption(const ActionParams& params) {
  return caption_with_tempo(action_def(params.action), params);
}

Placement action_end_placement(const Character& character, const ActionParams& params,
                               const Placement& placement) {
  return end_placement_def(action_def(params.action), character, params, placement);
}

Pose action_standing_pose(const Character& character, const Placement& placement) {
  ActionParams p;
  p.action = "squat";
  const Ctx c = make_ctx(character, p, action_def("squat"));
  return build_pose(c, placement, Ctl{});
}

Vector3d action_standing_toe(const Character& character, const Placement& placement, Side side) {
  const int s = side == Side::kLeft ? 0 : 1;
  return Vector3d(placement.p_W.x(), placement.p_W.y(), 0.0) +
         heading_rotation(placement.heading_rad) * toe_H_of(character, s);
}

nlohmann::json params_json(const ActionParams& p) {
  nlohmann::json j = {{"action", p.action},   {"limb", limb_name(p.limb)},
                      {"variant", p.variant}, {"repetitions", p.repetitions},
                      {"tempo", p.tempo},     {"amplitude", p.amplitude},
                      {"hold_s", p.hold_s}};
  if (p.action == "jump_forward") j["distance_m"] = p.distance_m;
  return j;
}

ActionParams params_from_json(const nlohmann::json& j) {
  try {
    ActionParams p;
    p.action = j.at("action").get<std::string>();
    const std::string limb = j.at("limb").get<std::string>();
    if (limb == "left")
      p.limb = Limb::kLeft;
    else if (limb == "right")
      p.limb = Limb::kRight;
    else if (limb == "both")
      p.limb = Limb::kBoth;
    else
      fail("params_from_json", "bad limb '" + limb + "'");
    p.variant = j.at("variant").get<int>();
    p.repetitions = j.at("repetitions").get<int>();
    p.tempo = j.at("tempo").get<double>();
    p.amplitude = j.at("amplitude").get<double>();
    p.hold_s = j.at("hold_s").get<double>();
    p.distance_m = j.value("distance_m", 0.0);
    return p;
  } catch (const nlohmann::json::exception& e) {
    fail("params_from_json", e.what());
  }
}

}  // namespace umf::corpus
