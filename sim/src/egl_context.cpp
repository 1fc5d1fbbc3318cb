#include "egl_context.h"

#include <EGL/eglext.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "umf/motion/error.h"

namespace umf {
namespace {

std::string egl_error_name() {
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(eglGetError()));
  return code;
}

bool has_client_extension(const char* name) {
  const char* all = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  return all != nullptr && std::strstr(all, name) != nullptr;
}

EGLDisplay open_display() {
  EGLDisplay display = EGL_NO_DISPLAY;
  // Surfaceless first: it needs no X server, no DRM device and no GPU. EGL_DEFAULT_DISPLAY is
  // the fallback for EGL implementations without it (it may want a window system).
  if (has_client_extension("EGL_MESA_platform_surfaceless"))
    display = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA,
                                    reinterpret_cast<void*>(EGL_DEFAULT_DISPLAY), nullptr);
  if (display == EGL_NO_DISPLAY) display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (display == EGL_NO_DISPLAY)
    throw Error("render: no EGL display (eglGetPlatformDisplay: " + egl_error_name() +
                "; libegl-mesa0 and libgl1-mesa-dri provide Mesa's surfaceless platform)");
  EGLint major = 0, minor = 0;
  if (eglInitialize(display, &major, &minor) != EGL_TRUE)
    throw Error("render: no EGL display (eglInitialize: " + egl_error_name() +
                "; libegl-mesa0 and libgl1-mesa-dri provide Mesa's surfaceless platform)");
  return display;
}

// One display per process, initialised once and never terminated: eglTerminate would invalidate
// every other Renderer's context on the same display (EGL displays are process-wide).
EGLDisplay shared_display() {
  static const EGLDisplay display = open_display();
  return display;
}

EGLConfig choose_config(EGLDisplay display) {
  // Pbuffer configs: the surfaceless platform has no window configs (EGL's default)
  const EGLint attributes[] = {EGL_SURFACE_TYPE,
                               EGL_PBUFFER_BIT,
                               EGL_RED_SIZE,
                               8,
                               EGL_GREEN_SIZE,
                               8,
                               EGL_BLUE_SIZE,
                               8,
                               EGL_DEPTH_SIZE,
                               24,
                               EGL_RENDERABLE_TYPE,
                               EGL_OPENGL_BIT,
                               EGL_NONE};
  EGLConfig config = nullptr;
  EGLint count = 0;
  if (eglChooseConfig(display, attributes, &config, 1, &count) != EGL_TRUE || count < 1)
    throw Error("render: EGL: no RGB8 + depth 24 OpenGL config (eglChooseConfig: " +
                egl_error_name() + ")");
  return config;
}

}  // namespace

EglContext::EglContext() : display_(shared_display()) {
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE)
    throw Error("render: EGL: no desktop OpenGL (eglBindAPI: " + egl_error_name() + ")");
  context_ = eglCreateContext(display_, choose_config(display_), EGL_NO_CONTEXT, nullptr);
  if (context_ == EGL_NO_CONTEXT)
    throw Error("render: EGL: eglCreateContext failed (" + egl_error_name() + ")");
  if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE) {
    const std::string error = egl_error_name();
    eglDestroyContext(display_, context_);
    throw Error("render: EGL: eglMakeCurrent without a surface failed (" + error + ")");
  }
}

EglContext::~EglContext() {
  if (eglGetCurrentContext() == context_)
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display_, context_);
}

void EglContext::make_current() const {
  if (eglGetCurrentContext() == context_) return;
  if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE)
    throw Error("render: EGL: eglMakeCurrent failed (" + egl_error_name() + ")");
}

}  // namespace umf
