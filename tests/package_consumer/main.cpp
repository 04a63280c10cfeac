// Uses the installed libraries: simulate 0.2 s of the reference finger under 1 N and print q1
// (tcpfinger::core), and the names of the figures `plot` makes (tcpfinger::viz).
#include <cstdio>

#include "tcpfinger/integration/simulate.hpp"
#include "tcpfinger/output/plot.hpp"
#include "tcpfinger/version.hpp"

int main() {
  tcpfinger::Config c;
  c.simulation.duration = 0.2;
  c.actuators[0].input.profile.value = 1.0;
  const auto r = tcpfinger::Simulate(tcpfinger::FingerSystem(c), c);
  std::printf("tcpfinger %s q1(0.2 s) = %.6f, %zu figures\n", tcpfinger::kVersion, r.x.back()[0],
              tcpfinger::PlotFigureNames().size());
  return r.x.back()[0] != 0.0 ? 0 : 1;
}
