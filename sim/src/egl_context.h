// An OpenGL context without a window system: EGL on Mesa's surfaceless platform (llvmpipe on the
// CPU when there is no GPU), made current with no surface (EGL_KHR_surfaceless_context), for
// MuJoCo's offscreen framebuffer. Private to umf::sim (render.cpp).
#pragma once

#include <EGL/egl.h>

namespace umf {

class EglContext {
 public:
  // Creates a desktop OpenGL (compatibility profile: MuJoCo 2.2 draws with the fixed-function
  // pipeline) context and makes it current on this thread. Throws Error("render: no EGL display
  // (...)") or Error("render: EGL: ...") naming the call that failed.
  EglContext();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // Makes the context current on this thread (cheap when it already is).
  void make_current() const;

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace umf
