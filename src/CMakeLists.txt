add_library(tcpfinger_core
  io/csv.cpp
  io/json.cpp
  io/measured.cpp
  io/files.cpp
  io/scratch_file.cpp
  io/sha256.cpp
  io/text.cpp
  io/interrupt.cpp
  params/config.cpp
  params/config_schema.cpp
  params/schema_actuator.cpp
  params/schema_contact.cpp
  params/schema_controller.cpp
  params/schema_finger.cpp
  params/schema_fit.cpp
  params/schema_input.cpp
  params/schema_muscle.cpp
  params/schema_plan.cpp
  params/schema_simulation.cpp
  params/schema_tune.cpp
  params/toml_reader.cpp
  params/config_files.cpp
  model/finger_model.cpp
  model/kinematics.cpp
  model/dynamics.cpp
  model/dynamics_jacobian.cpp
  model/planar_chain.cpp
  model/input_signal.cpp
  model/muscle.cpp
  model/muscle_geometry.cpp
  model/muscles/direct_force.cpp
  model/muscles/thermal.cpp
  model/muscles/transfer_function.cpp
  model/equilibrium.cpp
  model/system.cpp
  model/limits.cpp
  model/time_grid.cpp
  model/controller.cpp
  model/contact.cpp
  integration/simulate.cpp
  integration/stepped_run.cpp
  integration/steppers_odeint.cpp
  integration/stepper_cvode.cpp
  integration/stepper_rosenbrock.cpp
  integration/sensitivities.cpp
  results/columns.cpp
  results/table.cpp
  results/mat.cpp
  export/mjcf.cpp
  analysis/fit.cpp
  analysis/fit_config.cpp
  analysis/fit_report.cpp
  analysis/stats.cpp
  analysis/compare.cpp
  analysis/metrics.cpp
  analysis/plan.cpp
  analysis/run_table.cpp
  analysis/sensitivity.cpp
  analysis/gsa.cpp
  analysis/global_sensitivity.cpp
  analysis/sweep.cpp
  analysis/mat_outputs.cpp
  analysis/control_metrics.cpp
  analysis/tune.cpp
)
add_library(tcpfinger::core ALIAS tcpfinger_core)
set_target_properties(tcpfinger_core PROPERTIES OUTPUT_NAME tcpfinger EXPORT_NAME core)
target_compile_features(tcpfinger_core PUBLIC cxx_std_20)
target_include_directories(tcpfinger_core SYSTEM PRIVATE ${SUNDIALS_INCLUDE_DIR})
target_include_directories(tcpfinger_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tcpfinger_core
  PUBLIC Eigen3::Eigen fmt::fmt
  PRIVATE tomlplusplus::tomlplusplus Boost::headers ${SUNDIALS_CVODES_LIB} ${SUNDIALS_NVECSERIAL_LIB}
          $<BUILD_INTERFACE:tcpfinger_warnings>)
# fit (issue 4): Ceres least squares, OpenMP-parallel simulations
target_link_libraries(tcpfinger_core PRIVATE Ceres::ceres OpenMP::OpenMP_CXX)
# compare / sensitivity / sweep (issue 4): OpenMP-parallel runs
target_link_libraries(tcpfinger_core PRIVATE OpenMP::OpenMP_CXX)
# tune (issue 13): NLopt's derivative-free local optimisers (Nelder-Mead by default) for the
# closed-loop cost, which saturation, the supervisor and the penalties make non-smooth
find_package(PkgConfig REQUIRED)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
target_link_libraries(tcpfinger_core PRIVATE PkgConfig::NLOPT)
# the CSV's SHA-256 in its run record (io/sha256.cpp): OpenSSL libcrypto
target_link_libraries(tcpfinger_core PRIVATE OpenSSL::Crypto)
# MAT-files (results/mat.cpp): matio, with HDF5 for version 7.3 (Debian libmatio-dev)
target_include_directories(tcpfinger_core SYSTEM PRIVATE ${MATIO_INCLUDE_DIR})
target_link_libraries(tcpfinger_core PRIVATE ${MATIO_LIB})
# the Python module links the static library into a shared object
if(TCPFINGER_BUILD_PYTHON)
  set_target_properties(tcpfinger_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
# odeint copies default-constructed (uninitialised) fixed-size Eigen scratch vectors in its
# constructors (also when one is built in place, as the rk45 stepper does per segment); GCC 12
# flags that inside Boost's headers. The values are written before use.
set_source_files_properties(integration/steppers_odeint.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>;-Wno-uninitialized")

# visualisation (issue 5): plots (gnuplot), animations (cairo frames, ffmpeg), HTML report.
# A library of its own so that tcpfinger::core does not depend on cairo.
# fontconfig, which cairo's text uses, directly too: its caches are released at exit (animate.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo fontconfig)
add_library(tcpfinger_viz STATIC
  output/tools.cpp
  output/provenance.cpp
  output/plot.cpp
  output/animate.cpp
  output/report.cpp
)
add_library(tcpfinger::viz ALIAS tcpfinger_viz)
set_target_properties(tcpfinger_viz PROPERTIES OUTPUT_NAME tcpfinger_viz EXPORT_NAME viz)
target_link_libraries(tcpfinger_viz PUBLIC tcpfinger_core
                      PRIVATE PkgConfig::CAIRO $<BUILD_INTERFACE:tcpfinger_warnings>)
