add_executable(tcpfinger
  tcpfinger/main.cpp
  tcpfinger/common.cpp
  tcpfinger/run_outputs.cpp
  tcpfinger/plan_runs.cpp
  tcpfinger/slurm.cpp
  tcpfinger/figures.cpp
  # one command, one file (docs/architecture.md, "A command")
  tcpfinger/cmd_simulate.cpp
  tcpfinger/cmd_batch.cpp
  tcpfinger/cmd_plot.cpp
  tcpfinger/cmd_animate.cpp
  tcpfinger/cmd_report.cpp
  tcpfinger/cmd_model_diff.cpp
  tcpfinger/cmd_muscle.cpp
  tcpfinger/cmd_fit.cpp
  tcpfinger/cmd_compare.cpp
  tcpfinger/cmd_sensitivity.cpp
  tcpfinger/cmd_sweep.cpp
  tcpfinger/cmd_merge_shards.cpp
  tcpfinger/cmd_metrics.cpp
  tcpfinger/cmd_tune.cpp
  tcpfinger/cmd_export_mjcf.cpp
)
target_link_libraries(tcpfinger PRIVATE tcpfinger::core CLI11::CLI11 tcpfinger_warnings)
# Ceres logs through glog, which the program (not the library) configures: see main.cpp
find_package(glog CONFIG REQUIRED)
target_link_libraries(tcpfinger PRIVATE glog::glog)
# plot, animate, report (issue 5)
target_link_libraries(tcpfinger PRIVATE tcpfinger_viz)
