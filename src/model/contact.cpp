// Contact with rigid objects (model/contact.hpp, docs/contact.md): the Hunt-Crossley normal
// force, regularised Coulomb friction, their joint torques J_p^T f and the onset events.
#include "contact.hpp"

#include <cmath>

#include "tcpfinger/model/kinematics.hpp"

namespace tcpfinger {

double HuntCrossleyForce(const ContactParams& p, double depth, double rate) {
  if (!(depth > 0.0)) return 0.0;
  const double dn = std::pow(depth, p.exponent);
  const double h = p.stiffness * dn + p.damping * dn * rate;
  return h > 0.0 ? h : 0.0;
}

int ContactCandidates(const ContactParams& p, int objects) { return objects * (p.links ? 3 : 1); }

namespace {

struct Candidate {
  int object;
  int link;
  double radius;  // the capsule's radius (0: the fingertip point)
};

Candidate CandidateOf(const ContactParams& p, int c) {
  if (!p.links) return {c, 2, 0.0};
  return {c / 3, c % 3, p.link_radius};
}

// the point of the candidate's axis nearest to the object (the fingertip itself for a point)
Eigen::Vector2d AxisPoint(const ObjectParams& o, const Candidate& cand,
                          const Eigen::Matrix<double, 2, 4>& joints) {
  if (cand.radius == 0.0) return joints.col(3);
  return NearestOnSegment(o, joints.col(cand.link), joints.col(cand.link + 1));
}

// the object's outward unit normal at (the point nearest to) `s`
Eigen::Vector2d OutwardNormal(const ObjectParams& o, const Eigen::Vector2d& s) {
  if (o.type == ObjectKind::kPlane) return o.normal / o.normal.norm();
  const Eigen::Vector2d r = s - o.center;
  const double n = r.norm();
  return n > 0.0 ? Eigen::Vector2d(r / n) : Eigen::Vector2d(0.0, 1.0);
}

}  // namespace

double ContactClearance(const FingerModel& model, const std::vector<ObjectParams>& objects,
                        const ContactParams& p, int c, const Eigen::Vector3d& q) {
  const Candidate cand = CandidateOf(p, c);
  const ObjectParams& o = objects[static_cast<std::size_t>(cand.object)];
  const Eigen::Matrix<double, 2, 4> joints = CalcJointPositions(model, q);
  return SignedDistance(o, AxisPoint(o, cand, joints)) - cand.radius;
}

ContactPoint CalcContactPoint(const FingerModel& model, const std::vector<ObjectParams>& objects,
                              const ContactParams& p, int c, const Eigen::Vector3d& q,
                              const Eigen::Vector3d& qd) {
  const Candidate cand = CandidateOf(p, c);
  const ObjectParams& o = objects[static_cast<std::size_t>(cand.object)];
  const Eigen::Matrix<double, 2, 4> joints = CalcJointPositions(model, q);
  const Eigen::Vector2d s = AxisPoint(o, cand, joints);
  ContactPoint cp;
  cp.object = cand.object;
  cp.link = cand.link;
  cp.depth = cand.radius - SignedDistance(o, s);
  if (!(cp.depth > 0.0)) return cp;
  cp.normal = OutwardNormal(o, s);
  cp.point = s - cand.radius * cp.normal;  // on the capsule's surface, inside the object
  const Eigen::Vector2d v = CalcPointJacobian(model, q, cand.link, cp.point) * qd;
  const Eigen::Vector2d t(-cp.normal[1], cp.normal[0]);
  cp.rate = -cp.normal.dot(v);
  cp.slip = t.dot(v);
  cp.fn = HuntCrossleyForce(p, cp.depth, cp.rate);
  cp.ft = -p.friction * cp.fn * std::tanh(cp.slip / p.slip_velocity);
  return cp;
}

ContactForces CalcContactForces(const FingerModel& model, const std::vector<ObjectParams>& objects,
                                const ContactParams& p, const Eigen::Vector3d& q,
                                const Eigen::Vector3d& qd) {
  ContactForces out;
  const int n = ContactCandidates(p, static_cast<int>(objects.size()));
  double largest = -1.0;
  for (int c = 0; c < n; ++c) {
    const ContactPoint cp = CalcContactPoint(model, objects, p, c, q, qd);
    if (!(cp.depth > 0.0)) continue;
    out.in_contact = true;
    const Eigen::Vector2d t(-cp.normal[1], cp.normal[0]);
    const Eigen::Vector2d f = cp.fn * cp.normal + cp.ft * t;
    out.tau += CalcPointJacobian(model, q, cp.link, cp.point).transpose() * f;
    const double dn = std::pow(cp.depth, p.exponent);
    out.energy += p.stiffness * dn * cp.depth / (p.exponent + 1.0);
    // the power the contact takes from the finger, -f . v = fn d' - ft v_t, less the elastic
    // energy's rate k d^n d'
    out.dissipation += cp.fn * cp.rate - cp.ft * cp.slip - p.stiffness * dn * cp.rate;
    out.fn += cp.fn;
    out.ft += cp.ft;
    out.object_fn[static_cast<std::size_t>(cp.object)] += cp.fn;
    out.object_ft[static_cast<std::size_t>(cp.object)] += cp.ft;
    if (cp.fn > largest) {
      largest = cp.fn;
      out.point = cp.point;
    }
  }
  return out;
}

ContactPartials CalcContactPartials(const FingerModel& model,
                                    const std::vector<ObjectParams>& objects,
                                    const ContactParams& p, const Eigen::Vector3d& q,
                                    const Eigen::Vector3d& qd) {
  ContactPartials out;
  for (int j = 0; j < 3; ++j) {
    for (int wrt = 0; wrt < 2; ++wrt) {
      Eigen::Vector3d qp = q, qm = q, vp = qd, vm = qd;
      double h = 0.0;
      if (wrt == 0) {
        h = 1e-8 * std::max(1.0, std::abs(q[j]));
        qp[j] += h;
        qm[j] -= h;
      } else {
        h = 1e-8 * std::max(1.0, std::abs(qd[j]));
        vp[j] += h;
        vm[j] -= h;
      }
      const ContactForces a = CalcContactForces(model, objects, p, qp, vp);
      const ContactForces b = CalcContactForces(model, objects, p, qm, vm);
      if (!a.in_contact && !b.in_contact) continue;
      out.touched = true;
      const double step = (wrt == 0 ? qp[j] - qm[j] : vp[j] - vm[j]);
      const Eigen::Vector3d dtau = (a.tau - b.tau) / step;
      const double ddis = (a.dissipation - b.dissipation) / step;
      if (wrt == 0) {
        out.tau_q.col(j) = dtau;
        out.dissipation_q[j] = ddis;
      } else {
        out.tau_qd.col(j) = dtau;
        out.dissipation_qd[j] = ddis;
      }
    }
  }
  return out;
}

namespace {

class ContactEvent final : public Event {
 public:
  ContactEvent(const FingerModel& model, const std::vector<ObjectParams>& objects,
               const ContactParams& p, int candidate)
      : model_(model), objects_(objects), p_(p), c_(candidate) {}
  double Value(double, const State& x) const override {
    return ContactClearance(model_, objects_, p_, c_, x.segment<3>(idx::kQ));
  }
  EventOutcome Apply(double, State&) override { return {EventAction::kRestart, ""}; }

 private:
  const FingerModel& model_;
  const std::vector<ObjectParams>& objects_;
  const ContactParams& p_;
  int c_;
};

}  // namespace

std::vector<std::unique_ptr<Event>> MakeContactEvents(const FingerModel& model,
                                                      const std::vector<ObjectParams>& objects,
                                                      const ContactParams& p) {
  std::vector<std::unique_ptr<Event>> out;
  const int n = ContactCandidates(p, static_cast<int>(objects.size()));
  for (int c = 0; c < n; ++c) out.push_back(std::make_unique<ContactEvent>(model, objects, p, c));
  return out;
}

}  // namespace tcpfinger
