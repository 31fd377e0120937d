// An OSMesa (software OpenGL) context for headless rendering (docs/method.md §7): no display, no
// GPU. MuJoCo's mjr_* pipeline then renders into its own offscreen framebuffer (mjFB_OFFSCREEN).
#pragma once

#include <vector>

namespace epinet::render {

class GlContext {
 public:
  // Creates an RGBA context with a 24-bit depth and 8-bit stencil buffer and makes it current
  // on the calling thread. Its default framebuffer is a small dummy: MuJoCo draws into its own
  // offscreen FBO, sized by the model's <visual><global offwidth offheight/>.
  // @throws std::runtime_error if OSMesa cannot create or bind it.
  GlContext();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Binds this context to the calling thread again (after another context was made current).
  void MakeCurrent();

 private:
  void* ctx_ = nullptr;  // OSMesaContext
  std::vector<unsigned char> buffer_;  // the dummy default framebuffer
};

}  // namespace epinet::render
