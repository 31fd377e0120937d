# The Python module `epinet` (pybind11): learn, load, make_plant, make_env, linearize and render_frames from
# NumPy, through the same Config → Resolve → Settings → job path as the command line. Not a
# library layer: a module on top of jobs (it links what the command line links, minus CLI11).
#
# Build tree: <build>/python/epinet.cpython-*.so with epinet.pyi beside it, so
#   PYTHONPATH=<build>/python /usr/bin/python3 -c "import epinet"
# works; the module finds models/ through <build>/share/epinet (core/paths.h), two levels up.
# Install: <prefix>/${EPINET_PYTHON_INSTALL_DIR} (top-level CMakeLists.txt), which is on the
# system Python's path for the prefixes /usr and /usr/local on Debian.
# NO_EXTRAS: no LTO or stripping (the layers it links are ordinary static libraries).
pybind11_add_module(epinet_python MODULE NO_EXTRAS module.cc common.cc convert.cc env.cc learn.cc render.cc)
target_link_libraries(epinet_python PRIVATE epinet_jobs)
set_target_properties(epinet_python PROPERTIES
  OUTPUT_NAME epinet
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
# The type stub beside the module, in the build tree and in the install.
configure_file(epinet.pyi ${PROJECT_BINARY_DIR}/python/epinet.pyi COPYONLY)
install(TARGETS epinet_python LIBRARY DESTINATION ${EPINET_PYTHON_INSTALL_DIR})
install(FILES epinet.pyi DESTINATION ${EPINET_PYTHON_INSTALL_DIR})
