# The Python module `tcpfinger` (docs/python.md): one pybind11 extension, tcpfinger._tcpfinger,
# linking the static tcpfinger::core, in a package folder with the pure-Python entry point and
# the type stub. Importable from the build tree with PYTHONPATH=build/python.

set(TCPFINGER_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/tcpfinger)

# NO_EXTRAS: no link-time optimisation and no stripping (a lean build on 2 cores)
pybind11_add_module(tcpfinger_python MODULE NO_EXTRAS
  src/module.cpp
  src/config.cpp
  src/run.cpp
  src/analysis.cpp
  src/gsa.cpp
)
set_target_properties(tcpfinger_python PROPERTIES
  OUTPUT_NAME _tcpfinger
  LIBRARY_OUTPUT_DIRECTORY ${TCPFINGER_PYTHON_PACKAGE_DIR})
target_link_libraries(tcpfinger_python PRIVATE tcpfinger::core fmt::fmt tcpfinger_warnings)

# the pure-Python files beside it (copied again when they change)
set(TCPFINGER_PYTHON_FILES __init__.py __init__.pyi py.typed)
foreach(f ${TCPFINGER_PYTHON_FILES})
  configure_file(tcpfinger/${f} ${TCPFINGER_PYTHON_PACKAGE_DIR}/${f} COPYONLY)
endforeach()

# cmake --install: into the interpreter's site folder under the prefix: on Debian
# lib/python3.X/dist-packages (on sys.path for the prefixes /usr/local and /usr), elsewhere
# lib/python3.X/site-packages
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c [=[
import sysconfig
empty = {'base': '', 'platbase': ''}
if 'posix_local' in sysconfig.get_scheme_names():  # Debian: <prefix>/local/lib/... for /usr
    path = sysconfig.get_path('platlib', 'posix_local', vars=empty).replace('/local/', '/', 1)
else:
    path = sysconfig.get_path('platlib', 'posix_prefix', vars=empty)
print(path.lstrip('/'))
]=]
  OUTPUT_VARIABLE _tcpfinger_site OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
set(TCPFINGER_PYTHON_INSTALL_DIR "${_tcpfinger_site}" CACHE STRING
    "Where cmake --install puts the tcpfinger Python package, relative to the prefix")
install(TARGETS tcpfinger_python LIBRARY DESTINATION ${TCPFINGER_PYTHON_INSTALL_DIR}/tcpfinger)
foreach(f ${TCPFINGER_PYTHON_FILES})
  install(FILES tcpfinger/${f} DESTINATION ${TCPFINGER_PYTHON_INSTALL_DIR}/tcpfinger)
endforeach()
