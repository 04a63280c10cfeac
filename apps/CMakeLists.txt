add_executable(tcpfinger
  tcpfinger/main.cpp
  tcpfinger/common.cpp
  tcpfinger/cmd_simulate.cpp
  tcpfinger/cmd_viz.cpp
  tcpfinger/cmd_fit.cpp
  tcpfinger/cmd_analysis.cpp
  tcpfinger/cmd_export.cpp
)
target_link_libraries(tcpfinger PRIVATE tcpfinger::core CLI11::CLI11 tcpfinger_warnings)
# Ceres logs through glog, which the program (not the library) configures: see main.cpp
find_package(glog CONFIG REQUIRED)
target_link_libraries(tcpfinger PRIVATE glog::glog)
# plot, animate, report (issue 5)
target_link_libraries(tcpfinger PRIVATE tcpfinger_viz)
