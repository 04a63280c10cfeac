#include "tcpfinger/model/finger_model.hpp"

#include <cassert>

namespace tcpfinger {

FingerModel::FingerModel(const FingerParams& finger, const TendonParams& tendon)
    : finger_(finger), tendon_(tendon) {
  const auto& l = finger_.lengths;
  const auto& lc = finger_.com;
  const auto& m = finger_.masses;
  const auto& I = finger_.inertias;
  assert((m.array() > 0).all() && (l.array() > 0).all() && (I.array() > 0).all());
  // kinetic-energy coefficients in absolute link angles
  a11_ = m[0] * lc[0] * lc[0] + (m[1] + m[2]) * l[0] * l[0] + I[0];
  a22_ = m[1] * lc[1] * lc[1] + m[2] * l[1] * l[1] + I[1];
  a33_ = m[2] * lc[2] * lc[2] + I[2];
  a12_ = (m[1] * lc[1] + m[2] * l[1]) * l[0];
  a13_ = m[2] * lc[2] * l[0];
  a23_ = m[2] * lc[2] * l[1];
  // gravity weights
  w_ = {m[0] * lc[0] + (m[1] + m[2]) * l[0], m[1] * lc[1] + m[2] * l[1], m[2] * lc[2]};
  r_ = tendon_.arms();
}

}  // namespace tcpfinger
