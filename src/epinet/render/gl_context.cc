#include "epinet/render/gl_context.h"

#include <GL/osmesa.h>

#include <stdexcept>

namespace epinet::render {
namespace {
constexpr int kDummySize = 16;
}

GlContext::GlContext() {
  ctx_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!ctx_) throw std::runtime_error("OSMesaCreateContextExt failed: cannot create a software OpenGL context");
  buffer_.assign(static_cast<size_t>(kDummySize) * kDummySize * 4, 0);
  MakeCurrent();
}

GlContext::~GlContext() {
  if (ctx_) OSMesaDestroyContext(static_cast<OSMesaContext>(ctx_));
}

void GlContext::MakeCurrent() {
  if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(ctx_), buffer_.data(), GL_UNSIGNED_BYTE, kDummySize, kDummySize))
    throw std::runtime_error("OSMesaMakeCurrent failed: cannot bind the software OpenGL context");
}

}  // namespace epinet::render
