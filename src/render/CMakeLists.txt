# Offscreen rendering of recorded episodes (SPEC §7): OSMesa + MuJoCo's mjr_* pipeline, PNG
# frames through libpng, MP4 through an ffmpeg pipe. Optional at build time (EPINET_RENDER).
if(NOT TARGET mujoco::mujoco)
  find_package(mujoco REQUIRED)
endif()
find_package(PNG REQUIRED)
# OSMesa only: MuJoCo 2.2.2 loads its GL entry points from the current context, so no EGL/GLX.
find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
find_library(OSMESA_LIBRARY OSMesa REQUIRED)

add_library(epinet_render
  gl_context.cc
  png_io.cc
  video_writer.cc
  overlay.cc
  episode_renderer.cc
  episode_video.cc
)
target_include_directories(epinet_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${OSMESA_INCLUDE_DIR})
target_link_libraries(epinet_render PUBLIC epinet_core mujoco::mujoco PRIVATE PNG::PNG ${OSMESA_LIBRARY})

# The `epinet render` subcommand: episodes from the MuJoCo plant (learned / lesioned / learning).
if(TARGET epinet_mujoco)
  add_library(epinet_render_job render_job.cc)
  target_link_libraries(epinet_render_job PUBLIC epinet_render epinet_mujoco)
  target_sources(epinet PRIVATE ${PROJECT_SOURCE_DIR}/src/cli_render.cc)
  target_link_libraries(epinet PRIVATE epinet_render_job)
  target_compile_definitions(epinet PRIVATE EPINET_WITH_RENDER)
endif()
