#pragma once
/// @file contact.hpp
/// Contact of the finger with rigid objects fixed in its plane ([[object]], [contact];
/// docs/contact.md).
///
/// The finger's contact candidates: the fingertip (a point) for every object, or with
/// contact.links each link as a capsule of contact.link_radius around its axis (PIP, DIP and
/// the fingertip are the capsules' caps). For each object and candidate the deepest point
/// gives one contact with penetration depth d > 0, outward normal n (of the object), its
/// penetration rate d' = -n . v and its slip velocity v_t = t . v (v the velocity of the finger's
/// surface point there, t = n turned by +90 deg). The force on the finger is
///
///     fn = max(0, k d^n + c d^n d')        (Hunt & Crossley)
///     ft = -mu fn tanh(v_t / v_s)          (Coulomb, regularised)
///     f  = fn n + ft t,   tau_c = J_p(q)^T f
///
/// with J_p the point's Jacobian (CalcPointJacobian). Each candidate's clearance is an event
/// (its onset and its end are located; the solver restarts there).

#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "tcpfinger/model/event.hpp"
#include "tcpfinger/model/finger_model.hpp"
#include "tcpfinger/params/contact.hpp"

namespace tcpfinger {

/// One contact: an object and a part of the finger that overlap.
struct ContactPoint {
  int object = 0;                                    ///< 0-based [[object]] index
  int link = 2;                                      ///< the finger's link it acts on (0-based)
  Eigen::Vector2d point = Eigen::Vector2d::Zero();   ///< on the finger's surface, m
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();  ///< the object's outward unit normal
  double depth = 0.0;                                ///< d, m (> 0 in contact)
  double rate = 0.0;                                 ///< d', m/s
  double slip = 0.0;                                 ///< v_t, m/s
  double fn = 0.0;                                   ///< N
  double ft = 0.0;                                   ///< N, along t = [-n_y, n_x]
};

/// The contact forces at one instant, their torques and energies.
struct ContactForces {
  Eigen::Vector3d tau = Eigen::Vector3d::Zero();  ///< sum J_p^T f over the contacts, N m
  double energy = 0.0;       ///< sum k d^(n+1) / (n+1), the contacts' elastic energy, J
  double dissipation = 0.0;  ///< -tau . q' - d(energy)/dt >= 0: damping and friction, W
  bool in_contact = false;   ///< some candidate overlaps an object (d > 0)
  double fn = 0.0;           ///< the sum of the normal forces, N
  double ft = 0.0;           ///< the sum of the tangential forces (each along its t), N
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  ///< of the largest normal force, m (0: none)
  std::array<double, kMaxObjects> object_fn{};      ///< per object, N
  std::array<double, kMaxObjects> object_ft{};      ///< per object, N
};

/// The normal force of the Hunt-Crossley law at depth d (m) and rate d' (m/s):
/// max(0, k d^n + c d^n d'), 0 for d <= 0.
double HuntCrossleyForce(const ContactParams& p, double depth, double rate);

/// The candidate (object, link) pairs of a run: link 2 (the fingertip) only, or every link
/// with contact.links, for each object.
int ContactCandidates(const ContactParams& p, int objects);

/// The clearance of candidate `c` (ContactCandidates order: object c / links, link c % links)
/// at q: the signed distance of the fingertip point (or the link's capsule) from the object, m;
/// < 0 when they overlap.
double ContactClearance(const FingerModel& model, const std::vector<ObjectParams>& objects,
                        const ContactParams& p, int c, const Eigen::Vector3d& q);

/// The contact of candidate `c` at (q, q'); its depth <= 0 (and forces 0) when there is none.
ContactPoint CalcContactPoint(const FingerModel& model, const std::vector<ObjectParams>& objects,
                              const ContactParams& p, int c, const Eigen::Vector3d& q,
                              const Eigen::Vector3d& qd);

/// Every contact's force at (q, q') summed (nothing allocates).
ContactForces CalcContactForces(const FingerModel& model, const std::vector<ObjectParams>& objects,
                                const ContactParams& p, const Eigen::Vector3d& q,
                                const Eigen::Vector3d& qd);

/// The partial derivatives of CalcContactForces' tau and dissipation (central differences;
/// docs/contact.md), for the implicit solvers' Jacobian. `touched` says whether any of the
/// evaluations found a contact (else every derivative is zero).
struct ContactPartials {
  Eigen::Matrix3d tau_q = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d tau_qd = Eigen::Matrix3d::Zero();
  Eigen::Vector3d dissipation_q = Eigen::Vector3d::Zero();
  Eigen::Vector3d dissipation_qd = Eigen::Vector3d::Zero();
  bool touched = false;
};
ContactPartials CalcContactPartials(const FingerModel& model,
                                    const std::vector<ObjectParams>& objects,
                                    const ContactParams& p, const Eigen::Vector3d& q,
                                    const Eigen::Vector3d& qd);

/// One event per candidate: where its clearance changes sign (onset or end of a contact); the
/// solver restarts there, so that the force law's kink is on a step boundary.
std::vector<std::unique_ptr<Event>> MakeContactEvents(const FingerModel& model,
                                                      const std::vector<ObjectParams>& objects,
                                                      const ContactParams& p);

}  // namespace tcpfinger
