# Offscreen rendering of recorded episodes: OSMesa + MuJoCo's mjr_* pipeline, PNG frames through
# libpng, MP4 through an ffmpeg pipe. Knows nothing of settings or the learner.
find_package(PNG REQUIRED)
# OSMesa only: MuJoCo 2.2.2 loads its GL entry points from the current context, so no EGL/GLX.
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
find_library(OSMESA_LIBRARY OSMesa REQUIRED)
epinet_add_layer(render
  SOURCES gl_context.cc png_io.cc video_writer.cc overlay.cc episode_renderer.cc episode_video.cc
  DEPS epinet_core mujoco::mujoco)
target_include_directories(epinet_render PRIVATE ${OSMESA_INCLUDE_DIR})
target_link_libraries(epinet_render PRIVATE PNG::PNG ${OSMESA_LIBRARY})
